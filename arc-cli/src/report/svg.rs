//! A dependency-free SVG line-plot writer for simulation reports.
//!
//! A [`Figure`] is a title, a caption and a stack of [`Panel`]s sharing one x
//! axis; each panel holds [`Series`] (drawn as lines, coloured from
//! [`PALETTE`]) and dashed horizontal reference lines such as true parameter
//! values. [`Figure::to_svg`] returns a complete, self-contained SVG document
//! with 1-2-5 ticks, a light grid, axis labels, a legend per panel and the
//! caption below. Legends sit in a corner of the plot area that hides no
//! data; if some panel has no such corner, all legends move to a column right
//! of the plots (unless that column would take over 40 % of the width).
//!
//! Long series are decimated per pixel column (the lowest and highest point
//! of each run of points in one column are kept), so a sorted series of any
//! length costs at most two points per column and peaks survive. Non-finite
//! points break the line (one `<polyline>` per unbroken run), mismatched
//! `x`/`y` lengths use the shorter, and no input panics. The output depends
//! only on the input.
//!
//! # Examples
//! ```
//! use arc_cli::report::svg::{Figure, Panel, Series};
//!
//! let t: Vec<f64> = (0..1000).map(|i| f64::from(i) * 1e-3).collect();
//! let e: Vec<f64> = t.iter().map(|t| 1e-5 * (-5.0 * t).exp()).collect();
//! let fig = Figure {
//!     title: "Tracking error".into(),
//!     caption: "Fig. 1. Output tracking error of ARC.".into(),
//!     x_label: "t [s]".into(),
//!     panels: vec![Panel {
//!         y_label: "e [m]".into(),
//!         series: vec![Series::new("ARC", t, e)],
//!         hlines: vec![("zero".into(), 0.0)],
//!     }],
//! };
//! let svg = fig.to_svg(800, 240);
//! assert!(svg.starts_with("<?xml") && svg.contains("<polyline"));
//! ```

use super::axis::{fit_x_ticks, nice_ticks, Range, Scale, Ticks};
use super::decimate::decimate;
pub use super::draw::PALETTE;
use super::draw::{line, polyline, series_stroke, text, text_width, wrap};
use super::legend::{
    hline_label, legend, legend_corner, legend_entries, legend_size, segments, Rect, Segment,
};
use std::fmt::Write;

/// One line: points `(x[i], y[i])` joined in order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// Legend text; empty to leave the series out of the legend.
    pub label: String,
    /// Abscissae (need not be sorted; the line follows the given order).
    pub x: Vec<f64>,
    /// Ordinates; only the first `min(x.len(), y.len())` points are drawn.
    pub y: Vec<f64>,
}

impl Series {
    /// A series from its label and coordinates.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            label: label.into(),
            x,
            y,
        }
    }
}

/// One plot area of a [`Figure`] with its own y axis.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Panel {
    /// Y-axis label.
    pub y_label: String,
    /// Lines; the `i`-th gets colour `PALETTE[i % 8]` (dashed from the ninth).
    pub series: Vec<Series>,
    /// Dashed horizontal reference lines `(label, y)`, e.g. true values.
    pub hlines: Vec<(String, f64)>,
}

/// Panels stacked vertically over one shared x axis, with title and caption.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Figure {
    /// Centred above the plots; empty for none.
    pub title: String,
    /// Wrapped text under the plots; `\n` starts a new line.
    pub caption: String,
    /// Label of the shared x axis (tick labels appear under the last panel).
    pub x_label: String,
    /// Plot areas, top to bottom.
    pub panels: Vec<Panel>,
}

const TICK_FONT: f64 = 11.0;
const LABEL: &str = " font-size=\"13\" text-anchor=\"middle\"";
const CAPTION_FONT: f64 = 12.0;
const PANEL_GAP: f64 = 16.0;
const UNIT: Range = Range { lo: 0.0, hi: 1.0 };

impl Figure {
    /// The figure as an SVG document `width` pixels wide whose panels' plot
    /// areas are each `panel_height` pixels high (clamped to at least
    /// 200 × 40). The document's height follows from the number of panels and
    /// caption lines. The x range covers every finite x of every panel; each
    /// panel's y range covers its finite y values and reference lines with
    /// 5 % padding.
    pub fn to_svg(&self, width: u32, panel_height: u32) -> String {
        let (svg, fits) = self.render(width, panel_height, false);
        // Legends move out of the plots only if that leaves them 60 % of
        // the width.
        if fits || self.legend_column() > 0.4 * f64::from(width.max(200)) {
            svg
        } else {
            self.render(width, panel_height, true).0
        }
    }

    /// Width of a column right of the plots holding every panel's legend.
    fn legend_column(&self) -> f64 {
        let sizes = self.panels.iter().map(|p| legend_size(&entries(p)).0);
        sizes.fold(0.0, f64::max) + 22.0
    }

    /// The document with legends inside the plot areas (`outside == false`;
    /// also returns whether every legend found a corner free of data) or in a
    /// column to the right of them.
    fn render(&self, width: u32, panel_height: u32, outside: bool) -> (String, bool) {
        let width = f64::from(width.max(200));
        let ph = f64::from(panel_height.max(40));
        let xs = self.panels.iter().flat_map(|p| p.series.iter());
        let xr = Range::covering(xs.flat_map(|s| s.x.iter().take(s.y.len()).copied()));
        let y_axes: Vec<(Range, Ticks)> = (self.panels.iter())
            .map(|p| {
                let ys = p.series.iter();
                let ys = ys.flat_map(|s| s.y.iter().take(s.x.len()).copied());
                let r = Range::covering(ys.chain(p.hlines.iter().map(|h| h.1)));
                let r = r.map_or(UNIT, |r| r.padded(0.05));
                (r, nice_ticks(r, (ph / 45.0) as usize))
            })
            .collect();
        let labels = y_axes.iter().flat_map(|a| a.1.labels.iter());
        let tick_w = labels.map(|l| text_width(l, TICK_FONT)).fold(0.0, f64::max);
        let left = (38.0 + tick_w).round();
        let margin = if outside { self.legend_column() } else { 20.0 };
        let right = (width - margin).round().max(left + 10.0);
        let mid = 0.5 * (left + right);
        let top = if self.title.is_empty() { 12.0 } else { 40.0 };
        let n = self.panels.len() as f64;
        let plots_bottom = top + n * ph + (n - 1.0).max(0.0) * PANEL_GAP;
        let axis_bottom = plots_bottom + if n > 0.0 { 46.0 } else { 0.0 };
        let chars = (width - 20.0) / (0.54 * CAPTION_FONT);
        let caption = wrap(&self.caption, chars as usize);
        let height = (axis_bottom + 12.0 + caption.len() as f64 * 16.0).ceil();

        let mut out = String::new();
        let _ = write!(
            out,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
             <svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" \
             viewBox=\"0 0 {width} {height}\" \
             font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n\
             <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
        );
        if !self.title.is_empty() {
            let attrs = " font-size=\"16\" font-weight=\"bold\" text-anchor=\"middle\"";
            text(&mut out, (mid, 26.0), attrs, &self.title);
        }
        let tick_width = |l: &str| text_width(l, TICK_FONT);
        let (xr, x_ticks) = fit_x_ticks(xr.unwrap_or(UNIT), right - left, tick_width);
        let mut fits = true;
        for (i, (panel, (yr, y_ticks))) in self.panels.iter().zip(&y_axes).enumerate() {
            let y0 = top + i as f64 * (ph + PANEL_GAP);
            let sx = Scale::new(xr, left, right);
            let sy = Scale::new(*yr, y0 + ph, y0);
            let last = i + 1 == self.panels.len();
            let ticks = (&x_ticks, y_ticks);
            fits &= draw_panel(&mut out, panel, (&sx, &sy), ticks, last, outside);
        }
        if n > 0.0 {
            text(&mut out, (mid, plots_bottom + 38.0), LABEL, &self.x_label);
        }
        for (k, line) in caption.iter().enumerate() {
            let y = axis_bottom + 16.0 + k as f64 * 16.0;
            text(&mut out, (10.0, y), " font-size=\"12\"", line);
        }
        out.push_str("</svg>\n");
        (out, fits)
    }
}

/// The legend entries of a panel.
fn entries(panel: &Panel) -> Vec<(usize, &str)> {
    legend_entries(panel.series.iter().map(|s| s.label.as_str()))
}

/// Grid, frame, ticks, reference lines, series and legend of one panel;
/// returns `false` if the legend had to cover data inside the plot area.
fn draw_panel(
    out: &mut String,
    panel: &Panel,
    (sx, sy): (&Scale, &Scale),
    (x_ticks, y_ticks): (&Ticks, &Ticks),
    last: bool,
    outside: bool,
) -> bool {
    let plot = Rect {
        l: sx.p0,
        r: sx.p1,
        t: sy.p1,
        b: sy.p0,
    };
    let Rect { l, r, t, b } = plot;
    // Grid lines sit on pixel centres so that they are 1 px sharp.
    let crisp = |p: f64| p.floor() + 0.5;
    let xs: Vec<f64> = x_ticks.values.iter().map(|v| crisp(sx.map(*v))).collect();
    let ys: Vec<f64> = y_ticks.values.iter().map(|v| crisp(sy.map(*v))).collect();
    out.push_str("<g stroke=\"#e3e3e3\">\n");
    xs.iter().for_each(|&x| line(out, (x, t), (x, b), ""));
    ys.iter().for_each(|&y| line(out, (l, y), (r, y), ""));
    let _ = write!(
        out,
        "</g>\n<rect x=\"{l}\" y=\"{t}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" \
         stroke=\"#444\"/>\n<g font-size=\"{TICK_FONT}\" fill=\"#222\" stroke=\"#444\">\n",
        r - l,
        b - t
    );
    for (&y, label) in ys.iter().zip(&y_ticks.labels) {
        line(out, (l - 4.0, y), (l, y), "");
        text(
            out,
            (l - 6.0, y + 4.0),
            " stroke=\"none\" text-anchor=\"end\"",
            label,
        );
    }
    for (&x, label) in xs.iter().zip(&x_ticks.labels) {
        line(out, (x, b), (x, b + 4.0), "");
        if last {
            let attrs = " stroke=\"none\" text-anchor=\"middle\"";
            text(out, (x, b + 16.0), attrs, label);
        }
    }
    out.push_str("</g>\n");
    let rotate = format!(
        " transform=\"translate(16,{:.1}) rotate(-90)\"",
        0.5 * (t + b)
    );
    text(out, (0.0, 0.0), &(rotate + LABEL), &panel.y_label);

    // Pixels covered by reference lines and data, for placing the legend.
    let mut occupied: Vec<Segment> = Vec::new();
    let hlines: Vec<(&str, f64)> = (panel.hlines.iter())
        .map(|(label, v)| (label.as_str(), sy.map(*v)))
        .filter(|h| h.1.is_finite())
        .collect();
    for (i, s) in panel.series.iter().enumerate() {
        let runs = decimate(&s.x, &s.y, sx, sy);
        let _ = writeln!(
            out,
            "<g fill=\"none\"{} stroke-width=\"1.4\" stroke-linejoin=\"round\" \
             stroke-linecap=\"round\">",
            series_stroke(i)
        );
        runs.iter().for_each(|run| polyline(out, run));
        out.push_str("</g>\n");
        occupied.extend(runs.iter().flat_map(|run| segments(run)));
    }
    // Reference lines go over the data so that a converged estimate does not
    // hide its true value.
    for &(_, y) in &hlines {
        let attrs = " stroke=\"#333\" stroke-width=\"1.2\" stroke-dasharray=\"6 4\"";
        line(out, (l, y), (r, y), attrs);
        occupied.push(((l, y), (r, y)));
    }
    for &(label, y) in hlines.iter().filter(|h| !h.0.is_empty()) {
        hline_label(out, plot, (label, y), &mut occupied);
    }
    let entries = entries(panel);
    if entries.is_empty() {
        return true;
    }
    let (corner, free) = match outside {
        true => ((r + 10.0, t), true),
        false => legend_corner(plot, legend_size(&entries), &occupied),
    };
    legend(out, corner, &entries);
    free
}

#[cfg(test)]
mod tests {
    use super::super::draw::tests::well_formed;
    use super::*;

    fn one_panel(series: Vec<Series>, hlines: &[(&str, f64)]) -> Figure {
        let hlines = hlines.iter().map(|(l, v)| (l.to_string(), *v)).collect();
        let panel = Panel {
            series,
            hlines,
            ..Panel::default()
        };
        let mut fig = Figure::default();
        (fig.title, fig.caption, fig.panels) = ("T".into(), "C".into(), vec![panel]);
        fig
    }

    fn s(x: &[f64], y: &[f64]) -> Vec<Series> {
        vec![Series::new("s", x.to_vec(), y.to_vec())]
    }

    #[test]
    fn degenerate_inputs_give_well_formed_documents() {
        let (nan, inf, max) = (f64::NAN, f64::INFINITY, f64::MAX);
        let many = (0..20).flat_map(|i| s(&[0.0, 1.0], &[0.0, f64::from(i)]));
        let cases = [
            Figure::default(),
            one_panel(vec![], &[]),
            one_panel(s(&[], &[]), &[]),
            one_panel(s(&[1.0], &[2.0]), &[]),
            one_panel(s(&[0.0, 1.0, 2.0], &[3.0; 3]), &[]),
            one_panel(s(&[2.0, 0.0, 1.0, -1.0], &[1.0, 4.0, 2.0, 3.0]), &[]),
            one_panel(s(&[0.0, 1.0, 2.0], &[1.0]), &[]),
            one_panel(s(&[nan, inf, 1.0], &[1.0, 2.0, -inf]), &[("h", nan)]),
            one_panel(s(&[max, -max], &[1e-300, -max]), &[]),
            one_panel(vec![], &[("only <&> line", 0.5)]),
            one_panel(many.collect(), &[]),
            one_panel(
                vec![Series::new("\u{0}\n\u{1b}", vec![0.0], vec![0.0])],
                &[],
            ),
        ];
        for (k, fig) in cases.iter().enumerate() {
            for (w, h) in [(0, 0), (640, 200)] {
                let svg = fig.to_svg(w, h);
                assert_eq!(well_formed(&svg), Ok(()), "case {k}: {svg}");
                assert!(!svg.contains("NaN") && !svg.contains("inf"), "case {k}");
            }
        }
    }

    #[test]
    fn labels_are_escaped() {
        let series = vec![Series::new("θ̂₁ <est> & µ", vec![0.0, 1.0], vec![0.0, 1.0])];
        let mut fig = one_panel(series, &[("θ₁ \"true\"", 0.5)]);
        fig.title = "a < b & c".into();
        let svg = fig.to_svg(640, 200);
        assert_eq!(well_formed(&svg), Ok(()));
        assert!(svg.contains(">θ̂₁ &lt;est&gt; &amp; µ</text>"));
        assert!(svg.contains(">θ₁ &quot;true&quot;</text>"));
        assert!(svg.contains(">a &lt; b &amp; c</text>"));
    }

    /// x of the legend box (the only `rx` rectangle) and of the plot's right.
    fn legend_and_plot_right(svg: &str) -> (f64, f64) {
        let num = |s: &str, key: &str| -> f64 {
            let v = &s[s.find(key).unwrap() + key.len()..];
            v[..v.find('"').unwrap()].parse().unwrap()
        };
        let frame = &svg[svg.find("fill=\"none\" stroke=\"#444\"").unwrap() - 60..];
        let legend = &svg[svg.find(" rx=").unwrap() - 80..];
        (
            num(legend, "x=\""),
            num(frame, "x=\"") + num(frame, "width=\""),
        )
    }

    #[test]
    fn legend_leaves_the_plot_only_when_every_corner_has_data() {
        let ramp = one_panel(s(&[0.0, 1.0], &[0.0, 1.0]), &[]);
        // The ramp crosses the top-right corner: top left it is.
        let (legend_x, _) = legend_and_plot_right(&ramp.to_svg(640, 200));
        assert!(legend_x < 100.0, "{legend_x}");
        let t: Vec<f64> = (0..1000).map(f64::from).collect();
        let y: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        let (legend_x, right) = legend_and_plot_right(&one_panel(s(&t, &y), &[]).to_svg(640, 200));
        assert!(legend_x > right);
    }

    #[test]
    fn long_series_are_compact_and_output_is_deterministic() {
        let t: Vec<f64> = (0..1_000_000).map(|i| f64::from(i) * 1e-5).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| (40.0 * t).sin() + 0.1 * (1e4 * t).sin())
            .collect();
        let series = [s(&t, &y), s(&t, &y)].concat();
        let fig = one_panel(series, &[("one", 1.0)]);
        let svg = fig.to_svg(800, 200);
        assert_eq!(svg.matches("<polyline").count(), 2);
        assert!(svg.len() < 80_000, "{} bytes", svg.len());
        assert_eq!(svg, fig.to_svg(800, 200));
        assert_eq!(well_formed(&svg), Ok(()));
    }
}
