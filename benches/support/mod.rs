//! What the three benches share: the criterion settings and the table of
//! medians and ratios printed after a group has run.

use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use criterion::Criterion;

/// Modest times, so that the whole `cargo bench` stays a few minutes; the
/// command line (`-- --measurement-time 10` …) still overrides them.
pub fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .configure_from_args()
}

/// Where criterion writes its results: `$CRITERION_HOME`, else
/// `$CARGO_TARGET_DIR/criterion`, else the `criterion` folder of the target
/// directory this binary was built in (`<target>/release/deps/<bench>`), the
/// order criterion itself uses.
fn criterion_dir() -> Option<PathBuf> {
    if let Some(home) = std::env::var_os("CRITERION_HOME") {
        return Some(PathBuf::from(home));
    }
    if let Some(target) = std::env::var_os("CARGO_TARGET_DIR") {
        return Some(PathBuf::from(target).join("criterion"));
    }
    let exe = std::env::current_exe().ok()?;
    Some(exe.parent()?.parent()?.parent()?.join("criterion"))
}

/// Criterion's directory name for a benchmark id (its `make_filename_safe`).
fn safe(id: &str) -> String {
    id.chars()
        .map(|c| match c {
            '?' | '"' | '/' | '\\' | '*' | '<' | '>' | ':' | '|' | '^' => '_',
            c => c,
        })
        .collect()
}

/// Median (ns) of `group/id` if criterion measured it in this run (its
/// estimates file was written after `since`).
pub fn median_ns(group: &str, id: &str, since: SystemTime) -> Option<f64> {
    let file: PathBuf = criterion_dir()?
        .join(safe(group))
        .join(safe(id))
        .join("new/estimates.json");
    if std::fs::metadata(&file).ok()?.modified().ok()? < since {
        return None;
    }
    let text = std::fs::read_to_string(Path::new(&file)).ok()?;
    let json: serde_json::Value = serde_json::from_str(&text).ok()?;
    json["median"]["point_estimate"].as_f64()
}

/// Print the medians of `rows` measured in this run and the ratios `(a, b)`
/// (median of `a` over median of `b`, with the target `≤ bound` if given).
/// Rows not measured (filtered out, or `--test` mode) are left out.
pub fn print_table(
    group: &str,
    rows: &[&str],
    ratios: &[(&str, &str, Option<f64>)],
    since: SystemTime,
) {
    let medians: Vec<(&str, f64)> = rows
        .iter()
        .filter_map(|&r| median_ns(group, r, since).map(|m| (r, m)))
        .collect();
    if medians.is_empty() {
        return;
    }
    let get = |id: &str| medians.iter().find(|(r, _)| *r == id).map(|(_, m)| *m);
    println!("\n{group}: medians of this run");
    for (row, m) in &medians {
        println!("  {row:<28} {:>12}", fmt_ns(*m));
    }
    let mut header = false;
    for &(a, b, bound) in ratios {
        let (Some(x), Some(y)) = (get(a), get(b)) else {
            continue;
        };
        if !header {
            println!("{group}: ratios of medians");
            header = true;
        }
        let r = x / y;
        let verdict = match bound {
            Some(t) if r <= t => format!("(target ≤ {t}: met)"),
            Some(t) => format!("(target ≤ {t}: MISSED)"),
            None => String::new(),
        };
        println!("  {:<48} {r:>7.2}× {verdict}", format!("{a} / {b}"));
    }
}

/// `123 ns`, `12.3 µs`, `1.23 ms`.
pub fn fmt_ns(ns: f64) -> String {
    if ns < 1e3 {
        format!("{ns:.1} ns")
    } else if ns < 1e6 {
        format!("{:.2} µs", ns / 1e3)
    } else {
        format!("{:.2} ms", ns / 1e6)
    }
}
