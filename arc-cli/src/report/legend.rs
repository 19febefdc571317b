//! Placing legends and reference-line labels where they hide no data, for
//! [`super::svg`].
//!
//! What a panel has drawn is kept as pixel [`Segment`]s (decimated series
//! and reference lines); a candidate box is scored by how many segments
//! cross it, so a line passing through a box counts even when none of its
//! vertices lies inside.

use super::draw::{line, series_stroke, text, text_width};
use std::fmt::Write;

/// A plot area in pixels: left, right, top, bottom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Left edge.
    pub l: f64,
    /// Right edge.
    pub r: f64,
    /// Top edge.
    pub t: f64,
    /// Bottom edge.
    pub b: f64,
}

/// Legend font size, px.
pub const LEGEND_FONT: f64 = 11.0;

/// Legend entries `(series index, label)` of the non-empty labels.
pub fn legend_entries<'a>(labels: impl Iterator<Item = &'a str>) -> Vec<(usize, &'a str)> {
    labels.enumerate().filter(|e| !e.1.is_empty()).collect()
}

/// Size `(w, h)` of the legend box for these entries.
pub fn legend_size(entries: &[(usize, &str)]) -> (f64, f64) {
    let widest = entries.iter().map(|e| text_width(e.1, LEGEND_FONT));
    let h = 8.0 + 15.0 * entries.len() as f64;
    (widest.fold(0.0, f64::max) + 44.0, h)
}

/// A line segment in pixels; a point is a segment of length zero.
pub type Segment = ((f64, f64), (f64, f64));

/// The segments of a polyline (a single point gives one of length zero).
pub fn segments(run: &[(f64, f64)]) -> impl Iterator<Item = Segment> + '_ {
    let next = run.iter().skip(1).chain(run.last());
    run.iter().zip(next).map(|(a, b)| (*a, *b))
}

/// Whether segment `(a, b)` meets the box `r` (Liang–Barsky clipping).
pub fn hits((a, b): Segment, r: Rect) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, a.0 - r.l),
        (dx, r.r - a.0),
        (-dy, a.1 - r.t),
        (dy, r.b - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else if p < 0.0 {
            t0 = t0.max(q / p);
        } else {
            t1 = t1.min(q / p);
        }
    }
    t0 <= t1
}

/// How many of `occupied` meet the box `r`.
fn count_hits(occupied: &[Segment], r: Rect) -> usize {
    occupied.iter().filter(|s| hits(**s, r)).count()
}

/// Top-left corner of a `size` box inside `plot` at whichever corner meets
/// the fewest `occupied` segments (ties: top-right, top-left, bottom-right,
/// bottom-left), and whether it meets none.
pub fn legend_corner(plot: Rect, (w, h): (f64, f64), occupied: &[Segment]) -> ((f64, f64), bool) {
    let (left, right) = (plot.l + 6.0, plot.r - 6.0 - w);
    let (top, bottom) = (plot.t + 6.0, plot.b - 6.0 - h);
    let corners = [(right, top), (left, top), (right, bottom), (left, bottom)];
    let covered = |&(l, t): &(f64, f64)| {
        count_hits(
            occupied,
            Rect {
                l,
                r: l + w,
                t,
                b: t + h,
            },
        )
    };
    let best = corners.into_iter().min_by_key(covered);
    let best = best.unwrap_or(corners[0]);
    (best, covered(&best) == 0)
}

/// Appends a legend: a semi-transparent white box at `corner` with one
/// `(series index, label)` entry per row, each a line sample and its label.
pub fn legend(out: &mut String, corner: (f64, f64), entries: &[(usize, &str)]) {
    let (w, h) = legend_size(entries);
    let (x0, y0) = corner;
    let _ = writeln!(
        out,
        "<g font-size=\"{LEGEND_FONT}\"><rect x=\"{x0:.1}\" y=\"{y0:.1}\" width=\"{w:.1}\" \
         height=\"{h:.1}\" rx=\"3\" fill=\"white\" fill-opacity=\"0.85\" stroke=\"#bbb\"/>"
    );
    for (k, &(i, label)) in entries.iter().enumerate() {
        let y = y0 + 11.5 + 15.0 * k as f64;
        let stroke = series_stroke(i) + " stroke-width=\"2\"";
        line(out, (x0 + 8.0, y), (x0 + 30.0, y), &stroke);
        text(out, (x0 + 36.0, y + 4.0), "", label);
    }
    out.push_str("</g>\n");
}

/// Appends the label of a reference line at pixel height `y` in `plot`:
/// above the line (below it near the top edge), at whichever end of the line
/// it meets fewer `occupied` segments (ties: right), and adds its box to
/// `occupied`.
pub fn hline_label(
    out: &mut String,
    plot: Rect,
    (label, y): (&str, f64),
    occupied: &mut Vec<Segment>,
) {
    let ty = if y - 14.0 < plot.t { y + 13.0 } else { y - 4.0 };
    let w = text_width(label, 10.0);
    let covered = |l: f64| {
        count_hits(
            occupied,
            Rect {
                l,
                r: l + w,
                t: ty - 10.0,
                b: ty + 2.0,
            },
        )
    };
    let (right, left) = (plot.r - 6.0 - w, plot.l + 6.0);
    let x0 = if covered(left) < covered(right) {
        left
    } else {
        right
    };
    let attrs = " font-size=\"10\" fill=\"#333\" stroke=\"white\" stroke-width=\"3\" \
                 paint-order=\"stroke\"";
    text(out, (x0, ty), attrs, label);
    occupied.push(((x0, ty - 4.0), (x0 + w, ty - 4.0)));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legend_avoids_data() {
        let plot = Rect {
            l: 0.0,
            r: 200.0,
            t: 0.0,
            b: 100.0,
        };
        assert_eq!(legend_corner(plot, (50.0, 20.0), &[]), ((144.0, 6.0), true));
        // A line along the top: the legend goes to the bottom right.
        let top = [((0.0, 10.0), (200.0, 10.0))];
        assert_eq!(
            legend_corner(plot, (50.0, 20.0), &top),
            ((144.0, 74.0), true)
        );
        // Both diagonals cross every corner; no vertex lies in any box.
        let diagonals = [((0.0, 100.0), (200.0, 0.0)), ((0.0, 0.0), (200.0, 100.0))];
        assert!(!legend_corner(plot, (50.0, 20.0), &diagonals).1);
    }

    #[test]
    fn segments_and_box_hits() {
        let s: Vec<Segment> = segments(&[(0.0, 0.0), (1.0, 1.0), (2.0, 0.0)]).collect();
        assert_eq!(
            s,
            [
                ((0.0, 0.0), (1.0, 1.0)),
                ((1.0, 1.0), (2.0, 0.0)),
                ((2.0, 0.0), (2.0, 0.0))
            ]
        );
        assert_eq!(
            segments(&[(3.0, 4.0)]).collect::<Vec<_>>(),
            [((3.0, 4.0), (3.0, 4.0))]
        );
        let r = Rect {
            l: 1.0,
            r: 2.0,
            t: 1.0,
            b: 2.0,
        };
        assert!(hits(((0.0, 0.0), (3.0, 3.0)), r));
        assert!(hits(((1.5, 1.5), (1.5, 1.5)), r));
        assert!(!hits(((0.0, 3.0), (0.9, 0.0)), r));
        assert!(!hits(((0.0, 0.5), (3.0, 0.5)), r));
    }
}
