//! Fuzz target: the basis-expression parser, printer and evaluator.
//!
//! Input: UTF-8 text, parsed with the constants `P = 0.06` and `w = 3`.
//! Properties: [`parse`] never panics; an error's span lies inside the input
//! on character boundaries and its message and caret rendering do not panic;
//! an accepted expression prints to source that parses back to the same tree,
//! and evaluating it (f64 and first-order duals) does not panic.
#![no_main]

use std::collections::BTreeMap;

use arc_codegen::expr::parse;
use arc_core::Dual;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else {
        return;
    };
    let constants = BTreeMap::from([("P".to_string(), 0.06), ("w".to_string(), 3.0)]);
    match parse(src, &constants) {
        Err(e) => {
            let span = e.span();
            assert!(span.start <= span.end && span.end <= src.len());
            assert!(src.is_char_boundary(span.start) && src.is_char_boundary(span.end));
            assert!(e.line() >= 1 && e.column() >= 1 && !e.message().is_empty());
            let _ = (e.to_string(), e.render(src));
        }
        Ok(expr) => {
            let printed = expr.to_string();
            let back = parse(&printed, &constants);
            assert_eq!(back.as_ref(), Ok(&expr), "`{src}` printed as `{printed}`");
            for (y, t) in [(0.0, 0.0), (0.03, 1.5), (-1e3, 1e9)] {
                let yr = [0.5 * y, -t, 1e3];
                let _ = expr.eval(y, t, &yr);
                let d = |v: f64, slot: usize| Dual::<f64, 3>::variable(v, slot);
                let dyr = [d(yr[0], 2), d(yr[1], 2), d(yr[2], 2)];
                let _ = expr.eval(d(y, 0), d(t, 1), &dyr);
            }
        }
    }
});
