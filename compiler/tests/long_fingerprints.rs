//! Long fingerprint masks: a mask far wider than the layer before it is one located error,
//! found before the mask is decoded, and a fingerprint with many faulty entries reports a
//! bounded number of errors (each shows the fingerprint's line, so one error per entry
//! grows with the square of the text). Every run is guarded against a hang by a generous
//! deadline (a guard, not a timing assertion).

use std::sync::mpsc;
use std::time::Duration;

use cellc::topology::fingerprint::MAX_ERRORS;
use cellc::topology::Fingerprint;

/// Run `f` on its own thread; fail if it has not finished after `secs` seconds.
fn guarded<T: Send + 'static>(secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(secs))
        .unwrap_or_else(|_| panic!("no answer after {secs} s: hung"))
}

fn wide_mask_model(digits: usize) -> String {
    format!(
        "cell S {{ param k = 1.0; input theta; force = k*(xR - xL) + theta; }}\n\
         array A {{ cell = S; mass = 1.0; fingerprint = [# | 3 | {} ; 2 | 1 | #]; }}\n",
        "1".repeat(digits)
    )
}

#[test]
fn a_20000_digit_mask_over_one_cell_is_one_error_at_the_mask() {
    let text = wide_mask_model(20_000);
    let (codes, rendered) = guarded(120, move || {
        let c = cellc::compile_str("wide.cell", &text);
        let codes: Vec<&str> = c.diagnostics.iter().map(|d| d.code).collect();
        (
            codes.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
            c.sources.render(&c.diagnostics, false),
        )
    });
    assert_eq!(
        codes,
        vec!["E0300"],
        "{}",
        &rendered[..rendered.len().min(2000)]
    );
    assert!(
        rendered
            .contains("mask of layer 3 is 20000 hex digits wide, but only 1 cell leaves layer 2"),
        "{}",
        &rendered[..rendered.len().min(2000)]
    );
    assert!(rendered.contains("wide.cell:2:56"), "located at the mask");
    assert!(
        rendered.contains("at most 1 hex digit"),
        "says how wide it may be"
    );
    // the report shows the line once: it is not a copy of the line per faulty bit
    assert!(
        rendered.len() < 3 * 20_000 + 2_000,
        "{} bytes",
        rendered.len()
    );
}

#[test]
fn a_mask_one_digit_too_wide_names_the_width() {
    // 5 cells need 2 digits; `&1F` is fine, `100` is 3 digits
    let (_, r) = cellc::fingerprint_str("fp", "[# | &1F ; 5 | #]");
    assert!(r.is_ok());
    let (_, r) = cellc::fingerprint_str("fp", "[# | 001F | 1 ; 5 | 1 | #]");
    assert!(r.is_ok(), "leading zeros do not count");
    let (sources, r) = cellc::fingerprint_str("fp", "[# | 100 | 1 ; 5 | 1 | #]");
    let d = r.unwrap_err();
    let text = sources.render(&d, false);
    assert_eq!(d.len(), 1, "{text}");
    assert!(
        text.contains("3 hex digits wide, but only 5 cells leave layer 1"),
        "{text}"
    );
    // within the width, a bit beyond the last cell is still the per-bit error
    let (sources, r) = cellc::fingerprint_str("fp", "[# | 3F | 1 ; 5 | 1 | #]");
    let text = sources.render(&r.unwrap_err(), false);
    assert!(
        text.contains("takes cell 6 of the previous layer"),
        "{text}"
    );
}

#[test]
fn many_faulty_entries_give_a_bounded_report() {
    // 4,000 masses in layer 3 each take the same 4 cells of layer 2: every mass after the
    // first takes cells twice (one error per mass, and at most MAX_ERRORS in all)
    let n = 4_000;
    let text = format!(
        "[# | F | {} | {} ; 4 | 4 | {} | #]",
        vec!["F"; n].join(", "),
        "F".repeat(n / 4),
        vec!["1"; n].join(", ")
    );
    let (count, rendered) = guarded(120, move || {
        let (sources, r) = cellc::fingerprint_str("fp", &text);
        let d = r.unwrap_err();
        (d.len(), sources.render(&d, false))
    });
    assert_eq!(count, MAX_ERRORS);
    assert!(
        rendered.contains("more errors in this fingerprint are not shown"),
        "{}",
        &rendered[..rendered.len().min(3000)]
    );
}

#[test]
fn a_valid_20000_digit_layer_round_trips() {
    let digits = 20_000;
    let text = format!("[# | {} ; {} | #]", "F".repeat(digits), 4 * digits);
    let (same, cells) = guarded(120, move || {
        let (_, r) = cellc::fingerprint_str("fp", &text);
        let fp = r.expect("valid");
        let t = fp.to_topology();
        let back = Fingerprint::from_topology(&t).expect("layered");
        (back.fingerprint.to_string() == text, t.cells())
    });
    assert!(same);
    assert_eq!(cells, 80_000);
}
