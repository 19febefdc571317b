//! Timing binary: cost of the runtime law against the relative degree ρ.
//!
//! The law is a tape lowered from the recorded recursion, whose size grows
//! about geometrically with ρ (each stage differentiates the previous one
//! along 2 + #uncertain directions; see `examples/scaling.rs` for the sizes).
//! For each (ρ, #uncertain)
//! this builds a plant n = ρ, m = 0, p = 0 (θ = [−a_(n−1) … −a_0, b_0]) with the
//! given number of uncertain parameters (b_0 first, then −a_(n−1), …; the rest
//! known), evaluates the law at a fixed state and prints the median time of 15
//! batches. Run: `cargo run --release --example relative_degree`.

use std::hint::black_box;
use std::time::Instant;

use arc::core::{
    Complex, Controller, Design, DesignError, DesignSpec, NoBasis, ObserverSpec, StepSpec,
};

fn design(n: usize, uncertain: usize) -> Result<Design, DesignError> {
    let dim = n + 1;
    let (mut min, mut max, mut init) = (vec![-0.2; dim], vec![-0.2; dim], vec![-0.2; dim]);
    (min[n], max[n], init[n]) = (0.5, 2.0, 1.0);
    for j in 0..uncertain.saturating_sub(1).min(n) {
        (min[j], max[j], init[j]) = (-0.5, 0.5, 0.0);
    }
    let gamma = vec![1.0; dim];
    let poles: Vec<Complex> = (0..n).map(|i| Complex::real(-2.0 - i as f64)).collect();
    let (c_phi, c_theta) = (vec![0.5; dim], vec![2.0; dim]);
    let steps: Vec<StepSpec<'_>> = (1..=n)
        .map(|i| StepSpec {
            g: 1.0,
            eps1: 1.0,
            eps2: 1.0,
            c_phi: &c_phi,
            c_theta: if i == 1 { &[] } else { &c_theta },
        })
        .collect();
    Design::new(&DesignSpec {
        n,
        m: 0,
        d: &[1.0],
        p: 0,
        observer: ObserverSpec::Poles(&poles),
        theta_min: &min,
        theta_max: &max,
        theta_init: &init,
        gamma: &gamma,
        steps: &steps,
    })
}

fn main() {
    println!("{:>3} {:>10} {:>14}", "ρ", "uncertain", "law (median)");
    for (rho, uncertain) in [
        (2, 1),
        (2, 2),
        (2, 3),
        (3, 1),
        (3, 2),
        (3, 4),
        (4, 1),
        (4, 2),
        (4, 4),
        (4, 6),
        (5, 1),
        (5, 2),
        (5, 3),
        (6, 1),
        (6, 2),
        (6, 7),
    ] {
        let d = match design(rho, uncertain) {
            Ok(d) => d,
            Err(e) => {
                println!("{rho:>3} {uncertain:>10}   rejected: {e}");
                continue;
            }
        };
        let ctl = match Controller::new(d, NoBasis, 1e-3, None) {
            Ok(c) => c,
            Err(e) => {
                println!("{rho:>3} {uncertain:>10}   rejected: {e}");
                continue;
            }
        };
        let yr = vec![0.0; rho + 1];
        let mut batch = 1usize;
        loop {
            let t0 = Instant::now();
            for _ in 0..batch {
                black_box(
                    ctl.law(black_box(0.1), black_box(0.01), &yr)
                        .map(|o| o.u)
                        .ok(),
                );
            }
            if t0.elapsed().as_secs_f64() > 0.02 {
                break;
            }
            batch *= 2;
        }
        let mut times: Vec<f64> = (0..15)
            .map(|_| {
                let t0 = Instant::now();
                for _ in 0..batch {
                    black_box(
                        ctl.law(black_box(0.1), black_box(0.01), &yr)
                            .map(|o| o.u)
                            .ok(),
                    );
                }
                t0.elapsed().as_secs_f64() / batch as f64
            })
            .collect();
        times.sort_by(f64::total_cmp);
        let t = times[7];
        let shown = if t < 1e-6 {
            format!("{:.0} ns", t * 1e9)
        } else {
            format!("{:.1} µs", t * 1e6)
        };
        println!("{rho:>3} {uncertain:>10} {shown:>14}");
    }
}
