//! `cellarray!` compile-fail and pass cases (trybuild). The expected compiler output is in
//! `runtime/tests/ui/*.stderr`; regenerate it only with `TRYBUILD=overwrite cargo test -p cellarray
//! --test macro_ui`.

#[test]
fn ui() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
    t.pass("tests/ui_pass/*.rs");
}
