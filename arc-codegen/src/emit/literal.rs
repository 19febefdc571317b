//! Number literals that read back to the same `f64` in C99 and in Rust.

/// The shortest decimal that round-trips (Rust's `{:e}`: `1e0`, `-2.5e-3`),
/// parenthesised when negative so that it can follow any operator. Valid in
/// both C99 (`strtod` is correctly rounded in GCC and Clang) and Rust, where a
/// literal in exponent form is an `f64`.
pub(crate) fn number(v: f64) -> String {
    debug_assert!(v.is_finite(), "non-finite literal");
    if v.is_sign_negative() {
        format!("(-{:e})", -v)
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn literals_round_trip() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            1e-300,
            5e-324,
            1.7976931348623157e308,
            -2.5e-3,
        ] {
            let s = number(v);
            let body = s.trim_start_matches('(').trim_end_matches(')');
            let back: f64 = body.parse().expect("parses");
            assert_eq!(back.to_bits(), v.to_bits(), "{v} printed as {s}");
        }
    }
}
