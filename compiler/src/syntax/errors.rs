//! Syntax errors: a pest error turned into a [`Diagnostic`] that names, in the grammar's
//! words, what was expected and what stands there, with a hint for the usual slips.

use super::grammar::Rule;
use crate::diagnostics::{Diagnostic, FileId, Span};

fn rule_name(rule: &Rule) -> Option<&'static str> {
    Some(match rule {
        Rule::EOI => "end of input",
        Rule::file
        | Rule::item
        | Rule::cell_def
        | Rule::cell_alias
        | Rule::cell_preset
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
        Rule::coord_decl
        | Rule::link_decl
        | Rule::point_decl
        | Rule::path_decl
        | Rule::mech_setting
        | Rule::kw_coord
        | Rule::kw_link
        | Rule::kw_point
        | Rule::kw_path
        | Rule::kw_gravity
        | Rule::kw_kinetic
        | Rule::kw_potential => {
            "a mechanism statement (`coord`, `link`, `point`, `path`, `gravity`, `kinetic`, `potential`)"
        }
        Rule::node_kind | Rule::kw_fixed | Rule::kw_port => "`fixed`, `input`, `port` or `mass …`",
        Rule::between | Rule::along | Rule::kw_between | Rule::kw_along => {
            "`between NODE NODE` or `along COORDINATE|PATH`"
        }
        Rule::kw_ref => "`ref`",
        Rule::field_ref => "`node.field`, `element.field` or an expression",
        Rule::coord_rate | Rule::coord_limits | Rule::kw_rate | Rule::kw_limits => {
            "`rate …` or `limits [lo, hi]`"
        }
        Rule::joint_kind | Rule::kw_revolute | Rule::kw_prismatic => "`revolute` or `prismatic`",
        Rule::link_on
        | Rule::link_at
        | Rule::link_axis
        | Rule::kw_on
        | Rule::kw_at
        | Rule::kw_axis => "`on LINK`, `at (x, z)` or `axis (x, z)`",
        Rule::kw_world => "`world`",
        Rule::link_prop => "a link property (`length`, `com`, `mass`, `inertia`, `gravity`)",
        Rule::vec2 => "a pair `(x, z)`",
        Rule::path_point | Rule::kw_wraps => "a point (optionally `POINT wraps LINK`)",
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

pub(super) fn syntax_error(
    file: FileId,
    base: usize,
    e: pest::error::Error<Rule>,
    text: &str,
) -> Diagnostic {
    use pest::error::InputLocation;
    let (lo, hi) = match e.location {
        InputLocation::Pos(p) => (p, p),
        InputLocation::Span((a, b)) => (a, b),
    };
    let expected = expected(&e.variant);
    let (found, len) = found(&text[lo.min(text.len())..]);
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
    let d = Diagnostic::error(
        "E0001",
        format!("syntax error: expected {wanted}, found {found}"),
    )
    .at(span, format!("expected {wanted}"));
    hints(d, &expected, &found, text, lo)
}

/// What the parser expected, in the grammar's words, each once.
fn expected(variant: &pest::error::ErrorVariant<Rule>) -> Vec<&'static str> {
    let mut expected: Vec<&'static str> = Vec::new();
    if let pest::error::ErrorVariant::ParsingError { positives, .. } = variant {
        for n in positives.iter().filter_map(rule_name) {
            if !expected.contains(&n) {
                expected.push(n);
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
    expected
}

/// What stands at the start of `rest`, as the message names it (a whole word or number,
/// else one character, or the end of file), and its length in bytes.
fn found(rest: &str) -> (String, usize) {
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
    (found, len)
}

/// The help for the usual slips: a comparison outside `if`, a missing `;`, an `import`
/// inside an item, a missing `}`.
fn hints(mut d: Diagnostic, expected: &[&str], found: &str, text: &str, lo: usize) -> Diagnostic {
    let before = text[..lo.min(text.len())].trim_end();
    if ["`<`", "`>`", "`=`", "`!`"].contains(&found)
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
