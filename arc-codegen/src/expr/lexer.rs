//! Lexer: splits the source into tokens.
//!
//! ```text
//! token  = number | name | "+" | "-" | "*" | "/" | "^" | "(" | ")" | ","
//! number = digits [ "." [ digits ] ] [ exponent ]
//!        | "." digits [ exponent ]
//! exponent = ( "e" | "E" ) [ "+" | "-" ] digits
//! digits = ( "0" … "9" )+
//! name   = ( letter | "_" ) ( letter | digit | "_" )*     (ASCII letters only)
//! ```
//!
//! Whitespace (any Unicode white space) separates tokens and is otherwise
//! ignored. A number has no sign: `-2` is a minus token and a number. A number
//! may not be followed directly by a letter, digit, `_` or `.` (`2pi`, `1.2.3`
//! and `1e` are malformed rather than split), and it must be finite: `1e400`
//! is an error, not infinity. The comma is never valid in the grammar; it is a
//! token only so that `sin(y, t)` can be reported as a call with too many
//! arguments.

use super::error::{ExprError, ExprErrorKind};

/// The kind of a token, with its value for numbers and names.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Tok<'a> {
    Num(f64),
    Name(&'a str),
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    LParen,
    RParen,
    Comma,
}

/// A token and its byte range in the source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Token<'a> {
    pub(crate) tok: Tok<'a>,
    pub(crate) start: usize,
    pub(crate) end: usize,
}

impl Token<'_> {
    /// The token's byte range.
    pub(crate) fn span(self) -> core::ops::Range<usize> {
        self.start..self.end
    }
}

/// The tokens before the first lexical error, and that error if there is one.
///
/// The parser reports the error only when it reaches it, so that the earliest
/// mistake in the source is the one reported.
#[derive(Debug)]
pub(crate) struct Tokens<'a> {
    pub(crate) tokens: Vec<Token<'a>>,
    pub(crate) error: Option<ExprError>,
}

/// Splits `src` into tokens; stops at the first lexical error.
pub(crate) fn tokenize(src: &str) -> Tokens<'_> {
    let mut tokens = Vec::new();
    let mut i = 0;
    while let Some(c) = src[i..].chars().next() {
        let start = i;
        let single = match c {
            '+' => Some(Tok::Plus),
            '-' => Some(Tok::Minus),
            '*' => Some(Tok::Star),
            '/' => Some(Tok::Slash),
            '^' => Some(Tok::Caret),
            '(' => Some(Tok::LParen),
            ')' => Some(Tok::RParen),
            ',' => Some(Tok::Comma),
            _ => None,
        };
        let tok = if let Some(tok) = single {
            i += 1;
            tok
        } else if c.is_whitespace() {
            i += c.len_utf8();
            continue;
        } else if c.is_ascii_digit() || c == '.' {
            match scan_number(src, start) {
                Ok((value, end)) => {
                    i = end;
                    Tok::Num(value)
                }
                Err(error) => {
                    return Tokens {
                        tokens,
                        error: Some(error),
                    }
                }
            }
        } else if c.is_ascii_alphabetic() || c == '_' {
            i = scan_while(src, start, is_name_byte);
            Tok::Name(&src[start..i])
        } else {
            let end = start + c.len_utf8();
            let error = ExprError::new(
                ExprErrorKind::UnexpectedChar,
                src,
                start..end,
                unexpected_char_message(c),
            );
            return Tokens {
                tokens,
                error: Some(error),
            };
        };
        tokens.push(Token { tok, start, end: i });
    }
    Tokens {
        tokens,
        error: None,
    }
}

/// Whether `name` is spelled like a name of the language (see the module docs).
pub(crate) fn is_identifier(name: &str) -> bool {
    let mut bytes = name.bytes();
    matches!(bytes.next(), Some(b) if b.is_ascii_alphabetic() || b == b'_')
        && bytes.all(is_name_byte)
}

fn is_name_byte(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

/// The first index `>= i` whose byte does not satisfy `pred` (or the length).
fn scan_while(src: &str, mut i: usize, pred: impl Fn(u8) -> bool) -> usize {
    let bytes = src.as_bytes();
    while i < bytes.len() && pred(bytes[i]) {
        i += 1;
    }
    i
}

/// Scans the number starting at `start` (a digit or `.`); returns its value and end.
fn scan_number(src: &str, start: usize) -> Result<(f64, usize), ExprError> {
    let bytes = src.as_bytes();
    let digit = |b: u8| b.is_ascii_digit();
    let int_end = scan_while(src, start, digit);
    let mut i = int_end;
    let mut has_digits = int_end > start;
    if bytes.get(i) == Some(&b'.') {
        let frac_end = scan_while(src, i + 1, digit);
        has_digits |= frac_end > i + 1;
        i = frac_end;
    }
    // An exponent is `e`, an optional sign and digits. `e` glued to the number
    // but followed by letters (as in `2exp(y)`) starts a name, reported below.
    let mut bad_exponent = None;
    if has_digits && matches!(bytes.get(i), Some(b'e' | b'E')) {
        let signed = matches!(bytes.get(i + 1), Some(b'+' | b'-'));
        let digits_start = i + 1 + usize::from(signed);
        let digits_end = scan_while(src, digits_start, digit);
        if digits_end > digits_start {
            i = digits_end;
        } else if signed || !bytes.get(i + 1).is_some_and(|&b| is_name_byte(b)) {
            bad_exponent = Some(&src[i..i + 1]);
            i = digits_start;
        }
    }
    let number_end = i;
    let end = scan_while(src, i, |b| is_name_byte(b) || b == b'.');
    let text = &src[start..end];
    let malformed = |why: String| {
        let message = format!("number `{text}` is malformed: {why}");
        Err(ExprError::new(
            ExprErrorKind::MalformedNumber,
            src,
            start..end,
            message,
        ))
    };
    if !has_digits {
        return malformed("expected a digit before or after the decimal point".into());
    }
    if let Some(e) = bad_exponent {
        return malformed(format!("expected digits after the exponent `{e}`"));
    }
    let number = &src[start..number_end];
    if end > number_end {
        let rest = &src[number_end..end];
        return if rest.starts_with(|c: char| c.is_ascii_alphabetic()) && is_identifier(rest) {
            malformed(format!(
                "a number cannot be followed directly by a name; write `{number}*{rest}` for a product"
            ))
        } else {
            malformed(format!("`{rest}` cannot follow `{number}`"))
        };
    }
    match number.parse::<f64>() {
        Ok(value) if value.is_finite() => Ok((value, end)),
        Ok(_) => Err(ExprError::new(
            ExprErrorKind::NumberOutOfRange,
            src,
            start..end,
            format!(
                "number `{number}` is out of range: it is larger than the largest \
                 64-bit float (about 1.8e308)"
            ),
        )),
        Err(_) => malformed("it is not a valid decimal number".into()),
    }
}

/// The message for a character that starts no token, with a hint for the
/// look-alikes that come with text copied from papers.
fn unexpected_char_message(c: char) -> String {
    let shown = if c.is_control() {
        format!("U+{:04X}", u32::from(c))
    } else if c.is_ascii() {
        format!("`{c}`")
    } else {
        format!("`{c}` (U+{:04X})", u32::from(c))
    };
    let advice = match c {
        'π' => "write `pi`",
        '×' | '·' | '∙' | '⋅' => "write `*` for a product",
        '−' | '–' | '—' => "write `-` for a minus sign",
        '÷' => "write `/` for a division",
        '²' => "write `^2` for a square",
        '³' => "write `^3` for a cube",
        '[' | ']' | '{' | '}' => "use `(` and `)` for grouping",
        _ => "expected a number, a name, an operator (+ - * / ^) or a parenthesis",
    };
    format!("unexpected character {shown}: {advice}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toks(src: &str) -> Vec<Tok<'_>> {
        let t = tokenize(src);
        assert_eq!(t.error, None, "unexpected error for {src:?}");
        t.tokens.into_iter().map(|t| t.tok).collect()
    }

    fn err(src: &str) -> ExprError {
        tokenize(src).error.expect("expected a lexical error")
    }

    #[test]
    fn numbers_in_every_form() {
        use Tok::Num;
        let cases: [(&str, f64); 9] = [
            ("1", 1.0),
            ("2.5", 2.5),
            (".5", 0.5),
            ("1.", 1.0),
            ("1e-3", 1e-3),
            ("6.02E23", 6.02e23),
            ("1e+2", 100.0),
            ("007", 7.0),
            ("1e-400", 0.0),
        ];
        for (src, value) in cases {
            assert_eq!(toks(src), [Num(value)], "{src}");
        }
    }

    #[test]
    fn operators_names_and_whitespace() {
        use Tok::*;
        assert_eq!(
            toks(" \t2*sin( y_1 )\n- t^x2,/+ "),
            [
                Num(2.0),
                Star,
                Name("sin"),
                LParen,
                Name("y_1"),
                RParen,
                Minus,
                Name("t"),
                Caret,
                Name("x2"),
                Comma,
                Slash,
                Plus
            ]
        );
        assert_eq!(toks("\u{a0}_k\u{2003}"), [Name("_k")]);
        assert_eq!(toks(""), []);
    }

    #[test]
    fn spans_are_byte_ranges() {
        let t = tokenize("ab + 1.5");
        let spans: Vec<_> = t.tokens.iter().map(|t| (t.start, t.end)).collect();
        assert_eq!(spans, [(0, 2), (3, 4), (5, 8)]);
    }

    #[test]
    fn malformed_numbers() {
        let cases = [
            (
                "1e",
                1,
                "number `1e` is malformed: expected digits after the exponent `e`",
            ),
            (
                "2*1E+",
                3,
                "number `1E+` is malformed: expected digits after the exponent `E`",
            ),
            (
                "y + .",
                5,
                "number `.` is malformed: expected a digit before or after",
            ),
            (
                "1.2.3",
                1,
                "number `1.2.3` is malformed: `.3` cannot follow `1.2`",
            ),
            (
                "2pi",
                1,
                "cannot be followed directly by a name; write `2*pi` for a product",
            ),
            ("2exp(y)", 1, "write `2*exp` for a product"),
            (
                "1_000",
                1,
                "number `1_000` is malformed: `_000` cannot follow `1`",
            ),
        ];
        for (src, column, message) in cases {
            let e = err(src);
            assert_eq!(e.kind(), ExprErrorKind::MalformedNumber, "{src}");
            assert_eq!(e.column(), column, "{src}");
            assert!(e.message().contains(message), "{src}: {}", e.message());
        }
    }

    #[test]
    fn huge_numbers_are_out_of_range() {
        let e = err("y * 1e400");
        assert_eq!((e.kind(), e.column()), (ExprErrorKind::NumberOutOfRange, 5));
        assert!(e.message().starts_with("number `1e400` is out of range"));
        let digits = "9".repeat(400);
        assert_eq!(err(&digits).kind(), ExprErrorKind::NumberOutOfRange);
        // Just below the largest float is fine.
        assert_eq!(toks("1.7976931348623157e308"), [Tok::Num(f64::MAX)]);
    }

    #[test]
    fn unexpected_characters_with_hints() {
        let e = err("y × 2");
        assert_eq!(
            (e.kind(), e.offset(), e.column()),
            (ExprErrorKind::UnexpectedChar, 2, 3)
        );
        assert_eq!(
            e.message(),
            "unexpected character `×` (U+00D7): write `*` for a product"
        );
        assert_eq!(
            err("2π").message(),
            "unexpected character `π` (U+03C0): write `pi`"
        );
        assert!(err("y # 2")
            .message()
            .starts_with("unexpected character `#`: expected"));
        assert!(err("y\u{7}")
            .message()
            .starts_with("unexpected character U+0007:"));
        assert_eq!(err("é").column(), 1);
    }

    #[test]
    fn the_first_error_stops_the_tokens() {
        let t = tokenize("1 + 2 $ 3");
        assert_eq!(t.tokens.len(), 3);
        assert_eq!(t.error.map(|e| e.column()), Some(7));
    }

    #[test]
    fn identifiers() {
        assert!(is_identifier("P") && is_identifier("_x1") && is_identifier("k_2"));
        assert!(!is_identifier("") && !is_identifier("1a") && !is_identifier("a-b"));
        assert!(!is_identifier("é"));
    }
}
