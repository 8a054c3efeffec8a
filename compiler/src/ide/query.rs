//! Answers about one place in a model: the hover text of a definition (Markdown) and the
//! completions at a byte offset.

use super::index::{Index, SymbolKind};
use crate::diagnostics::{FileId, SourceMap};
use crate::ir::Module;

/// The keywords of the language (`compiler/grammar/cell.pest`).
pub const KEYWORDS: &[&str] = &[
    "import",
    "cell",
    "array",
    "system",
    "param",
    "tunable",
    "input",
    "state",
    "steady",
    "let",
    "der",
    "force",
    "force_left",
    "force_right",
    "mass",
    "fingerprint",
    "connect",
    "group",
    "gain",
    "drives",
    "node",
    "element",
    "between",
    "output",
    "fixed",
    "port",
    "along",
    "ref",
    "coord",
    "rate",
    "limits",
    "link",
    "revolute",
    "prismatic",
    "on",
    "at",
    "axis",
    "world",
    "point",
    "path",
    "wraps",
    "gravity",
    "kinetic",
    "potential",
];

/// The built-in functions of expressions, and those of a mechanism's outputs.
pub const FUNCTIONS: &[&str] = &[
    "exp", "ln", "sqrt", "sin", "cos", "tan", "tanh", "abs", "min", "max", "if", "delay", "x", "z",
    "length", "moment",
];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CompletionKind {
    Keyword,
    Function,
    /// A cell type, an array or a system.
    Item,
    /// A param in an override list `Cell(…)`.
    Param,
    /// A name of the enclosing cell, array or system.
    Local,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Completion {
    pub label: String,
    pub kind: CompletionKind,
    pub detail: String,
}

fn text_of(sources: &SourceMap, span: crate::diagnostics::Span) -> &str {
    let text = sources.text(span.file);
    text.get(span.lo..span.hi).unwrap_or("").trim()
}

/// The hover text of definition `def` (Markdown): what it is, where it is from, and, when the
/// file checked (`module`), the values sema folded.
pub fn hover(ix: &Index, def: usize, sources: &SourceMap, module: Option<&Module>) -> String {
    let d = &ix.defs[def];
    let from = sources.name(d.span.file);
    let kind = format!("{:?}", d.kind).to_lowercase();
    let mut out = format!("**{kind}** `{}` — from `{from}`\n\n", d.name);
    let code = |s: &str| format!("```cell\n{s}\n```\n");
    match d.kind {
        SymbolKind::Cell => out.push_str(&cell_hover(ix, def, sources, module)),
        SymbolKind::Array => match module.and_then(|m| m.array(&d.name)) {
            Some(a) => {
                out.push_str(&format!(
                    "{} cells, {} masses, {} control inputs\n\n",
                    a.topology.cells(),
                    a.topology.masses,
                    a.controls.len()
                ));
                if let Some(fp) = &a.fingerprint {
                    out.push_str(&format!("fingerprint `{fp}`\n"));
                }
            }
            None => out.push_str("(the file has errors: counts once it checks)\n"),
        },
        SymbolKind::Param => {
            out.push_str(&code(text_of(sources, d.full)));
            let tunable = text_of(sources, d.full).starts_with("tunable");
            out.push_str(&format!(
                "\ntunable: {}\n",
                if tunable { "yes" } else { "no" }
            ));
            if let Some(v) = param_value(ix, def, module) {
                out.push_str(&format!("\nvalue: `{v}`\n"));
            }
        }
        SymbolKind::Import => {
            let target = d.target.map_or("(not read)", |t| sources.name(t));
            out.push_str(&format!("brings in `{target}`\n"));
        }
        _ => out.push_str(&code(text_of(sources, d.full))),
    }
    if let Some(p) = d.parent {
        out.push_str(&format!("\nin {:?} `{}`\n", ix.defs[p].kind, ix.defs[p].name).to_lowercase());
    }
    out
}

/// The folded value of a cell type's param, when the file checked.
fn param_value(ix: &Index, def: usize, module: Option<&Module>) -> Option<f64> {
    let cell = ix.defs[ix.defs[def].parent?].name.as_str();
    let ct = module?.cell(cell)?;
    let i = ct.params.iter().position(|p| p.name == ix.defs[def].name)?;
    ct.eval_params(&[]).get(i).copied()
}

fn cell_hover(ix: &Index, def: usize, sources: &SourceMap, module: Option<&Module>) -> String {
    let d = &ix.defs[def];
    let mut out = String::new();
    if let Some(ct) = module.and_then(|m| m.cell(&d.name)) {
        let values = ct.eval_params(&[]);
        let params: Vec<String> = ct
            .params
            .iter()
            .zip(&values)
            .map(|(p, v)| format!("`{} = {v}`", p.name))
            .collect();
        let names = |xs: Vec<&str>| {
            xs.iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        out.push_str(&format!("params: {}\n\n", params.join(", ")));
        out.push_str(&format!(
            "inputs: {}\n\n",
            names(ct.inputs.iter().map(|i| i.name.as_str()).collect())
        ));
        out.push_str(&format!(
            "states: {}\n",
            names(ct.states.iter().map(|s| s.name.as_str()).collect())
        ));
        return out;
    }
    let of = |k: SymbolKind| {
        let xs: Vec<String> = ix
            .children(def)
            .filter(|(_, c)| c.kind == k)
            .map(|(_, c)| format!("`{}`", c.name))
            .collect();
        xs.join(", ")
    };
    let params: Vec<&str> = ix
        .children(def)
        .filter(|(_, c)| c.kind == SymbolKind::Param)
        .map(|(_, c)| text_of(sources, c.full))
        .collect();
    out.push_str(&format!("params:\n```cell\n{}\n```\n", params.join("\n")));
    out.push_str(&format!(
        "inputs: {}\n\nstates: {}\n",
        of(SymbolKind::Input),
        of(SymbolKind::State)
    ));
    out
}

/// The completions at byte `at` of `file` (`text` its text).
pub fn completions(ix: &Index, file: FileId, text: &str, at: usize) -> Vec<Completion> {
    let item = |kind, label: &str, detail: &str| Completion {
        label: label.to_string(),
        kind,
        detail: detail.to_string(),
    };
    if let Some(cell) = override_list_at(text, at).and_then(|n| ix.item(n)) {
        return ix
            .children(cell)
            .filter(|(_, d)| d.kind == SymbolKind::Param)
            .map(|(_, d)| {
                item(
                    CompletionKind::Param,
                    &d.name,
                    &format!("param of {}", ix.defs[cell].name),
                )
            })
            .collect();
    }
    let mut out: Vec<Completion> = KEYWORDS
        .iter()
        .map(|k| item(CompletionKind::Keyword, k, "keyword"))
        .collect();
    out.extend(
        FUNCTIONS
            .iter()
            .map(|f| item(CompletionKind::Function, f, "function")),
    );
    for d in ix
        .defs
        .iter()
        .filter(|d| d.parent.is_none() && d.kind != SymbolKind::Import)
    {
        out.push(item(
            CompletionKind::Item,
            &d.name,
            &format!("{:?}", d.kind).to_lowercase(),
        ));
    }
    let enclosing = ix.defs.iter().position(|d| {
        d.parent.is_none() && d.full.file == file && d.full.lo <= at && at <= d.full.hi
    });
    if let Some(e) = enclosing {
        for (_, d) in ix.children(e) {
            out.push(item(
                CompletionKind::Local,
                &d.name,
                &format!("{:?}", d.kind).to_lowercase(),
            ));
        }
    }
    out
}

/// When byte `at` is inside an unclosed `Name(` of the statement it is in: `Name`.
fn override_list_at(text: &str, at: usize) -> Option<&str> {
    let before = text.get(..at)?;
    let mut depth = 0usize;
    for (i, c) in before.char_indices().rev() {
        match c {
            ')' => depth += 1,
            '(' if depth > 0 => depth -= 1,
            '(' => {
                let head = before[..i].trim_end();
                let start = head
                    .trim_end_matches(|c: char| c.is_ascii_alphanumeric() || c == '_')
                    .len();
                let name = &head[start..];
                return (!name.is_empty()).then_some(name);
            }
            ';' | '{' | '}' => return None,
            _ => {}
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ide::Index;

    fn index(text: &str) -> Index {
        let (f, d) = crate::syntax::parse_file(0, text);
        assert!(d.is_empty(), "{d:?}");
        Index::build(&[(0, &f)], |_, _| None)
    }

    const MODEL: &str = "cell S { param k = 2; input u; force = k*(xR - xL) + u; }\n\
                         array A { cell = S(k = 3); fingerprint = [# | 1 ; 1 | #]; }\n";

    #[test]
    fn uses_resolve_to_their_definitions() {
        let ix = index(MODEL);
        let k = ix.def_at(0, MODEL.find("k =").unwrap()).unwrap();
        let refs = ix.references(k);
        // the definition, the use in the force, the override in the array
        assert_eq!(refs.len(), 3, "{refs:?}");
        let s = ix.def_at(0, MODEL.find("S(k").unwrap()).unwrap();
        assert_eq!(ix.defs[s].name, "S");
        assert_eq!(ix.defs[s].kind, SymbolKind::Cell);
    }

    #[test]
    fn hover_tells_an_arrays_counts_and_a_cells_folded_params() {
        let a = crate::ide::Analysis::new("m.cell", MODEL, std::path::Path::new("."), None);
        assert!(
            !a.compilation.has_errors(),
            "{}",
            a.compilation.render(false)
        );
        let module = a.compilation.module.as_ref();
        let at = |s: &str| a.index.def_at(0, MODEL.find(s).unwrap()).unwrap();
        let array = hover(&a.index, at("A {"), &a.compilation.sources, module);
        assert!(array.contains("1 cells, 2 masses"), "{array}");
        assert!(array.contains("fingerprint `[# | 1 ; 1 | #]`"), "{array}");
        let cell = hover(&a.index, at("S {"), &a.compilation.sources, module);
        assert!(cell.contains("`k = 2`") && cell.contains("`u`"), "{cell}");
        // without a checked module (a file with errors), the params as written
        let cell = hover(&a.index, at("S {"), &a.compilation.sources, None);
        assert!(cell.contains("param k = 2;"), "{cell}");
    }

    #[test]
    fn an_override_list_completes_the_cells_params() {
        let ix = index(MODEL);
        let at = MODEL.find("S(k").unwrap() + 2;
        let c = completions(&ix, 0, MODEL, at);
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].label, "k");
        assert_eq!(c[0].kind, CompletionKind::Param);
        let top = completions(&ix, 0, MODEL, 0);
        assert!(top.iter().any(|c| c.label == "fingerprint"));
        assert!(top
            .iter()
            .any(|c| c.label == "S" && c.kind == CompletionKind::Item));
    }
}
