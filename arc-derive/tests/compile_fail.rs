//! The macros' mistakes, one rule per file in `tests/ui/` with the expected
//! compiler output (`.stderr`: the message and the span under the user's
//! tokens), plus one plant that must compile and run against only this crate
//! and `arc`. Regenerate the expected output with `TRYBUILD=overwrite cargo
//! test -p arc-derive --test compile_fail`, then read every changed `.stderr`.

#[test]
fn ui() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
    t.pass("tests/ui/pass/*.rs");
}
