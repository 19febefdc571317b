//! The data file of `arc identify`: CSV with a header naming the columns `t`,
//! `u` and `y` (any order, other columns ignored), one sample per line,
//! uniformly spaced in `t` (s). Blank lines and lines starting with `#` are
//! skipped. Errors carry the 1-based line number.

use std::fmt;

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
            DataError::MissingColumn { name, header } => write!(
                f,
                "line 1: no column `{name}` in the header `{header}` (need t, u and y)"
            ),
            DataError::Parse { line, column, text } => {
                write!(
                    f,
                    "line {line}: column `{column}`: `{text}` is not a finite number"
                )
            }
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

impl Data {
    /// Parse CSV text (see the module docs).
    pub fn parse(text: &str) -> Result<Data, DataError> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let (_, header) = lines.next().ok_or(DataError::Empty)?;
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        let col = |name: &'static str| {
            names
                .iter()
                .position(|n| *n == name)
                .ok_or_else(|| DataError::MissingColumn {
                    name,
                    header: header.to_string(),
                })
        };
        let idx = [("t", col("t")?), ("u", col("u")?), ("y", col("y")?)];
        let width = idx.iter().map(|(_, i)| i + 1).max().unwrap_or(3);
        let mut d = Data::default();
        let mut first_step = None;
        for (line, l) in lines {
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
                let first = *first_step.get_or_insert(step);
                if step <= 0.0 || (step - first).abs() > 1e-6 * first.abs() + 1e-12 {
                    return Err(DataError::NotUniform { line, step, first });
                }
            }
            d.t.push(v[0]);
            d.u.push(v[1]);
            d.y.push(v[2]);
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
