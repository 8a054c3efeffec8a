//! Parsing: pest parse tree of `grammar/cell.pest` → [`ast`](super::ast) with spans.
//!
//! Syntax errors become [`Diagnostic`]s. When a file does not parse, it is cut into its
//! top-level items (by brace matching) and each is parsed alone, so every broken item is
//! reported and the items that do parse still reach the semantic checks.

use pest::iterators::Pair;
use pest::pratt_parser::{Assoc, Op, PrattParser};
use pest::Parser;

use super::ast::*;
use crate::diagnostics::{Diagnostic, FileId, Span};

#[derive(pest_derive::Parser)]
#[grammar = "../../grammar/cell.pest"]
struct CellParser;

/// Parse a whole `.cell` file. Returns the items that parsed and every syntax error.
pub fn parse_file(file: FileId, text: &str) -> (File, Vec<Diagnostic>) {
    if let Some(d) = check_limits(file, text) {
        return (File::default(), vec![d]);
    }
    let b = Builder { file, base: 0 };
    match CellParser::parse(Rule::file, text) {
        Ok(mut pairs) => {
            let top = pairs.next().expect("file rule");
            let mut file = File::default();
            let mut diags = Vec::new();
            for p in top.into_inner().filter(|p| p.as_rule() != Rule::EOI) {
                b.top(p, &mut file, &mut diags);
            }
            (file, diags)
        }
        Err(_) => parse_items_separately(file, text),
    }
}

/// Parse a fingerprint given on its own (e.g. on the command line).
pub fn parse_fingerprint(file: FileId, text: &str) -> Result<FingerprintAst, Diagnostic> {
    if let Some(d) = check_limits(file, text) {
        return Err(d);
    }
    let b = Builder { file, base: 0 };
    match CellParser::parse(Rule::fingerprint_input, text) {
        Ok(mut pairs) => {
            let top = pairs.next().expect("fingerprint_input rule");
            let fp = top.into_inner().next().expect("fingerprint");
            Ok(b.fingerprint(fp))
        }
        Err(e) => Err(syntax_error(file, 0, e, text)),
    }
}

/// Deepest parenthesis nesting, and most operators in one statement, that a model may use.
/// Parsing and lowering recurse on both; the limits keep them far from any stack's end
/// (the proc macro runs on rustc's threads) while no real model comes near them.
pub const MAX_NESTING: usize = 100;
pub const MAX_OPERATORS: usize = 1000;

fn check_limits(file: FileId, text: &str) -> Option<Diagnostic> {
    let mut depth = 0usize;
    let mut ops = 0usize;
    let mut chars = text.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        if c == '/' && matches!(chars.peek(), Some((_, '/' | '*'))) {
            let block = chars.next().is_some_and(|(_, d)| d == '*');
            let mut prev = ' ';
            for (_, d) in chars.by_ref() {
                if (!block && d == '\n') || (block && prev == '*' && d == '/') {
                    break;
                }
                prev = d;
            }
            continue;
        }
        match c {
            '(' | '[' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Some(
                        Diagnostic::error(
                            "E0004",
                            format!("nesting deeper than {MAX_NESTING} levels"),
                        )
                        .at(Span::new(file, i, i + 1), "too deep")
                        .help("split the expression with `let`"),
                    );
                }
            }
            ')' | ']' => depth = depth.saturating_sub(1),
            '+' | '-' | '*' | '/' | '^' => {
                ops += 1;
                if ops > MAX_OPERATORS {
                    return Some(
                        Diagnostic::error(
                            "E0004",
                            format!("more than {MAX_OPERATORS} operators in one statement"),
                        )
                        .at(Span::new(file, i, i + 1), "too long")
                        .help("split the expression into several `let`s"),
                    );
                }
            }
            ';' | '{' | '}' => ops = 0,
            _ => {}
        }
    }
    None
}

fn parse_items_separately(file: FileId, text: &str) -> (File, Vec<Diagnostic>) {
    let mut parsed = File::default();
    let mut diags = Vec::new();
    for (lo, hi) in split_items(text) {
        let chunk = &text[lo..hi];
        let b = Builder { file, base: lo };
        match CellParser::parse(Rule::file, chunk) {
            Ok(mut pairs) => {
                for p in pairs.next().expect("file rule").into_inner() {
                    if p.as_rule() == Rule::EOI {
                        continue;
                    }
                    b.top(p, &mut parsed, &mut diags);
                }
            }
            Err(e) => {
                diags.push(syntax_error(file, lo, e, chunk));
                parsed.broken.extend(item_names(chunk));
            }
        }
    }
    if diags.is_empty() {
        // The chunks parse but the whole did not: report the whole file's error.
        if let Err(e) = CellParser::parse(Rule::file, text) {
            diags.push(syntax_error(file, 0, e, text));
        }
    }
    (parsed, diags)
}

/// The names of the items a chunk that did not parse defines (`cell NAME …`, `array NAME …`,
/// `system NAME …` at the top level of the chunk): a chunk may hold brace-less items such
/// as `cell X = system S;` before the braced item that ends it.
fn item_names(chunk: &str) -> Vec<String> {
    let mut names = Vec::new();
    let mut depth = 0usize;
    // an item starts at the chunk's start or after a top-level `;` or `}`
    let mut at_start = true;
    let mut rest = chunk;
    let ident_len = |s: &str| {
        s.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(s.len())
    };
    while let Some(c) = rest.chars().next() {
        if let Some(r) = rest.strip_prefix("//") {
            rest = r.split_once('\n').map_or("", |(_, r)| r);
            continue;
        }
        if let Some(r) = rest.strip_prefix("/*") {
            rest = r.split_once("*/").map_or("", |(_, r)| r);
            continue;
        }
        if c == '"' {
            rest = rest[1..].split_once('"').map_or("", |(_, r)| r);
            at_start = false;
            continue;
        }
        if c.is_ascii_alphanumeric() || c == '_' {
            let n = ident_len(rest);
            let word = &rest[..n];
            rest = &rest[n..];
            if depth == 0 && at_start && matches!(word, "cell" | "array" | "system") {
                let after = rest.trim_start();
                let m = ident_len(after);
                if m > 0 {
                    names.push(after[..m].to_string());
                }
            }
            at_start = false;
            continue;
        }
        match c {
            '{' => depth += 1,
            '}' => {
                depth = depth.saturating_sub(1);
                at_start = depth == 0;
            }
            ';' if depth == 0 => at_start = true,
            _ if c.is_whitespace() => {}
            _ => at_start = false,
        }
        rest = &rest[c.len_utf8()..];
    }
    names
}

/// Byte ranges of the top-level items: each ends where brace depth returns to zero.
/// Comments are skipped; an unbalanced tail becomes one last chunk.
fn split_items(text: &str) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut chunks = Vec::new();
    let mut depth = 0usize;
    let mut start = 0usize;
    let mut i = 0usize;
    while i < bytes.len() {
        match bytes[i] {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i < bytes.len() && !(bytes[i] == b'*' && bytes.get(i + 1) == Some(&b'/')) {
                    i += 1;
                }
                i += 2;
                continue;
            }
            b'{' => depth += 1,
            b'}' => {
                if depth > 0 {
                    depth -= 1;
                    if depth == 0 {
                        chunks.push((start, i + 1));
                        start = i + 1;
                    }
                }
            }
            _ => {}
        }
        i += 1;
    }
    if text[start.min(text.len())..]
        .trim()
        .chars()
        .next()
        .is_some()
    {
        chunks.push((start.min(text.len()), text.len()));
    }
    chunks
}

fn rule_name(rule: &Rule) -> Option<&'static str> {
    Some(match rule {
        Rule::EOI => "end of input",
        Rule::file
        | Rule::item
        | Rule::cell_def
        | Rule::cell_alias
        | Rule::array_def
        | Rule::system_def
        | Rule::import_decl
        | Rule::kw_import
        | Rule::kw_cell
        | Rule::kw_array
        | Rule::kw_system => "`import`, `cell`, `array` or `system`",
        Rule::system_stmt
        | Rule::node_decl
        | Rule::element_decl
        | Rule::output_decl
        | Rule::kw_node
        | Rule::kw_element
        | Rule::kw_output => "a system statement (`node`, `element`, `output`)",
        Rule::node_kind | Rule::kw_fixed | Rule::kw_port => "`fixed`, `input`, `port` or `mass …`",
        Rule::kw_between => "`between`",
        Rule::ident => "a name",
        Rule::number => "a number",
        Rule::integer => "an integer",
        Rule::expr | Rule::neg | Rule::call | Rule::arg => "an expression",
        Rule::bin_op | Rule::add | Rule::sub | Rule::mul | Rule::div | Rule::pow => "an operator",
        Rule::cmp_op => "a comparison",
        Rule::cell_stmt
        | Rule::param_decl
        | Rule::input_decl
        | Rule::state_decl
        | Rule::let_decl
        | Rule::der_eq
        | Rule::force_eq
        | Rule::force_kind
        | Rule::kw_param
        | Rule::kw_tunable
        | Rule::kw_input
        | Rule::kw_state
        | Rule::kw_let
        | Rule::kw_der => "a cell statement (`param`, `input`, `state`, `let`, `der(…)`, `force…`)",
        Rule::array_stmt
        | Rule::default_cell
        | Rule::cell_override
        | Rule::default_mass
        | Rule::mass_override
        | Rule::fingerprint_stmt
        | Rule::connect_stmt
        | Rule::group_stmt
        | Rule::kw_mass
        | Rule::kw_fingerprint
        | Rule::kw_connect
        | Rule::kw_group => {
            "an array statement (`cell`, `mass`, `fingerprint`, `connect`, `group`)"
        }
        Rule::group_opt
        | Rule::group_gain
        | Rule::group_drives
        | Rule::kw_gain
        | Rule::kw_drives => "`gain` or `drives`",
        Rule::cell_ref => "a cell name",
        Rule::param_set => "a parameter setting `name = value`",
        Rule::index_list | Rule::index_item | Rule::range | Rule::group_members => {
            "a cell or mass number"
        }
        Rule::fingerprint | Rule::fingerprint_input => "a fingerprint `[… ; …]`",
        Rule::fp_row | Rule::fp_layer | Rule::fp_entry => {
            "a fingerprint entry (`#`, a hex mask or a count)"
        }
        _ => return None,
    })
}

fn syntax_error(file: FileId, base: usize, e: pest::error::Error<Rule>, text: &str) -> Diagnostic {
    use pest::error::{ErrorVariant, InputLocation};
    let (lo, hi) = match e.location {
        InputLocation::Pos(p) => (p, p),
        InputLocation::Span((a, b)) => (a, b),
    };
    let mut expected: Vec<&str> = Vec::new();
    let mut push = |s: &'static str| {
        if !expected.contains(&s) {
            expected.push(s);
        }
    };
    if let ErrorVariant::ParsingError { positives, .. } = &e.variant {
        for r in positives {
            if let Some(n) = rule_name(r) {
                push(n);
            }
        }
    }
    const TOP: &str = "`import`, `cell`, `array` or `system`";
    if expected.len() > 1 && expected.contains(&TOP) {
        // inside an item, the top-level keywords are not what is missing
        expected.retain(|w| *w != TOP);
        if let Some(i) = expected
            .iter()
            .position(|w| w.starts_with("an array statement"))
        {
            let keep = expected[i];
            expected.retain(|w| *w == keep || !w.starts_with("end of input"));
        }
    }
    // what stands there: a whole word or number, else one character
    let rest = &text[lo.min(text.len())..];
    let word = |c: char| c.is_alphanumeric() || c == '_';
    let number_len = || {
        // digits, `.`, and an exponent with its sign: `2.5e-3`
        let b = rest.as_bytes();
        let mut n = 0;
        while n < b.len()
            && (b[n].is_ascii_alphanumeric()
                || b[n] == b'.'
                || ((b[n] == b'+' || b[n] == b'-') && n > 0 && matches!(b[n - 1], b'e' | b'E')))
        {
            n += 1;
        }
        n
    };
    let len = match rest.chars().next() {
        Some(c) if c.is_ascii_digit() => number_len(),
        Some(c) if word(c) => rest.find(|c: char| !word(c)).unwrap_or(rest.len()),
        Some(c) => c.len_utf8(),
        None => 0,
    };
    let found = match rest.chars().next() {
        Some(c) if word(c) => format!("`{}`", &rest[..len]), // a word or a number
        Some(c) => format!("`{}`", c.escape_default()),
        None => "end of file".to_string(),
    };
    let hi = if hi == lo { lo + len } else { hi };
    let span = Span::new(file, base + lo, base + hi);
    let wanted = match expected.len() {
        0 => "something else".to_string(),
        1 => expected[0].to_string(),
        _ => {
            let (last, rest) = expected.split_last().expect("nonempty");
            format!("{} or {}", rest.join(", "), last)
        }
    };
    let mut d = Diagnostic::error(
        "E0001",
        format!("syntax error: expected {wanted}, found {found}"),
    )
    .at(span, format!("expected {wanted}"));
    let before = text[..lo.min(text.len())].trim_end();
    if ["`<`", "`>`", "`=`", "`!`"].contains(&found.as_str())
        && expected.iter().any(|w| w.starts_with("an operator"))
    {
        d = d.help("comparisons are only allowed as the condition of `if(a < b, value_if_true, value_if_false)`");
    } else if found != "end of file"
        && !before.ends_with([';', '{', '}', ','])
        && expected.iter().any(|w| w.starts_with("an operator"))
    {
        d = d.help("is a `;` missing here?");
    }
    if found == "`import`" && !expected.iter().any(|w| w.contains("`import`")) {
        d = d.help("`import \"file.cell\";` goes at the top level of a file, outside any item");
    }
    if found == "end of file" && text.matches('{').count() > text.matches('}').count() {
        d = d.help("a `}` is missing");
    }
    d
}

type PResult<T> = Result<T, Diagnostic>;

struct Builder {
    file: FileId,
    base: usize,
}

fn pratt() -> &'static PrattParser<Rule> {
    use std::sync::OnceLock;
    static P: OnceLock<PrattParser<Rule>> = OnceLock::new();
    P.get_or_init(|| {
        PrattParser::new()
            .op(Op::infix(Rule::add, Assoc::Left) | Op::infix(Rule::sub, Assoc::Left))
            .op(Op::infix(Rule::mul, Assoc::Left) | Op::infix(Rule::div, Assoc::Left))
            .op(Op::prefix(Rule::neg))
            .op(Op::infix(Rule::pow, Assoc::Right))
    })
}

impl Builder {
    fn span(&self, s: pest::Span) -> Span {
        Span::new(self.file, self.base + s.start(), self.base + s.end())
    }
    fn ident(&self, p: Pair<Rule>) -> Ident {
        Ident {
            name: p.as_str().to_string(),
            span: self.span(p.as_span()),
        }
    }
    fn int(&self, p: Pair<Rule>) -> PResult<Int> {
        let span = self.span(p.as_span());
        match p.as_str().parse::<u64>() {
            Ok(value) if value <= u32::MAX as u64 => Ok(Int { value, span }),
            _ => Err(Diagnostic::error("E0002", "number too large").at(span, "this does not fit")),
        }
    }

    /// One top-level item: an import is recorded, anything else built.
    fn top(&self, p: Pair<Rule>, file: &mut File, diags: &mut Vec<Diagnostic>) {
        if p.as_rule() == Rule::import_decl {
            let s = p.into_inner().nth(1).expect("string");
            let text = s.as_str();
            file.imports
                .push((text[1..text.len() - 1].to_string(), self.span(s.as_span())));
            return;
        }
        // every item's second token is its name
        let name = p
            .clone()
            .into_inner()
            .nth(1)
            .map(|n| n.as_str().to_string());
        match self.item(p) {
            Ok(item) => file.items.push(item),
            Err(d) => {
                diags.push(d);
                file.broken.extend(name);
            }
        }
    }

    fn item(&self, p: Pair<Rule>) -> PResult<Item> {
        match p.as_rule() {
            Rule::cell_def => self.cell_def(p).map(Item::Cell),
            Rule::array_def => self.array_def(p).map(Item::Array),
            Rule::system_def => self.system_def(p).map(Item::System),
            Rule::cell_alias => {
                let span = self.span(p.as_span());
                let mut it = p.into_inner();
                it.next();
                let name = self.ident(it.next().expect("name"));
                it.next();
                let system = self.ident(it.next().expect("system"));
                Ok(Item::CellAlias { name, system, span })
            }
            r => unreachable!("item {r:?}"),
        }
    }

    fn cell_def(&self, p: Pair<Rule>) -> PResult<CellDef> {
        let span = self.span(p.as_span());
        let mut it = p.into_inner();
        it.next(); // kw_cell
        let name = self.ident(it.next().expect("cell name"));
        let mut stmts = Vec::new();
        for s in it {
            stmts.push(self.cell_stmt(s)?);
        }
        Ok(CellDef { name, stmts, span })
    }

    fn cell_stmt(&self, p: Pair<Rule>) -> PResult<CellStmt> {
        let span = self.span(p.as_span());
        let rule = p.as_rule();
        let mut it = p.into_inner();
        Ok(match rule {
            Rule::param_decl => {
                let ModelParam {
                    name,
                    value,
                    tunable,
                    span,
                } = self.param_decl(span, it)?;
                CellStmt::Param {
                    name,
                    value,
                    tunable,
                    span,
                }
            }
            Rule::input_decl => {
                it.next();
                CellStmt::Input {
                    names: it.map(|i| self.ident(i)).collect(),
                    span,
                }
            }
            Rule::state_decl => {
                it.next();
                let name = self.ident(it.next().expect("name"));
                let mut init = None;
                let mut steady = false;
                for p in it {
                    if p.as_rule() == Rule::kw_steady {
                        steady = true;
                    } else {
                        init = Some(self.expr(p)?);
                    }
                }
                CellStmt::State {
                    name,
                    init,
                    steady,
                    span,
                }
            }
            Rule::let_decl => {
                it.next();
                let name = self.ident(it.next().expect("name"));
                let value = self.expr(it.next().expect("value"))?;
                CellStmt::Let { name, value, span }
            }
            Rule::der_eq => {
                it.next();
                let state = self.ident(it.next().expect("state"));
                let value = self.expr(it.next().expect("value"))?;
                CellStmt::Der { state, value, span }
            }
            Rule::force_eq => {
                let k = it.next().expect("kind");
                let kind_span = self.span(k.as_span());
                let kind = match k.as_str() {
                    "force" => ForceKind::Tension,
                    "force_left" => ForceKind::Left,
                    _ => ForceKind::Right,
                };
                let value = self.expr(it.next().expect("value"))?;
                CellStmt::Force {
                    kind,
                    kind_span,
                    value,
                    span,
                }
            }
            r => unreachable!("cell stmt {r:?}"),
        })
    }

    /// `[tunable] param NAME = VALUE;` from the parts of a `param_decl`.
    fn param_decl(&self, span: Span, mut it: pest::iterators::Pairs<Rule>) -> PResult<ModelParam> {
        let mut kw = it.next().expect("keyword");
        let mut tunable = None;
        if kw.as_rule() == Rule::kw_tunable {
            tunable = Some(self.span(kw.as_span()));
            kw = it.next().expect("param");
        }
        debug_assert_eq!(kw.as_rule(), Rule::kw_param);
        let name = self.ident(it.next().expect("name"));
        let value = self.expr(it.next().expect("value"))?;
        Ok(ModelParam {
            name,
            value,
            tunable,
            span,
        })
    }

    fn expr(&self, p: Pair<Rule>) -> PResult<Expr> {
        debug_assert_eq!(p.as_rule(), Rule::expr);
        pratt()
            .map_primary(|q| self.primary(q))
            .map_prefix(|op, rhs| {
                let rhs = rhs?;
                let span = self.span(op.as_span()).to(rhs.span);
                Ok(Expr {
                    kind: ExprKind::Neg(Box::new(rhs)),
                    span,
                })
            })
            .map_infix(|lhs, op, rhs| {
                let (lhs, rhs) = (lhs?, rhs?);
                let op = match op.as_rule() {
                    Rule::add => BinOp::Add,
                    Rule::sub => BinOp::Sub,
                    Rule::mul => BinOp::Mul,
                    Rule::div => BinOp::Div,
                    _ => BinOp::Pow,
                };
                let span = lhs.span.to(rhs.span);
                Ok(Expr {
                    kind: ExprKind::Bin(op, Box::new(lhs), Box::new(rhs)),
                    span,
                })
            })
            .parse(p.into_inner())
    }

    fn primary(&self, p: Pair<Rule>) -> PResult<Expr> {
        let span = self.span(p.as_span());
        match p.as_rule() {
            Rule::number => {
                let v: f64 = p.as_str().parse().unwrap_or(f64::INFINITY);
                if !v.is_finite() {
                    return Err(Diagnostic::error("E0002", "number too large")
                        .at(span, "this is beyond the range of a 64-bit float"));
                }
                Ok(Expr {
                    kind: ExprKind::Num(v),
                    span,
                })
            }
            Rule::ident => Ok(Expr {
                kind: ExprKind::Var(p.as_str().to_string()),
                span,
            }),
            Rule::expr => {
                let mut e = self.expr(p)?;
                e.span = span;
                Ok(e)
            }
            Rule::call => {
                let mut it = p.into_inner();
                let f = self.ident(it.next().expect("function"));
                let args = it.map(|a| self.arg(a)).collect::<PResult<Vec<_>>>()?;
                Ok(Expr {
                    kind: ExprKind::Call(f, args),
                    span,
                })
            }
            r => unreachable!("primary {r:?}"),
        }
    }

    fn arg(&self, p: Pair<Rule>) -> PResult<Expr> {
        let span = self.span(p.as_span());
        let mut it = p.into_inner();
        let lhs = self.expr(it.next().expect("arg"))?;
        let Some(op) = it.next() else {
            return Ok(lhs);
        };
        let rhs = self.expr(it.next().expect("rhs"))?;
        let op = match op.as_str() {
            "<" => CmpOp::Lt,
            "<=" => CmpOp::Le,
            ">" => CmpOp::Gt,
            ">=" => CmpOp::Ge,
            "==" => CmpOp::Eq,
            _ => CmpOp::Ne,
        };
        Ok(Expr {
            kind: ExprKind::Cmp(op, Box::new(lhs), Box::new(rhs)),
            span,
        })
    }

    fn array_def(&self, p: Pair<Rule>) -> PResult<ArrayDef> {
        let span = self.span(p.as_span());
        let mut it = p.into_inner();
        it.next();
        let name = self.ident(it.next().expect("array name"));
        let stmts = it
            .map(|s| self.array_stmt(s))
            .collect::<PResult<Vec<_>>>()?;
        Ok(ArrayDef { name, stmts, span })
    }

    fn system_def(&self, p: Pair<Rule>) -> PResult<SystemDef> {
        let span = self.span(p.as_span());
        let mut it = p.into_inner();
        it.next();
        let name = self.ident(it.next().expect("system name"));
        let mut stmts = Vec::new();
        for s in it {
            let sspan = self.span(s.as_span());
            let rule = s.as_rule();
            let mut parts = s.into_inner();
            if rule == Rule::param_decl {
                stmts.push(SystemStmt::Param(self.param_decl(sspan, parts)?));
                continue;
            }
            parts.next(); // keyword
            stmts.push(match rule {
                Rule::node_decl => {
                    let mut names = Vec::new();
                    let mut kind = None;
                    for q in parts {
                        match q.as_rule() {
                            Rule::ident => names.push(self.ident(q)),
                            _ => {
                                let mut k = q.into_inner();
                                let kw = k.next().expect("node kind");
                                kind = Some(match kw.as_rule() {
                                    Rule::kw_fixed => NodeKindAst::Fixed,
                                    Rule::kw_input => NodeKindAst::Input,
                                    Rule::kw_port => NodeKindAst::Port,
                                    _ => NodeKindAst::Mass(self.expr(k.next().expect("mass"))?),
                                });
                            }
                        }
                    }
                    SystemStmt::Node {
                        names,
                        kind,
                        span: sspan,
                    }
                }
                Rule::element_decl => {
                    let name = self.ident(parts.next().expect("element name"));
                    let target = self.cell_ref(parts.next().expect("element type"))?;
                    parts.next(); // between
                    let left = self.ident(parts.next().expect("left node"));
                    let right = self.ident(parts.next().expect("right node"));
                    SystemStmt::Element {
                        name,
                        target,
                        left,
                        right,
                        span: sspan,
                    }
                }
                _ => {
                    let name = self.ident(parts.next().expect("output name"));
                    let of = self.ident(parts.next().expect("node or element"));
                    let field = self.ident(parts.next().expect("field"));
                    SystemStmt::Output {
                        name,
                        of,
                        field,
                        span: sspan,
                    }
                }
            });
        }
        Ok(SystemDef { name, stmts, span })
    }

    fn index_list(&self, p: Pair<Rule>) -> PResult<Vec<IndexItem>> {
        p.into_inner()
            .map(|i| match i.as_rule() {
                Rule::integer => self.int(i).map(IndexItem::One),
                _ => {
                    let span = self.span(i.as_span());
                    let mut r = i.into_inner();
                    let a = self.int(r.next().expect("lo"))?;
                    let b = self.int(r.next().expect("hi"))?;
                    Ok(IndexItem::Range(a, b, span))
                }
            })
            .collect()
    }

    fn cell_ref(&self, p: Pair<Rule>) -> PResult<CellRef> {
        let span = self.span(p.as_span());
        let mut it = p.into_inner();
        let cell = self.ident(it.next().expect("cell"));
        let params = it
            .map(|s| {
                let mut s = s.into_inner();
                let n = self.ident(s.next().expect("name"));
                Ok((n, self.expr(s.next().expect("value"))?))
            })
            .collect::<PResult<Vec<_>>>()?;
        Ok(CellRef { cell, params, span })
    }

    fn array_stmt(&self, p: Pair<Rule>) -> PResult<ArrayStmt> {
        let span = self.span(p.as_span());
        let rule = p.as_rule();
        let mut it = p.into_inner();
        if rule == Rule::param_decl {
            return Ok(ArrayStmt::Param(self.param_decl(span, it)?));
        }
        it.next(); // keyword
        Ok(match rule {
            Rule::default_cell => {
                ArrayStmt::DefaultCell(self.cell_ref(it.next().expect("ref"))?, span)
            }
            Rule::cell_override => {
                let idx = self.index_list(it.next().expect("indices"))?;
                ArrayStmt::CellOverride(idx, self.cell_ref(it.next().expect("ref"))?, span)
            }
            Rule::default_mass => {
                ArrayStmt::DefaultMass(self.expr(it.next().expect("mass"))?, span)
            }
            Rule::mass_override => {
                let idx = self.index_list(it.next().expect("indices"))?;
                ArrayStmt::MassOverride(idx, self.expr(it.next().expect("mass"))?, span)
            }
            Rule::fingerprint_stmt => {
                ArrayStmt::Fingerprint(self.fingerprint(it.next().expect("fp")), span)
            }
            Rule::connect_stmt => {
                let cell = self.int(it.next().expect("cell"))?;
                let from = self.int(it.next().expect("from"))?;
                let to = self.int(it.next().expect("to"))?;
                ArrayStmt::Connect {
                    cell,
                    from,
                    to,
                    span,
                }
            }
            Rule::group_stmt => {
                let name = self.ident(it.next().expect("group name"));
                let mut g = GroupDef {
                    name,
                    members: Vec::new(),
                    members_span: span,
                    gain: None,
                    drives: None,
                    span,
                };
                for q in it {
                    match q.as_rule() {
                        Rule::group_members => {
                            g.members_span = self.span(q.as_span());
                            if let Some(list) = q.into_inner().next() {
                                g.members = self.index_list(list)?;
                            }
                        }
                        Rule::group_gain => {
                            let e = q.into_inner().nth(1).expect("gain");
                            g.gain = Some(self.expr(e)?);
                        }
                        Rule::group_drives => {
                            let e = q.into_inner().nth(1).expect("input");
                            g.drives = Some(self.ident(e));
                        }
                        r => unreachable!("group part {r:?}"),
                    }
                }
                ArrayStmt::Group(g)
            }
            r => unreachable!("array stmt {r:?}"),
        })
    }

    fn fingerprint(&self, p: Pair<Rule>) -> FingerprintAst {
        let span = self.span(p.as_span());
        let mut rows = p.into_inner().map(|row| {
            row.into_inner()
                .map(|layer| LayerAst {
                    span: self.span(layer.as_span()),
                    entries: layer
                        .into_inner()
                        .map(|e| (e.as_str().to_string(), self.span(e.as_span())))
                        .collect(),
                })
                .collect::<Vec<_>>()
        });
        let front = rows.next().unwrap_or_default();
        let back = rows.next().unwrap_or_default();
        FingerprintAst { front, back, span }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn precedence_of_power_and_minus() {
        let (f, d) = parse_file(0, "cell C { force = -x^2*3 + 1; }");
        assert!(d.is_empty(), "{d:?}");
        let Item::Cell(c) = &f.items[0] else { panic!() };
        let CellStmt::Force { value, .. } = &c.stmts[0] else {
            panic!()
        };
        // (-(x^2))*3 + 1
        let ExprKind::Bin(BinOp::Add, l, _) = &value.kind else {
            panic!("{value:?}")
        };
        let ExprKind::Bin(BinOp::Mul, n, _) = &l.kind else {
            panic!("{l:?}")
        };
        let ExprKind::Neg(p) = &n.kind else {
            panic!("{n:?}")
        };
        assert!(matches!(p.kind, ExprKind::Bin(BinOp::Pow, _, _)));
    }

    #[test]
    fn every_broken_item_is_reported() {
        let src = "cell A { force = ; }\ncell B { force = 1 }\ncell C { force = 1; }";
        let (f, d) = parse_file(0, src);
        assert_eq!(d.len(), 2, "{d:?}");
        assert_eq!(f.items.len(), 1);
    }
}
