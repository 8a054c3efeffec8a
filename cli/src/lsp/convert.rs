//! Between the compiler's byte offsets and the protocol's positions (a line and a column
//! in UTF-16 code units, the protocol's default), and the compiler's diagnostics and symbol
//! kinds in the protocol's types.

use cellc::diagnostics::{Diagnostic, Severity, Span};
use cellc::ide::SymbolKind;
use lsp_types as lsp;

/// The position of byte `offset` of `text` (clamped to the text).
pub fn position(text: &str, offset: usize) -> lsp::Position {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count();
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    let col: usize = before[start..].chars().map(char::len_utf16).sum();
    lsp::Position::new(line as u32, col as u32)
}

/// The byte offset of position `p` in `text` (clamped to its line and the text).
pub fn offset(text: &str, p: lsp::Position) -> usize {
    let mut start = 0;
    for _ in 0..p.line {
        match text[start..].find('\n') {
            Some(i) => start += i + 1,
            None => return text.len(),
        }
    }
    let mut units = 0;
    for (i, c) in text[start..].char_indices() {
        if units >= p.character as usize || c == '\n' {
            return start + i;
        }
        units += c.len_utf16();
    }
    text.len()
}

pub fn range(text: &str, lo: usize, hi: usize) -> lsp::Range {
    lsp::Range::new(position(text, lo), position(text, hi))
}

/// The whole of `text`.
pub fn whole(text: &str) -> lsp::Range {
    range(text, 0, text.len())
}

/// Diagnostic `d` in the protocol's form, its primary span in `text`; `related` locates the
/// other labels (in any file).
pub fn diagnostic(
    d: &Diagnostic,
    text: &str,
    span: Option<Span>,
    related: Vec<lsp::DiagnosticRelatedInformation>,
) -> lsp::Diagnostic {
    let mut message = d.message.clone();
    for n in &d.notes {
        message.push('\n');
        message.push_str(n);
    }
    let primary = d
        .labels
        .iter()
        .find(|l| l.primary)
        .map(|l| l.message.as_str());
    if let Some(p) = primary.filter(|p| !p.is_empty()) {
        message = format!("{message}\n({p})");
    }
    lsp::Diagnostic {
        range: span.map_or_else(lsp::Range::default, |s| range(text, s.lo, s.hi)),
        severity: Some(match d.severity {
            Severity::Error => lsp::DiagnosticSeverity::ERROR,
            Severity::Warning => lsp::DiagnosticSeverity::WARNING,
        }),
        code: Some(lsp::NumberOrString::String(d.code.to_string())),
        source: Some("cellc".into()),
        message,
        related_information: (!related.is_empty()).then_some(related),
        ..Default::default()
    }
}

pub fn symbol_kind(k: SymbolKind) -> lsp::SymbolKind {
    use SymbolKind as K;
    match k {
        K::Cell => lsp::SymbolKind::CLASS,
        K::Array | K::System => lsp::SymbolKind::STRUCT,
        K::Param => lsp::SymbolKind::CONSTANT,
        K::Input | K::Output => lsp::SymbolKind::PROPERTY,
        K::State | K::Let | K::Coord => lsp::SymbolKind::VARIABLE,
        K::Node | K::Point => lsp::SymbolKind::FIELD,
        K::Element | K::Group => lsp::SymbolKind::OBJECT,
        K::Link | K::Path => lsp::SymbolKind::OBJECT,
        K::Import => lsp::SymbolKind::MODULE,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_count_utf16_units_and_round_trip() {
        let text = "ab\n// λ𝄞x\ny";
        let at = text.find('x').unwrap();
        // λ is one unit, 𝄞 two
        assert_eq!(position(text, at), lsp::Position::new(1, 6));
        assert_eq!(offset(text, lsp::Position::new(1, 6)), at);
        assert_eq!(offset(text, lsp::Position::new(9, 0)), text.len());
        assert_eq!(offset(text, lsp::Position::new(0, 99)), 2);
    }
}
