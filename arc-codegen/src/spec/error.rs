//! Spec errors: what is wrong, in which field, at which line and column.

use std::fmt;
use std::ops::Range;

/// One problem in a spec file.
#[derive(Clone, Debug, PartialEq)]
pub struct SpecError {
    /// The spec field (`adaptation.theta_min`, `plant.basis[1]`, …); empty for
    /// TOML syntax errors.
    pub field: String,
    /// 1-based line in the file.
    pub line: usize,
    /// 1-based column (characters) in the file.
    pub column: usize,
    /// What is wrong and what would be valid (it names the field itself).
    pub message: String,
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            // Not in the text (the file could not be read).
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}:{}: {}", self.line, self.column, self.message)
        }
    }
}

/// All problems found in a spec file (at least one), with the file name if known.
#[derive(Clone, Debug, PartialEq)]
pub struct SpecErrors {
    /// The file, for messages.
    pub file: Option<String>,
    /// The problems, in file order where that is known.
    pub errors: Vec<SpecError>,
}

impl fmt::Display for SpecErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.errors.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            match &self.file {
                Some(file) if e.line == 0 => write!(f, "{file}: {e}")?,
                Some(file) => write!(f, "{file}:{e}")?,
                None => write!(f, "{e}")?,
            }
        }
        Ok(())
    }
}

impl std::error::Error for SpecErrors {}

/// 1-based (line, column) of byte `offset` in `src`.
pub(crate) fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(src.len());
    let before = &src[..floor_char_boundary(src, offset)];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// 1-based (line, column) of byte `offset` in bytes that are not all UTF-8
/// (columns count bytes).
pub(crate) fn line_col_bytes(bytes: &[u8], offset: usize) -> (usize, usize) {
    let before = &bytes[..offset.min(bytes.len())];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let col = before.iter().rev().take_while(|&&b| b != b'\n').count() + 1;
    (line, col)
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// A [`SpecError`] at the start of `span`.
pub(crate) fn at(
    src: &str,
    span: Range<usize>,
    field: impl Into<String>,
    message: impl Into<String>,
) -> SpecError {
    let (line, column) = line_col(src, span.start);
    SpecError {
        field: field.into(),
        line,
        column,
        message: message.into(),
    }
}
