//! Errors of the basis-expression language.
//!
//! Every [`ExprError`] carries
//! - its [`kind`](ExprError::kind), for callers that branch on what went wrong;
//! - the byte [`span`](ExprError::span) of the offending text in the source (an
//!   empty span at the end of the source when the input ended too early);
//! - the 1-based [`line`](ExprError::line) and [`column`](ExprError::column) of
//!   the span's start, the column counted in characters (not bytes) from the
//!   start of its line, so that `y × 2` reports the `×` at column 3;
//! - a [`message`](ExprError::message) that says what was found and what was
//!   expected instead.
//!
//! `Display` prints `column C: message` (or `line L, column C: message` when
//! the source has several lines and the error is not on the first), and
//! [`ExprError::render`] draws the offending line with carets under the span.

use core::ops::Range;
use std::collections::BTreeMap;

use super::tree::Func;

/// What kind of mistake an [`ExprError`] reports. The message says it in words.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ExprErrorKind {
    /// The source is empty or only whitespace.
    Empty,
    /// A character that starts no token, such as `#`, `!` or `×`.
    UnexpectedChar,
    /// A number that breaks the number syntax, such as `1e`, `.` or `1.2.3`.
    MalformedNumber,
    /// A number literal too large for an `f64`, such as `1e400`.
    NumberOutOfRange,
    /// A name that is neither `y`, `t`, `yr`, `yr1`, `yr2`, `pi`, a supplied
    /// constant nor a function.
    UnknownName,
    /// A derivative of the reference above the second, such as `yr3` (see
    /// [`MAX_REFERENCE_ORDER`](super::MAX_REFERENCE_ORDER) for why).
    ReferenceOrder,
    /// A function name that is not followed by `(`, such as `sin y`.
    MissingCallParen,
    /// A function call with no argument or with more than one: `sin()`, `sin(y, t)`.
    ArgumentCount,
    /// The input ends where more was expected, such as after the `*` in `2 *`.
    UnexpectedEnd,
    /// A token where it cannot stand, such as the `)` in `2 * )` or the `y` in `2 y`.
    UnexpectedToken,
    /// A `(` that is never closed.
    UnclosedParen,
    /// A `)` without a matching `(`.
    UnmatchedParen,
    /// Nesting or a tree deeper than [`MAX_DEPTH`](super::MAX_DEPTH) levels.
    TooDeep,
}

/// A parse error, with its position in the source and a message that says what
/// was expected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: {}", location_text(self.line, self.column), self.message)]
pub struct ExprError {
    kind: ExprErrorKind,
    span: Range<usize>,
    line: usize,
    column: usize,
    message: String,
}

impl ExprError {
    /// Builds an error for `span` of `src`; the line and column are computed here.
    pub(crate) fn new(
        kind: ExprErrorKind,
        src: &str,
        span: Range<usize>,
        message: impl Into<String>,
    ) -> Self {
        let start = floor_char_boundary(src, span.start);
        let end = floor_char_boundary(src, span.end.max(start));
        let (line, column) = line_column(src, start);
        Self {
            kind,
            span: start..end,
            line,
            column,
            message: message.into(),
        }
    }

    /// What kind of mistake this is.
    pub fn kind(&self) -> ExprErrorKind {
        self.kind
    }

    /// Byte offset of the error in the source (the start of [`span`](Self::span)).
    pub fn offset(&self) -> usize {
        self.span.start
    }

    /// Byte range of the offending text; empty at the end of input.
    pub fn span(&self) -> Range<usize> {
        self.span.clone()
    }

    /// 1-based line of the error (1 unless the source has line breaks).
    pub fn line(&self) -> usize {
        self.line
    }

    /// 1-based column of the error, in characters from the start of its line.
    pub fn column(&self) -> usize {
        self.column
    }

    /// The message alone, without the position.
    pub fn message(&self) -> &str {
        &self.message
    }

    /// The source line holding the error and, under it, carets marking the
    /// offending text (one caret at the end of the line for an early end of
    /// input); two lines, without a trailing line break:
    ///
    /// ```text
    /// 2*sin(y, t)
    ///        ^
    /// ```
    ///
    /// Tabs before the error are repeated in the caret line so that the caret
    /// lines up; wide characters (as in CJK text) are counted as one column.
    /// `src` should be the string that was parsed; any other string gives a
    /// meaningless picture but never a panic.
    ///
    /// A line longer than 100 characters is shown as a window of it around
    /// the caret, cut ends marked `…`.
    pub fn render(&self, src: &str) -> String {
        let start = floor_char_boundary(src, self.span.start);
        let mut line_start = src[..start].rfind('\n').map_or(0, |i| i + 1);
        let mut line_end = src[start..].find('\n').map_or(src.len(), |i| start + i);
        let (mut before, mut after) = ("", "");
        if src[line_start..line_end].chars().count() > 100 {
            // 40 characters before the caret, 60 after.
            let from = src[line_start..start]
                .char_indices()
                .rev()
                .nth(39)
                .map_or(line_start, |(i, _)| line_start + i);
            let to = src[start..line_end]
                .char_indices()
                .nth(60)
                .map_or(line_end, |(i, _)| start + i);
            (before, after) = (
                if from > line_start { "…" } else { "" },
                if to < line_end { "…" } else { "" },
            );
            (line_start, line_end) = (from, to);
        }
        let line = &src[line_start..line_end];
        let line = line.strip_suffix('\r').unwrap_or(line);
        let mut out = String::with_capacity(2 * line.len() + 8);
        out.push_str(before);
        out.push_str(line);
        out.push_str(after);
        out.push('\n');
        out.push_str(if before.is_empty() { "" } else { " " });
        for c in src[line_start..start].chars() {
            out.push(if c == '\t' { '\t' } else { ' ' });
        }
        let end = floor_char_boundary(src, self.span.end.clamp(start, line_end));
        let carets = src[start..end].chars().count().max(1);
        out.extend(core::iter::repeat_n('^', carets));
        out
    }
}

/// The message for an unknown `name`: what names exist, and a guess at the intended one.
pub(crate) fn unknown_name_message(name: &str, constants: &BTreeMap<String, f64>) -> String {
    let shown: Vec<&str> = constants
        .keys()
        .map(String::as_str)
        .filter(|c| !super::is_reserved_name(c))
        .collect();
    let mut listed = shown[..shown.len().min(8)].join(", ");
    if shown.len() > 8 {
        listed.push_str(", …");
    }
    let functions: Vec<&str> = Func::ALL.iter().map(|f| f.name()).collect();
    let expected = if shown.is_empty() {
        "y, t, yr, yr1, yr2, pi".to_string()
    } else {
        format!("y, t, yr, yr1, yr2, pi, a constant ({listed})")
    };
    let mut message = format!(
        "unknown name `{}`: expected {expected} or a function ({})",
        crate::excerpt::excerpt(name),
        functions.join(", ")
    );
    let mut known = ["y", "t", "yr", "yr1", "yr2", "pi"]
        .into_iter()
        .chain(functions)
        .chain(shown);
    let alias = match name {
        "log" => Some("ln"),
        "arctan" => Some("atan"),
        _ if matches!(
            super::reference_name(name),
            Some(super::ReferenceName::Malformed)
        ) =>
        {
            Some("yr")
        }
        _ => known.find(|k| k.eq_ignore_ascii_case(name)),
    };
    if let Some(alias) = alias {
        message.push_str(&format!("; did you mean `{alias}`?"));
    } else if name == "e" {
        message.push_str("; Euler's number is written `exp(1)`");
    }
    message
}

/// `column C`, or `line L, column C` past the first line.
pub(crate) fn location_text(line: usize, column: usize) -> String {
    if line == 1 {
        format!("column {column}")
    } else {
        format!("line {line}, column {column}")
    }
}

/// 1-based line and column (in chars) of byte `offset` of `src`.
pub(crate) fn line_column(src: &str, offset: usize) -> (usize, usize) {
    let offset = floor_char_boundary(src, offset);
    let before = &src[..offset];
    let line = 1 + before.matches('\n').count();
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, 1 + before[line_start..].chars().count())
}

/// The largest char boundary of `src` that is `<= offset` (so slicing never panics).
fn floor_char_boundary(src: &str, offset: usize) -> usize {
    let mut i = offset.min(src.len());
    while !src.is_char_boundary(i) {
        i -= 1;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_count_chars_not_bytes() {
        // `×` is two bytes; the `#` after it is the 5th char but byte 5.
        let src = "y × #";
        let e = ExprError::new(ExprErrorKind::UnexpectedChar, src, 5..6, "m");
        assert_eq!((e.offset(), e.line(), e.column()), (5, 1, 5));
        assert_eq!(e.to_string(), "column 5: m");
    }

    #[test]
    fn second_line_reports_line_and_column() {
        let src = "1 +\n  2 $";
        let e = ExprError::new(ExprErrorKind::UnexpectedChar, src, 8..9, "bad");
        assert_eq!((e.line(), e.column()), (2, 5));
        assert_eq!(e.to_string(), "line 2, column 5: bad");
        assert_eq!(e.render(src), "  2 $\n    ^");
    }

    #[test]
    fn render_underlines_the_span_and_keeps_tabs() {
        let src = "\t2*foo + 1";
        let e = ExprError::new(ExprErrorKind::UnknownName, src, 3..6, "m");
        assert_eq!(e.render(src), "\t2*foo + 1\n\t  ^^^");
    }

    #[test]
    fn render_at_end_of_input_puts_one_caret_past_the_end() {
        let src = "2 *";
        let e = ExprError::new(ExprErrorKind::UnexpectedEnd, src, 3..3, "m");
        assert_eq!(e.column(), 4);
        assert_eq!(e.render(src), "2 *\n   ^");
    }

    #[test]
    fn unknown_name_messages_list_the_known_names() {
        let none = BTreeMap::new();
        assert_eq!(
            unknown_name_message("z", &none),
            "unknown name `z`: expected y, t, yr, yr1, yr2, pi or a function \
             (sin, cos, tan, exp, ln, sqrt, tanh, atan)"
        );
        let many: BTreeMap<String, f64> = ('a'..='j').map(|c| (c.to_string(), 1.0)).collect();
        let message = unknown_name_message("Z", &many);
        assert!(
            message.contains("a constant (a, b, c, d, e, f, g, h, …)"),
            "{message}"
        );
        let reserved: BTreeMap<String, f64> = [("pi".to_string(), 3.0)].into();
        assert!(!unknown_name_message("q", &reserved).contains("constant"));
        assert!(unknown_name_message("TANH", &none).ends_with("; did you mean `tanh`?"));
        assert!(unknown_name_message("YR1", &none).ends_with("; did you mean `yr1`?"));
        assert!(unknown_name_message("yr0", &none).ends_with("; did you mean `yr`?"));
    }

    #[test]
    fn render_with_a_foreign_source_does_not_panic() {
        let e = ExprError::new(ExprErrorKind::UnexpectedChar, "abcdef", 4..6, "m");
        // Offset 4 falls inside `é` (bytes 1..3 are `é`, 3..5 `ü`) or past the end.
        assert_eq!(e.render("aéü"), "aéü\n  ^");
        assert_eq!(e.render(""), "\n^");
        assert_eq!(e.render("x\r\ny"), "y\n ^");
    }
}
