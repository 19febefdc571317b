//! The flagship motor's control sample (`examples/specs/motor.toml`, ρ = 2,
//! 6 uncertain parameters) in one criterion group, the baselines in the same
//! run, so the ratios of medians are the result.
//!
//! Rows — `*/step` is the whole sample (law u, τ, Proj(Γτ); saturation; the
//! clamped θ̂ update; the exact ZOH advance of η, λ and the four ψ), `*/law` the
//! algebraic law alone (u, z, α, τ, Proj(Γτ) at one instant, no filter
//! advance, as `arc eval` computes it):
//!
//! | row | what |
//! |---|---|
//! | `runtime/step`, `runtime/law` | [`arc::core::Controller`] built from the spec at run time (the recursion traced at construction, its derivatives by tangents on the graph, lowered to a register tape); `step` is `Controller::step_into`, the whole sample with the law's outputs written into one reused `Sample` |
//! | `runtime/step_ret` | `Controller::step`: the same sample returned by value (a `Sample` of a kilobyte zeroed and returned per call) |
//! | `runtime/step_u` | `Controller::step_u`: the same sample returning only the control, like the specialised and C steps, on the law's step tape (the outputs the generated code computes, optimised alone) |
//! | `runtime/step_u_own` | `step_u` again, on 64 controllers each built from the spec on its own, where the other runtime rows step clones of one built controller: 64 copies of the law's tapes and design pass through the cache instead of one |
//! | `specialised/step`, `specialised/law` | `arc::derive::from_spec!`: the traced law as straight-line Rust |
//! | `c/step`, `c/law` | the same spec through `arc gen --lang c` (build.rs), compiled with `cc -O3`, called through FFI |
//! | `specialised/loop`, `runtime/loop_u` | one controller (specialised; runtime with `step_u`) stepped sample after sample through a recorded motion, as a control loop steps it: the warm-loop counterpart of the `*/step` rows |
//! | `closed_form/law` | the hand-derived, hand-optimised law of `docs/design/motor-closed-form.md` (`tests/it/motor_closed_form.rs`): the flops the law needs |
//! | `closed_form/step` | that law inside a hand-written sampled loop (this file): the generated loop's checks, saturation, clamp and 2×2 ZOH advance written out with the library's Φ, Γ_en, Γ_d |
//!
//! The C rows need a C compiler at build time; without one (or with
//! `ARC_SKIP_C` set) the build goes on and this bench says that they were
//! skipped.
//!
//! Set-up is outside the timed closures: 64 seeded states (the closed form's
//! `random_motor_state`), each loaded into every variant's controller and
//! checked to give the same `u` before anything is timed. `*/law` rows cycle
//! through the states; `*/step` rows step fresh copies of the seeded
//! controllers in batches of 64 (the copies are made outside the timing), so
//! every timed sample starts from a seeded state. The seeded runtime
//! controllers are clones of one built controller (one shared law, as the
//! specialised controllers share one compiled law), except
//! `runtime/step_u_own`'s. Inputs and outputs go through `black_box`.
//!
//! Run: `cargo bench --bench motor`. After the group a table prints the
//! medians and the ratios the benchmark issue sets targets for (specialised ≤
//! 1.2× closed form for the law and 1.3× for the step, runtime ≤ 4× specialised
//! for the law and ≤ 3× for the step, C ≤ 1.2× specialised), then the seeded
//! steps once more, interleaved ([`interleaved`]: the median of each round's
//! ratio).
#![allow(missing_docs)]

use std::hint::black_box;
use std::path::Path;
use std::time::{Instant, SystemTime};

use arc::codegen::spec::{BasisExprs, Spec};
use arc::core::{Controller, Sample};
use criterion::{BatchSize, Criterion};

mod support;

#[allow(dead_code)]
#[path = "../tests/it/motor_closed_form.rs"]
mod motor_closed_form;

arc::derive::from_spec!("../examples/specs/motor.toml", name = motor_gen);

use motor_closed_form::{
    motor_law_with, random_motor_state, MotorConstants, MotorGains, MotorState,
};

/// The generated C (`OUT_DIR/motor_c/motor.{h,c}`, see build.rs), called through FFI.
#[cfg(arc_bench_c)]
#[allow(unsafe_code)]
mod motor_c {
    use std::os::raw::c_int;

    /// `MOTOR_IN_LEN`, `MOTOR_OUT_LEN`, … read from the generated header by build.rs.
    pub mod dims {
        include!(concat!(env!("OUT_DIR"), "/motor_c/dims.rs"));
    }

    /// `motor_state` of `motor.h` (four arrays of double and the last
    /// sample time, in this order).
    #[repr(C)]
    #[derive(Clone, Copy, Debug)]
    pub struct State {
        pub eta: [f64; dims::N],
        pub lambda: [f64; dims::N],
        pub psi: [f64; dims::N * dims::P],
        pub theta_hat: [f64; dims::DIM_THETA],
        pub t_last: f64,
    }

    extern "C" {
        fn motor_eval(inp: *const f64, out: *mut f64);
        fn motor_init(s: *mut State);
        fn motor_step(s: *mut State, t: f64, y: f64, yr: *const f64, u: *mut f64) -> c_int;
    }

    /// `motor_eval`.
    #[inline]
    pub fn eval(inp: &[f64; dims::IN_LEN], out: &mut [f64; dims::OUT_LEN]) {
        // SAFETY: `motor_eval` reads MOTOR_IN_LEN doubles from `in` and writes
        // MOTOR_OUT_LEN doubles to `out` and touches nothing else; the array
        // lengths are those constants, read from the same generated header.
        unsafe { motor_eval(inp.as_ptr(), out.as_mut_ptr()) }
    }

    /// `motor_init`.
    pub fn init() -> State {
        let mut s = State {
            eta: [0.0; dims::N],
            lambda: [0.0; dims::N],
            psi: [0.0; dims::N * dims::P],
            theta_hat: [0.0; dims::DIM_THETA],
            t_last: 0.0,
        };
        // SAFETY: `s` is a valid, exclusively borrowed `motor_state` (same
        // field types, order and lengths, `repr(C)`); `motor_init` only writes it.
        unsafe { motor_init(&mut s) };
        s
    }

    /// `motor_step`: the control on `MOTOR_OK`, else the C error code.
    #[inline]
    pub fn step(s: &mut State, t: f64, y: f64, yr: &[f64; dims::RHO + 1]) -> Result<f64, c_int> {
        let mut u = 0.0;
        // SAFETY: `s` is a valid exclusive `motor_state` (see `init`); `yr`
        // holds the MOTOR_RHO + 1 doubles `motor_step` reads; `u` is one
        // writable double. The C code keeps no pointer after returning.
        let rc = unsafe { motor_step(s, t, y, yr.as_ptr(), &mut u) };
        if rc == 0 {
            Ok(u)
        } else {
            Err(rc)
        }
    }

    // The C and the specialised Rust come from the same spec and generator.
    const _: () = assert!(
        dims::IN_LEN == super::motor_gen::IN_LEN
            && dims::OUT_LEN == super::motor_gen::OUT_LEN
            && dims::RHO == super::motor_gen::RHO
    );
}

/// The hand-written sampled loop around the closed-form law (`closed_form/step`):
/// the same per-sample work as the generated `Controller::step` — input and
/// output finiteness checks, saturation, `θ̂ ← clamp(θ̂ + T_s Proj(Γτ))`, and
/// `x ← Φ x + Γ w` for η (w = y), λ (w = u) and each ψ_j (w = q_j(y)) — with
/// the basis written as the closed form writes it (one `sin_cos`, triple angles).
struct ClosedFormLoop {
    law: MotorConstants,
    phi: [[f64; 2]; 2],
    gamma_en: [f64; 2],
    gamma_d: [f64; 2],
    ts: f64,
    u_max: f64,
    two_pi_over_p: f64,
    theta_min: [f64; 7],
    theta_max: [f64; 7],
}

/// The closed-form loop's state.
#[derive(Clone, Copy, Debug)]
struct ClosedFormState {
    eta: [f64; 2],
    lambda: [f64; 2],
    psi: [[f64; 2]; 4],
    theta_hat: [f64; 7],
}

impl ClosedFormLoop {
    #[inline]
    fn advance(&self, x: &mut [f64; 2], w: f64, g: &[f64; 2]) {
        let [x0, x1] = *x;
        *x = [
            g[0] * w + self.phi[0][0] * x0 + self.phi[0][1] * x1,
            g[1] * w + self.phi[1][0] * x0 + self.phi[1][1] * x1,
        ];
    }

    #[inline]
    fn step(&self, st: &mut ClosedFormState, t: f64, y: f64, yr: &[f64; 3]) -> Option<f64> {
        if !(t.is_finite() && y.is_finite() && yr.iter().all(|v| v.is_finite())) {
            return None;
        }
        let s = MotorState {
            t,
            y,
            eta: st.eta,
            lambda: st.lambda,
            psi: st.psi,
            theta_hat: st.theta_hat,
            yr: *yr,
        };
        let law = motor_law_with(&self.law, &s);
        if !(law.u.is_finite() && law.theta_hat_dot.iter().all(|v| v.is_finite())) {
            return None;
        }
        let u = law.u.clamp(-self.u_max, self.u_max);
        let (sn, cs) = (self.two_pi_over_p * y).sin_cos();
        let q = [
            cs,
            sn,
            cs * (4.0 * cs * cs - 3.0),
            sn * (3.0 - 4.0 * sn * sn),
        ];
        for r in 0..7 {
            let next = st.theta_hat[r] + self.ts * law.theta_hat_dot[r];
            st.theta_hat[r] = next.clamp(self.theta_min[r], self.theta_max[r]);
        }
        self.advance(&mut st.eta, y, &self.gamma_en);
        self.advance(&mut st.lambda, u, &self.gamma_en);
        for j in 0..4 {
            self.advance(&mut st.psi[j], q[j], &self.gamma_d);
        }
        Some(u)
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-7 * (1.0 + a.abs().max(b.abs()))
}

/// The `*/loop` rows' motion: 4096 samples (1.6 s at 2.5 kHz) of y and
/// `[y_r, ẏ_r, ÿ_r]` for y_r = 0.05 sin(2π t) and y = y_r + 2 µm sin(2π 7 t)
/// (a tracking error of the size the flagship's loop leaves).
fn loop_samples(ts: f64) -> Vec<(f64, [f64; 3])> {
    let w = std::f64::consts::TAU;
    (0..4096)
        .map(|k| {
            let t = k as f64 * ts;
            let yr = [
                0.05 * (w * t).sin(),
                0.05 * w * (w * t).cos(),
                -0.05 * w * w * (w * t).sin(),
            ];
            (yr[0] + 2e-6 * (7.0 * w * t).sin(), yr)
        })
        .collect()
}

const ROWS: [&str; 13] = [
    "closed_form/law",
    "specialised/law",
    "runtime/law",
    "c/law",
    "closed_form/step",
    "specialised/step",
    "runtime/step",
    "runtime/step_ret",
    "runtime/step_u",
    "runtime/step_u_own",
    "c/step",
    "specialised/loop",
    "runtime/loop_u",
];

/// Batches of fresh seeded controllers for the `*/step` rows.
const BATCH: BatchSize = BatchSize::NumIterations(64);

fn motor(c: &mut Criterion) {
    let spec = Spec::from_path(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/specs/motor.toml"),
    )
    .expect("examples/specs/motor.toml");
    let ts = spec.sample_time.expect("sample_time");
    let u_max = spec.u_max.expect("u_max");
    let states: Vec<MotorState> = (1..=64).map(random_motor_state).collect();
    let flat_psi = |s: &MotorState| {
        let mut psi = [0.0; 8];
        for j in 0..4 {
            psi[2 * j..2 * j + 2].copy_from_slice(&s.psi[j]);
        }
        psi
    };

    // One controller of each kind per seeded state, built outside the timing.
    // The runtime ones are clones of one constructed controller, each seeded
    // with its state: they share one law (its tapes and design), as the
    // specialised controllers share one compiled law, and differ in their
    // state alone. `runtime_own` builds each from the spec on its own (64
    // copies of the law: the `runtime/step_u_own` row).
    let seed = |mut ctl: Controller<BasisExprs>, s: &MotorState| {
        ctl.set_state(&s.eta, &s.lambda, &flat_psi(s), &s.theta_hat)
            .expect("state");
        ctl
    };
    let build = || Controller::new(spec.design, spec.basis.clone(), ts, spec.u_max);
    let one = build().expect("controller");
    let runtime: Vec<_> = states.iter().map(|s| seed(one.clone(), s)).collect();
    let runtime_own: Vec<_> = states
        .iter()
        .map(|s| seed(build().expect("controller"), s))
        .collect();
    let specialised: Vec<_> = states
        .iter()
        .map(|s| {
            let mut ctl = motor_gen::Controller::new();
            ctl.eta = s.eta;
            ctl.lambda = s.lambda;
            ctl.psi = s.psi;
            ctl.theta_hat = s.theta_hat;
            ctl
        })
        .collect();
    let zoh = runtime[0].zoh();
    let closed = ClosedFormLoop {
        law: MotorConstants::new(&MotorGains::practical()),
        phi: [
            [zoh.phi_row(0)[0], zoh.phi_row(0)[1]],
            [zoh.phi_row(1)[0], zoh.phi_row(1)[1]],
        ],
        gamma_en: [zoh.gamma_en()[0], zoh.gamma_en()[1]],
        gamma_d: [zoh.gamma_d()[0], zoh.gamma_d()[1]],
        ts,
        u_max,
        two_pi_over_p: std::f64::consts::TAU / 0.06,
        theta_min: spec.design.theta_min().try_into().expect("dim θ = 7"),
        theta_max: spec.design.theta_max().try_into().expect("dim θ = 7"),
    };
    let closed_states: Vec<_> = states
        .iter()
        .map(|s| ClosedFormState {
            eta: s.eta,
            lambda: s.lambda,
            psi: s.psi,
            theta_hat: s.theta_hat,
        })
        .collect();
    #[cfg(arc_bench_c)]
    let c_states: Vec<_> = states
        .iter()
        .map(|s| {
            let mut st = motor_c::init();
            st.eta = s.eta;
            st.lambda = s.lambda;
            st.psi = flat_psi(s);
            st.theta_hat = s.theta_hat;
            st
        })
        .collect();

    // Every variant computes the same control on every state (law and step).
    for (i, s) in states.iter().enumerate() {
        let reference = runtime[i].law(s.t, s.y, &s.yr).expect("law").u;
        let mut out = [0.0; motor_gen::OUT_LEN];
        motor_gen::eval(&specialised[i].input(s.t, s.y, &s.yr), &mut out);
        let closed_u = motor_law_with(&closed.law, s).u;
        assert!(close(out[0], reference), "specialised law at state {i}");
        assert!(close(closed_u, reference), "closed-form law at state {i}");
        let stepped = runtime[i].clone().step(s.t, s.y, &s.yr).expect("step").u;
        let mut slot = Sample::zeros();
        runtime[i]
            .clone()
            .step_into(s.t, s.y, &s.yr, &mut slot)
            .expect("step_into");
        assert_eq!(
            slot.u.to_bits(),
            stepped.to_bits(),
            "step_into at state {i}"
        );
        let lean = runtime[i]
            .clone()
            .step_u(s.t, s.y, &s.yr)
            .expect("step_u")
            .u;
        // The step tape's u: `step`'s to rounding (Controller::step_u).
        assert!(close(lean, stepped), "step_u at state {i}");
        let spec_u = { specialised[i] }.step(s.t, s.y, &s.yr).expect("step");
        let closed_u = closed
            .step(&mut { closed_states[i] }, s.t, s.y, &s.yr)
            .expect("step");
        assert!(
            close(spec_u, stepped) && close(closed_u, stepped),
            "step at state {i}"
        );
        #[cfg(arc_bench_c)]
        {
            let mut c_out = [0.0; motor_gen::OUT_LEN];
            motor_c::eval(&specialised[i].input(s.t, s.y, &s.yr), &mut c_out);
            assert!(close(c_out[0], reference), "C law at state {i}");
            let c_u = motor_c::step(&mut { c_states[i] }, s.t, s.y, &s.yr).expect("C step");
            assert!(close(c_u, stepped), "C step at state {i}");
        }
    }

    let since = SystemTime::now();
    let mut group = c.benchmark_group("motor");

    // The law alone.
    let mut i = 0;
    group.bench_function("closed_form/law", |b| {
        b.iter(|| {
            i = (i + 1) % states.len();
            black_box(motor_law_with(&closed.law, black_box(&states[i])).u)
        })
    });
    let mut i = 0;
    group.bench_function("specialised/law", |b| {
        b.iter(|| {
            i = (i + 1) % states.len();
            let s = &states[i];
            let inp = specialised[i].input(black_box(s.t), black_box(s.y), black_box(&s.yr));
            let mut out = [0.0; motor_gen::OUT_LEN];
            motor_gen::eval(&inp, &mut out);
            black_box(out[0])
        })
    });
    let mut i = 0;
    group.bench_function("runtime/law", |b| {
        b.iter(|| {
            i = (i + 1) % states.len();
            let s = &states[i];
            black_box(
                runtime[i]
                    .law(black_box(s.t), black_box(s.y), black_box(&s.yr))
                    .map(|o| o.u),
            )
        })
    });
    #[cfg(arc_bench_c)]
    {
        let mut i = 0;
        group.bench_function("c/law", |b| {
            b.iter(|| {
                i = (i + 1) % states.len();
                let s = &states[i];
                // The input vector is built as the specialised row builds it.
                let inp = specialised[i].input(black_box(s.t), black_box(s.y), black_box(&s.yr));
                let mut out = [0.0; motor_gen::OUT_LEN];
                motor_c::eval(&inp, &mut out);
                black_box(out[0])
            })
        });
    }

    // The whole sample, each from a fresh seeded state.
    let mut i = 0;
    group.bench_function("closed_form/step", |b| {
        b.iter_batched_ref(
            || {
                i = (i + 1) % states.len();
                (closed_states[i], states[i])
            },
            |(st, s)| black_box(closed.step(st, black_box(s.t), black_box(s.y), black_box(&s.yr))),
            BATCH,
        )
    });
    let mut i = 0;
    group.bench_function("specialised/step", |b| {
        b.iter_batched_ref(
            || {
                i = (i + 1) % states.len();
                (specialised[i], states[i])
            },
            |(ctl, s)| black_box(ctl.step(black_box(s.t), black_box(s.y), black_box(&s.yr))),
            BATCH,
        )
    });
    // The full sample into a reused `Sample` (`step_into`, what a loop that
    // reads the law's outputs is told to use), the same returned by value
    // (`step`: a kilobyte zeroed and returned per call), and the lean one
    // (`step_u`: the control only, like the specialised and C steps).
    type Stepper = fn(&mut Controller<BasisExprs>, &MotorState, &mut Sample) -> Option<f64>;
    let steppers: [(&str, Stepper); 3] = [
        ("runtime/step", |c, s, slot| {
            c.step_into(s.t, s.y, &s.yr, slot).ok().map(|()| slot.u)
        }),
        ("runtime/step_ret", |c, s, _| {
            c.step(s.t, s.y, &s.yr).ok().map(|o| o.u)
        }),
        ("runtime/step_u", |c, s, _| {
            c.step_u(s.t, s.y, &s.yr).ok().map(|o| o.u)
        }),
    ];
    let own: [(&str, Stepper); 1] = [("runtime/step_u_own", steppers[2].1)];
    for (name, step, seeded) in steppers
        .into_iter()
        .map(|(n, s)| (n, s, &runtime))
        .chain(own.into_iter().map(|(n, s)| (n, s, &runtime_own)))
    {
        let mut i = 0;
        let mut slot = Sample::zeros();
        group.bench_function(name, |b| {
            b.iter_batched_ref(
                || {
                    i = (i + 1) % states.len();
                    (seeded[i].clone(), states[i])
                },
                |(ctl, s)| black_box(step(ctl, black_box(s), &mut slot)),
                BATCH,
            )
        });
    }
    // One controller stepped sample after sample, as a control loop steps
    // it: the samples of a recorded motion (y following a 1 Hz reference
    // with a small tracking error), replayed in a ring with the time still
    // increasing, so the state, the cache and the branch history are those
    // of a running loop rather than of a fresh seeded copy.
    let ring = loop_samples(ts);
    let mut k = 0usize;
    let mut ctl = specialised[0];
    ctl.t_last = f64::NEG_INFINITY;
    group.bench_function("specialised/loop", |b| {
        b.iter(|| {
            k += 1;
            let (y, yr) = &ring[k % ring.len()];
            // Every sample accepted: the row times the sample, not a refusal.
            let u = ctl.step(black_box(k as f64 * ts), black_box(*y), black_box(yr));
            black_box(u.expect("a loop sample"))
        })
    });
    let mut k = 0usize;
    let mut ctl = runtime[0].clone();
    ctl.reset_time();
    group.bench_function("runtime/loop_u", |b| {
        b.iter(|| {
            k += 1;
            let (y, yr) = &ring[k % ring.len()];
            let u = ctl.step_u(black_box(k as f64 * ts), black_box(*y), black_box(yr));
            black_box(u.expect("a loop sample").u)
        })
    });
    #[cfg(arc_bench_c)]
    {
        let mut i = 0;
        group.bench_function("c/step", |b| {
            b.iter_batched_ref(
                || {
                    i = (i + 1) % states.len();
                    (c_states[i], states[i])
                },
                |(st, s)| {
                    black_box(motor_c::step(
                        st,
                        black_box(s.t),
                        black_box(s.y),
                        black_box(&s.yr),
                    ))
                },
                BATCH,
            )
        });
    }
    group.finish();
    interleaved(&specialised, &runtime, &states);

    #[cfg(not(arc_bench_c))]
    println!(
        "motor: c/law and c/step skipped: {}",
        env!("ARC_BENCH_C_SKIPPED")
    );
    support::print_table(
        "motor",
        &ROWS,
        &[
            ("specialised/law", "closed_form/law", Some(1.2)),
            ("specialised/step", "closed_form/step", Some(1.3)),
            ("runtime/law", "specialised/law", Some(4.0)),
            ("runtime/step", "specialised/step", Some(3.0)),
            ("runtime/step_ret", "specialised/step", None),
            ("runtime/step_u", "specialised/step", Some(3.0)),
            ("runtime/step_u_own", "specialised/step", None),
            ("runtime/loop_u", "specialised/loop", None),
            ("c/law", "specialised/law", Some(1.2)),
            ("c/step", "specialised/step", Some(1.2)),
        ],
        since,
    );
}

/// Rounds of [`interleaved`] (`ARC_BENCH_ROUNDS` overrides; at least 1).
const ROUNDS: usize = 4000;

/// Whether this run is criterion's benchmark mode (`cargo bench` passes
/// `--bench`; `cargo test --benches` does not, and criterion then runs each
/// row once as a test) with no option that lists or profiles instead, and
/// its name filters, if any, name a seeded step row or `interleaved`.
fn interleaved_wanted() -> bool {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mode = args.iter().any(|a| a == "--bench")
        && !args
            .iter()
            .any(|a| matches!(a.as_str(), "--test" | "--list" | "--profile-time"));
    let filters: Vec<&String> = args.iter().filter(|a| !a.starts_with('-')).collect();
    let named = filters.is_empty()
        || filters
            .iter()
            .any(|f| f.contains("step") || f.contains("interleaved"));
    mode && named
}

/// One timed batch of [`interleaved`]: ns per sample of `step` over copies
/// of `seeded` made just before the clock starts (as criterion's batches
/// are), each with its state.
fn batch<C: Clone>(
    seeded: &[C],
    states: &[MotorState],
    mut step: impl FnMut(&mut C, &MotorState) -> f64,
    sink: &mut f64,
) -> f64 {
    let mut copies: Vec<(C, MotorState)> =
        seeded.iter().cloned().zip(states.iter().copied()).collect();
    let start = Instant::now();
    for (ctl, s) in &mut copies {
        *sink += black_box(step(ctl, black_box(s)));
    }
    let ns = start.elapsed().as_secs_f64() * 1e9 / states.len() as f64;
    drop(copies);
    ns
}

/// The seeded step rows again, interleaved: each round times a batch of the
/// 64 seeded specialised controllers, one of fresh runtime copies stepped
/// with `step_u` and one with `step_into`, back to back, in an order that
/// rotates from round to round (each batch's copies made just before it is
/// timed; one `Instant` pair per batch of 64). A slow spell of this shared
/// machine hits the three batches of a round alike, where criterion's rows,
/// seconds apart, can each meet a different one; the median over the
/// rounds of each round's ratio is the figure. Run in benchmark mode only
/// ([`interleaved_wanted`]).
fn interleaved(
    specialised: &[motor_gen::Controller],
    runtime: &[Controller<BasisExprs>],
    states: &[MotorState],
) {
    if !interleaved_wanted() {
        return;
    }
    let rounds = std::env::var("ARC_BENCH_ROUNDS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(ROUNDS)
        .max(1);
    let mut times: [Vec<f64>; 3] = Default::default();
    let mut slot = Sample::zeros();
    let mut sink = 0.0;
    for round in 0..rounds {
        for k in 0..3 {
            let which = (round + k) % 3;
            let ns = match which {
                0 => batch(
                    specialised,
                    states,
                    |c, s| c.step(s.t, s.y, &s.yr).unwrap_or(0.0),
                    &mut sink,
                ),
                1 => batch(
                    runtime,
                    states,
                    |c, s| c.step_u(s.t, s.y, &s.yr).map_or(0.0, |o| o.u),
                    &mut sink,
                ),
                _ => batch(
                    runtime,
                    states,
                    |c, s| {
                        c.step_into(s.t, s.y, &s.yr, &mut slot)
                            .map_or(0.0, |()| slot.u)
                    },
                    &mut sink,
                ),
            };
            times[which].push(ns);
        }
    }
    black_box(sink);
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let ratio = |k: usize| median(times[k].iter().zip(&times[0]).map(|(r, s)| r / s).collect());
    let [spec, lean, full] = times.clone().map(median);
    println!("motor: the seeded steps interleaved, {rounds} rounds of 64 samples each (medians)");
    println!("  specialised/step {spec:>8.1} ns");
    println!(
        "  runtime/step_u   {lean:>8.1} ns   {:.2}× specialised (median of the rounds' ratios)",
        ratio(1)
    );
    println!(
        "  runtime/step     {full:>8.1} ns   {:.2}× specialised (median of the rounds' ratios)",
        ratio(2)
    );
}

fn main() {
    let mut c = support::config();
    motor(&mut c);
    c.final_summary();
}
