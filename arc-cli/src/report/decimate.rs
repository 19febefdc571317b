//! Per-pixel-column decimation of long series for [`super::svg`].
//!
//! A plot cannot show more than one vertical stroke per pixel column, so of
//! the consecutive points that land in one column only the lowest and the
//! highest are kept (in their original order): peaks and the drawn envelope
//! are preserved, and a series sorted in x costs at most two points per
//! column however long it is. Unsorted series are drawn in the given order;
//! they are decimated wherever consecutive points share a column.

use super::axis::Scale;

/// Pixel polylines of one series: runs of consecutive finite points (a
/// non-finite coordinate ends a run), where of each group of consecutive
/// points in the same pixel column only the lowest and the highest are kept,
/// in their original order. Coordinates are clamped to the plot area.
pub fn decimate(x: &[f64], y: &[f64], sx: &Scale, sy: &Scale) -> Vec<Vec<(f64, f64)>> {
    type Extreme = (usize, f64, f64);
    fn flush(col: Option<(i64, Extreme, Extreme)>, run: &mut Vec<(f64, f64)>) {
        if let Some((_, lo, hi)) = col {
            let (a, b) = if lo.0 <= hi.0 { (lo, hi) } else { (hi, lo) };
            run.push((a.1, a.2));
            if a.0 != b.0 {
                run.push((b.1, b.2));
            }
        }
    }
    let (xlo, xhi) = (sx.p0.min(sx.p1), sx.p0.max(sx.p1));
    let (ylo, yhi) = (sy.p0.min(sy.p1), sy.p0.max(sy.p1));
    let mut runs = Vec::new();
    let mut run = Vec::new();
    let mut col: Option<(i64, Extreme, Extreme)> = None;
    for (i, (&xv, &yv)) in x.iter().zip(y).enumerate() {
        let (px, py) = (sx.map(xv), sy.map(yv));
        if !(px.is_finite() && py.is_finite()) {
            flush(col.take(), &mut run);
            if !run.is_empty() {
                runs.push(std::mem::take(&mut run));
            }
            continue;
        }
        let p = (i, px.clamp(xlo, xhi), py.clamp(ylo, yhi));
        let c = p.1.floor() as i64;
        match &mut col {
            Some((cc, lo, hi)) if *cc == c => {
                if p.2 < lo.2 {
                    *lo = p;
                }
                if p.2 > hi.2 {
                    *hi = p;
                }
            }
            _ => flush(col.replace((c, p, p)), &mut run),
        }
    }
    flush(col, &mut run);
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::super::axis::Range;
    use super::*;

    /// A noisy sine over 10⁶ points with one spike up and one down.
    #[test]
    fn decimation_keeps_extremes_and_bounds_points() {
        let n = 1_000_000_usize;
        let mut seed = 12345_u64;
        let mut noise = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let x: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let mut y: Vec<f64> = x.iter().map(|x| (x * 1e-5).sin() + 0.1 * noise()).collect();
        (y[123_457], y[765_432]) = (5.0, -5.0);
        let sx = Scale {
            range: Range { lo: 0.0, hi: 1e6 },
            p0: 50.0,
            p1: 850.0,
        };
        let sy = Scale {
            range: Range::covering(y.iter().copied()).unwrap(),
            p0: 300.0,
            p1: 0.0,
        };
        let runs = decimate(&x, &y, &sx, &sy);
        assert_eq!(runs.len(), 1);
        assert!(runs[0].len() <= 2 * 801, "{}", runs[0].len());
        let top = runs[0].iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let bottom = runs[0]
            .iter()
            .map(|p| p.1)
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!((top, bottom), (sy.map(5.0), sy.map(-5.0)));
    }

    #[test]
    fn decimation_breaks_at_non_finite_and_uses_shorter_length() {
        let s = Scale {
            range: Range { lo: 0.0, hi: 4.0 },
            p0: 0.0,
            p1: 400.0,
        };
        let y = [0.0, 1.0, f64::NAN, 3.0, 4.0, 5.0];
        let runs = decimate(&[0.0, 1.0, 2.0, 3.0, f64::INFINITY], &y, &s, &s);
        assert_eq!(
            runs,
            [vec![(0.0, 0.0), (100.0, 100.0)], vec![(300.0, 300.0)]]
        );
        assert!(decimate(&[], &[1.0], &s, &s).is_empty());
        // Unsorted x is drawn in the given order.
        let runs = decimate(&[2.0, 0.0, 1.0], &[0.0; 3], &s, &s);
        assert_eq!(runs, [vec![(200.0, 0.0), (0.0, 0.0), (100.0, 0.0)]]);
    }
}
