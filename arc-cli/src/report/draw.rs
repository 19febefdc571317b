//! SVG drawing primitives for [`super::svg`]: XML escaping, text and line
//! elements, polylines and series styles.
//!
//! Every function appends to a `String`; attribute strings passed in as
//! `attrs` start with a space (`" stroke=\"#444\""`) and are written verbatim,
//! while text content is always escaped.

use std::fmt::Write;

/// Okabe–Ito colours (colour-blind friendly), ordered for contrast on white;
/// yellow comes last. Series beyond the eighth reuse them with dashes.
pub const PALETTE: [&str; 8] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442",
];

/// Stroke attributes of the `i`-th series: a [`PALETTE`] colour, solid for
/// the first eight series, then dashed, then dotted, cycling.
pub fn series_stroke(i: usize) -> String {
    let dash = match i / PALETTE.len() % 3 {
        0 => "",
        1 => " stroke-dasharray=\"6 3\"",
        _ => " stroke-dasharray=\"2 2\"",
    };
    format!(" stroke=\"{}\"{dash}", PALETTE[i % PALETTE.len()])
}

/// `s` with XML's special characters escaped; line breaks and tabs become
/// spaces and the other characters XML 1.0 forbids are dropped.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' | '\r' | '\t' => out.push(' '),
            '\u{0}'..='\u{1f}' | '\u{fffe}' | '\u{ffff}' => {}
            c => out.push(c),
        }
    }
    out
}

/// Approximate rendered width of `s` at font size `size` in a sans-serif
/// font (combining marks such as the hat of θ̂ take no width).
pub fn text_width(s: &str, size: f64) -> f64 {
    let wide = |c: &char| !matches!(*c as u32, 0x300..=0x36f | 0x20d0..=0x20ff);
    0.62 * size * s.chars().filter(wide).count() as f64
}

/// Greedy word wrap at `max` characters per line; `\n` forces a break.
/// Trailing empty lines are dropped.
pub fn wrap(text: &str, max: usize) -> Vec<String> {
    let mut lines = Vec::new();
    for para in text.lines() {
        let mut line = String::new();
        for word in para.split_whitespace() {
            if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > max {
                lines.push(std::mem::take(&mut line));
            }
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(word);
        }
        lines.push(line);
    }
    while lines.last().is_some_and(String::is_empty) {
        lines.pop();
    }
    lines
}

/// Appends `<text x y attrs>content</text>` with `content` escaped.
pub fn text(out: &mut String, (x, y): (f64, f64), attrs: &str, content: &str) {
    let content = escape(content);
    let _ = writeln!(
        out,
        "<text x=\"{x:.1}\" y=\"{y:.1}\"{attrs}>{content}</text>"
    );
}

/// Appends a `<line>` from `a` to `b`.
pub fn line(out: &mut String, a: (f64, f64), b: (f64, f64), attrs: &str) {
    let _ = writeln!(
        out,
        "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\"{attrs}/>",
        a.0, a.1, b.0, b.1
    );
}

/// Appends one `<polyline>` through `points` (pixel coordinates, 0.1 px
/// resolution). A single point is doubled so that a round line cap shows it
/// as a dot; an empty slice writes nothing.
pub fn polyline(out: &mut String, points: &[(f64, f64)]) {
    let Some(&first) = points.first() else {
        return;
    };
    out.push_str("<polyline points=\"");
    let extra = if points.len() == 1 { Some(first) } else { None };
    for (k, (x, y)) in points.iter().chain(&extra).enumerate() {
        let sep = if k == 0 { "" } else { " " };
        let _ = write!(out, "{sep}{x:.1},{y:.1}");
    }
    out.push_str("\"/>\n");
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Well-formedness as far as this writer can break it: one root element,
    /// balanced and properly nested tags, quoted and unique attributes, no raw
    /// `<` or bare `&` in text or attribute values, no forbidden control
    /// characters, and nothing but white space outside the root.
    pub(crate) fn well_formed(doc: &str) -> Result<(), String> {
        let mut rest = match doc.strip_prefix("<?xml") {
            Some(r) => &r[r.find("?>").ok_or("open prolog")? + 2..],
            None => doc,
        };
        let (mut stack, mut roots) = (Vec::new(), 0);
        loop {
            let lt = rest.find('<').unwrap_or(rest.len());
            if stack.is_empty() && !rest[..lt].trim().is_empty() {
                return Err(format!("text outside the root: {:?}", &rest[..lt]));
            }
            chars_ok(&rest[..lt])?;
            if lt == rest.len() {
                break;
            }
            rest = &rest[lt + 1..];
            let mut quote = None;
            let gt = rest.char_indices().find_map(|(i, c)| match (quote, c) {
                (None, '>') => Some(i),
                (None, '"' | '\'') => (quote = Some(c), None).1,
                (Some(q), c) if q == c => (quote = None, None).1,
                _ => None,
            });
            let gt = gt.ok_or("unterminated tag")?;
            let tag = &rest[..gt];
            rest = &rest[gt + 1..];
            if let Some(name) = tag.strip_prefix('/') {
                if stack.pop() != Some(name.trim_end()) {
                    return Err(format!("unexpected </{name}>"));
                }
                continue;
            }
            let (body, empty) = tag.strip_suffix('/').map_or((tag, false), |b| (b, true));
            let end = body.find(char::is_whitespace).unwrap_or(body.len());
            let name = &body[..end];
            if name.is_empty() || !name.chars().all(|c| c.is_alphanumeric() || c == '-') {
                return Err(format!("bad tag name in <{tag}>"));
            }
            attrs_ok(&body[end..])?;
            roots += usize::from(stack.is_empty());
            if !empty {
                stack.push(name);
            }
        }
        match (stack.is_empty(), roots) {
            (true, 1) => Ok(()),
            _ => Err(format!("open tags {stack:?}, {roots} roots")),
        }
    }

    fn attrs_ok(mut s: &str) -> Result<(), String> {
        let mut seen = Vec::new();
        while !s.trim().is_empty() {
            if !s.starts_with(char::is_whitespace) {
                return Err(format!("no space before attribute {s}"));
            }
            let (name, v) = s
                .trim_start()
                .split_once('=')
                .ok_or("attribute without =")?;
            if name.is_empty() || name.contains(char::is_whitespace) || seen.contains(&name) {
                return Err(format!("bad or repeated attribute {name:?}"));
            }
            seen.push(name);
            let q = v.chars().next().filter(|c| matches!(c, '"' | '\''));
            let q = q.ok_or(format!("unquoted value of {name}"))?;
            let close = v[1..].find(q).ok_or("unterminated value")? + 1;
            chars_ok(&v[1..close])?;
            s = &v[close + 1..];
        }
        Ok(())
    }

    fn chars_ok(s: &str) -> Result<(), String> {
        let bad = |c: char| c == '<' || (c < ' ' && !matches!(c, '\t' | '\n' | '\r'));
        if s.contains(bad) {
            return Err(format!("forbidden character in {s:?}"));
        }
        for (i, _) in s.match_indices('&') {
            let entity = s[i + 1..].split(';').next().unwrap_or("");
            let known = ["amp", "lt", "gt", "quot", "apos"].contains(&entity);
            if !known || !s[i + 1..].contains(';') {
                return Err(format!("bare & in {s:?}"));
            }
        }
        Ok(())
    }

    #[test]
    fn checker_rejects_broken_xml() {
        let ok = "<?xml version=\"1.0\"?>\n<a x=\"&lt;1\"><b y='2'/>t &amp; u</a>\n";
        assert_eq!(well_formed(ok), Ok(()));
        for bad in [
            "<a><b></a></b>",
            "<a x=1/>",
            "<a>&</a>",
            "<a/><b/>",
            "<a>",
            "<a x=\"<\"/>",
            "<a x=\"1\" x=\"2\"/>",
            "<a x=\"1\"y=\"2\"/>",
            "<a>\u{1}</a>",
            "t<a/>",
            "<a/>t",
        ] {
            assert!(well_formed(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn escapes_markup_and_keeps_unicode() {
        assert_eq!(
            escape("θ̂₁ < 2 & µ > 'a' \"b\""),
            "θ̂₁ &lt; 2 &amp; µ &gt; &apos;a&apos; &quot;b&quot;"
        );
        assert_eq!(escape("a\nb\u{1}c\u{fffe}"), "a bc");
        let mut out = String::new();
        text(&mut out, (1.0, 2.0), "", "x<y");
        assert_eq!(out, "<text x=\"1.0\" y=\"2.0\">x&lt;y</text>\n");
    }

    #[test]
    fn wraps_words_and_honours_newlines() {
        assert_eq!(wrap("aa bb cc dd", 5), ["aa bb", "cc dd"]);
        assert_eq!(wrap("one\ntwo three\n\n", 20), ["one", "two three"]);
        assert_eq!(
            wrap("averyveryverylongword x", 4),
            ["averyveryverylongword", "x"]
        );
        assert!(wrap("", 10).is_empty());
    }

    #[test]
    fn combining_marks_take_no_width() {
        assert_eq!(text_width("θ̂", 10.0), text_width("θ", 10.0));
    }

    #[test]
    fn polyline_of_one_point_is_a_dot() {
        let mut out = String::new();
        polyline(&mut out, &[]);
        assert!(out.is_empty());
        polyline(&mut out, &[(1.0, 2.26)]);
        assert_eq!(out, "<polyline points=\"1.0,2.3 1.0,2.3\"/>\n");
    }

    #[test]
    fn styles_cycle_colours_then_dashes() {
        assert_eq!(series_stroke(0), " stroke=\"#0072B2\"");
        assert_eq!(
            series_stroke(9),
            " stroke=\"#D55E00\" stroke-dasharray=\"6 3\""
        );
    }
}
