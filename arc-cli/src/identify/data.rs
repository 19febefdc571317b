//! The data file of `arc identify`: CSV with a header naming the columns `t`,
//! `u` and `y` (any order, other columns ignored), one sample per line,
//! uniformly spaced in `t` (s). Blank lines and lines starting with `#` are
//! skipped, and so is a UTF-8 byte-order mark. Errors carry the 1-based line
//! number. The file is read line by line ([`Data::read`]); a line may hold at
//! most [`MAX_LINE_BYTES`] bytes and the file at most [`MAX_ROWS`] samples.

use std::fmt;
use std::io::BufRead;

use arc_codegen::excerpt::excerpt;

/// The longest line [`Data::read`] accepts (bytes).
pub const MAX_LINE_BYTES: usize = 1 << 16;

/// The most samples [`Data::read`] accepts (24 bytes each in memory, and the
/// regression holds dim θ + 1 more numbers per row).
pub const MAX_ROWS: usize = 10_000_000;

/// A recorded run: samples `t_k`, the applied (held) input `u_k` and the
/// measured output `y_k`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Data {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Input held over `[t_k, t_(k+1))`.
    pub u: Vec<f64>,
    /// Measured output at `t_k`.
    pub y: Vec<f64>,
}

/// Why a data file cannot be used.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum DataError {
    /// No header line.
    Empty,
    /// A required column is missing from the header.
    MissingColumn {
        /// 1-based line of the header.
        line: usize,
        /// `t`, `u` or `y`.
        name: &'static str,
        /// The header as found.
        header: String,
    },
    /// A field is not a finite number.
    Parse {
        /// 1-based line.
        line: usize,
        /// The column name.
        column: &'static str,
        /// The text found.
        text: String,
    },
    /// A line has too few fields.
    ShortLine {
        /// 1-based line.
        line: usize,
        /// Fields needed.
        expected: usize,
        /// Fields found.
        found: usize,
    },
    /// `t` is not increasing with a constant step.
    NotUniform {
        /// 1-based line.
        line: usize,
        /// The step found there (s).
        step: f64,
        /// The first step (s).
        first: f64,
    },
    /// `t` does not increase.
    NotIncreasing {
        /// 1-based line.
        line: usize,
        /// The time on that line (s).
        t: f64,
        /// The time on the previous row (s).
        previous: f64,
    },
    /// A line is longer than [`MAX_LINE_BYTES`].
    LongLine {
        /// 1-based line.
        line: usize,
    },
    /// A line is not UTF-8 text.
    NotText {
        /// 1-based line.
        line: usize,
    },
    /// More rows than [`MAX_ROWS`].
    TooManyRows {
        /// The line of the first row beyond the limit.
        line: usize,
    },
    /// Reading failed.
    Read(String),
    /// Too few samples for the number of parameters.
    TooFewRows {
        /// Rows available (after the skipped transient).
        rows: usize,
        /// Rows needed.
        needed: usize,
    },
}

impl fmt::Display for DataError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DataError::Empty => write!(f, "empty data file: expected a header line `t,u,y`"),
            DataError::MissingColumn { line, name, header } => write!(
                f,
                "line {line}: no column `{name}` in the header `{}` (need t, u and y)",
                excerpt(header)
            ),
            DataError::Parse { line, column, text } => {
                write!(
                    f,
                    "line {line}: column `{column}`: `{}` is not a finite number",
                    excerpt(text)
                )
            }
            DataError::NotIncreasing { line, t, previous } => write!(
                f,
                "line {line}: t = {t:e} s is not after the previous sample's t = {previous:e} s \
                 (samples must be in increasing time, uniformly spaced)"
            ),
            DataError::LongLine { line } => write!(
                f,
                "line {line} is longer than {MAX_LINE_BYTES} bytes: not a row of t,u,y numbers"
            ),
            DataError::NotText { line } => write!(f, "line {line} is not UTF-8 text"),
            DataError::TooManyRows { line } => write!(
                f,
                "line {line}: more than {MAX_ROWS} samples: identify from a shorter record \
                 (or decimate it)"
            ),
            DataError::Read(e) => write!(f, "cannot read the data: {e}"),
            DataError::ShortLine {
                line,
                expected,
                found,
            } => write!(
                f,
                "line {line}: {found} fields, expected at least {expected}"
            ),
            DataError::NotUniform { line, step, first } => write!(
                f,
                "line {line}: time step {step:e} s differs from the first step {first:e} s \
                 (samples must be uniformly spaced and increasing)"
            ),
            DataError::TooFewRows { rows, needed } => write!(
                f,
                "{rows} usable rows after the transient, need at least {needed} \
                 (record a longer run or lower --skip)"
            ),
        }
    }
}

impl std::error::Error for DataError {}

/// The next line of `r` without its `\n` (and `\r`), or `None` at the end;
/// at most [`MAX_LINE_BYTES`] are read into memory.
fn next_line(r: &mut impl BufRead, buf: &mut Vec<u8>, line: usize) -> Result<bool, DataError> {
    buf.clear();
    loop {
        let avail = match r.fill_buf() {
            Ok(a) => a,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(DataError::Read(e.to_string())),
        };
        if avail.is_empty() {
            return Ok(!buf.is_empty());
        }
        let (chunk, done) = match avail.iter().position(|&b| b == b'\n') {
            Some(i) => (&avail[..i], Some(i + 1)),
            None => (avail, None),
        };
        if buf.len() + chunk.len() > MAX_LINE_BYTES {
            return Err(DataError::LongLine { line });
        }
        buf.extend_from_slice(chunk);
        let used = done.unwrap_or(chunk.len());
        r.consume(used);
        if done.is_some() {
            return Ok(true);
        }
    }
}

impl Data {
    /// Parse CSV text (see the module docs).
    pub fn parse(text: &str) -> Result<Data, DataError> {
        Data::read(text.as_bytes())
    }

    /// Read CSV from `r` line by line (see the module docs): memory holds one
    /// line of text and the parsed samples.
    pub fn read(mut r: impl BufRead) -> Result<Data, DataError> {
        let mut buf = Vec::new();
        let mut number = 0;
        let mut have_header = false;
        let mut idx = [("t", 0), ("u", 0), ("y", 0)];
        let mut width = 0;
        let mut d = Data::default();
        let mut first_step = None;
        while next_line(&mut r, &mut buf, number + 1)? {
            number += 1;
            let line = number;
            let mut bytes = &buf[..];
            if line == 1 {
                bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
            }
            let text = std::str::from_utf8(bytes).map_err(|_| DataError::NotText { line })?;
            let l = text.trim();
            if l.is_empty() || l.starts_with('#') {
                continue;
            }
            if !have_header {
                let names: Vec<&str> = l.split(',').map(str::trim).collect();
                for (slot, name) in idx.iter_mut().zip(["t", "u", "y"]) {
                    slot.1 = names.iter().position(|n| *n == name).ok_or_else(|| {
                        DataError::MissingColumn {
                            line,
                            name,
                            header: l.to_string(),
                        }
                    })?;
                }
                width = idx.iter().map(|(_, i)| i + 1).max().unwrap_or(3);
                have_header = true;
                continue;
            }
            if d.t.len() >= MAX_ROWS {
                return Err(DataError::TooManyRows { line });
            }
            let fields: Vec<&str> = l.split(',').map(str::trim).collect();
            if fields.len() < width {
                return Err(DataError::ShortLine {
                    line,
                    expected: width,
                    found: fields.len(),
                });
            }
            let mut v = [0.0; 3];
            for (slot, (name, i)) in v.iter_mut().zip(idx) {
                *slot = fields[i]
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| DataError::Parse {
                        line,
                        column: name,
                        text: fields[i].to_string(),
                    })?;
            }
            if let Some(&prev) = d.t.last() {
                let step = v[0] - prev;
                if step <= 0.0 {
                    return Err(DataError::NotIncreasing {
                        line,
                        t: v[0],
                        previous: prev,
                    });
                }
                let first = *first_step.get_or_insert(step);
                if (step - first).abs() > 1e-6 * first.abs() + 1e-12 {
                    return Err(DataError::NotUniform { line, step, first });
                }
            }
            d.t.push(v[0]);
            d.u.push(v[1]);
            d.y.push(v[2]);
        }
        if !have_header {
            return Err(DataError::Empty);
        }
        Ok(d)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The sample time (s): the mean spacing `(t_last − t_0)/(rows − 1)`.
    pub fn sample_time(&self) -> Option<f64> {
        (self.t.len() >= 2)
            .then(|| (self.t[self.t.len() - 1] - self.t[0]) / (self.t.len() - 1) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_any_column_order_and_reports_lines() {
        let d = Data::parse("# run\ny,t,u\n1,0,2\n3,0.5,4\n").unwrap();
        assert_eq!(d.t, vec![0.0, 0.5]);
        assert_eq!(d.u, vec![2.0, 4.0]);
        assert_eq!(d.y, vec![1.0, 3.0]);
        let e = Data::parse("t,u,y\n0,1,2\n0.1,x,2\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 3: column `u`: `x` is not a finite number"
        );
        assert!(matches!(
            Data::parse("t,u\n0,1\n"),
            Err(DataError::MissingColumn { name: "y", .. })
        ));
        assert!(matches!(
            Data::parse("t,u,y\n0,1,2\n0.1,1\n"),
            Err(DataError::ShortLine { line: 3, .. })
        ));
        assert!(matches!(
            Data::parse("t,u,y\n0,1,2\n0.1,1,2\n0.3,1,2\n"),
            Err(DataError::NotUniform { line: 4, .. })
        ));
        assert!(matches!(Data::parse(""), Err(DataError::Empty)));
        assert!(matches!(
            Data::parse("t,u,y\n0,1,inf\n"),
            Err(DataError::Parse { line: 2, .. })
        ));
    }
}
