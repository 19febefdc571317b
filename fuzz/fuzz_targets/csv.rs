//! Fuzz target: the identification data reader and `arc identify` on it.
//!
//! Input: two option bytes (the hold: ZOH or linear with 1–8 sub-steps; the
//! margin 0–1.27), then CSV text as `arc identify SPEC DATA.csv` reads it
//! ([`Data::read`], line by line). Properties: the reader never panics; data it
//! accepts is finite, in strictly increasing uniform time and within its row
//! limit; identification on it never panics, and a result it returns has
//! finite estimates and bounds with θ_min ≤ θ̂ ≤ θ_max.
#![no_main]

use std::sync::OnceLock;

use arc_cli::identify::data::{Data, MAX_ROWS};
use arc_cli::identify::{identify, Hold, IdentifyOptions};
use arc_codegen::spec::Spec;
use libfuzzer_sys::fuzz_target;

fn motor() -> &'static Spec {
    static SPEC: OnceLock<Spec> = OnceLock::new();
    SPEC.get_or_init(|| {
        Spec::parse(include_str!("../../examples/specs/motor.toml")).expect("motor.toml")
    })
}

fuzz_target!(|data: &[u8]| {
    let [hold, margin, csv @ ..] = data else {
        return;
    };
    let d = match Data::read(csv) {
        Ok(d) => d,
        Err(e) => {
            let _ = e.to_string();
            return;
        }
    };
    assert!(d.len() <= MAX_ROWS);
    assert!(d.t.iter().chain(&d.u).chain(&d.y).all(|v| v.is_finite()));
    assert!(d.t.windows(2).all(|w| w[1] > w[0]), "time not increasing");
    let o = IdentifyOptions {
        hold: match hold % 9 {
            0 => Hold::Zoh,
            m => Hold::Linear {
                substeps: usize::from(m),
            },
        },
        margin: f64::from(margin & 0x7f) / 100.0,
        ..IdentifyOptions::default()
    };
    if let Ok(id) = identify(motor(), &d, &o) {
        for j in 0..id.theta.len() {
            assert!(id.theta[j].is_finite() && id.theta_min[j].is_finite() && id.theta_max[j].is_finite());
            assert!(id.theta_min[j] <= id.theta[j] && id.theta[j] <= id.theta_max[j]);
        }
    }
});
