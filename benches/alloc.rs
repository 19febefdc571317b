//! The zero-allocation guarantee of the control step, checked with a counting
//! global allocator (a test binary of its own, since it replaces the
//! allocator of the whole process).
//!
//! The allocator counts every `alloc`, `alloc_zeroed` and `realloc` made by the
//! current thread (a thread-local counter, so the test harness's other threads
//! do not disturb a test). After construction and one warm-up sample, N control
//! samples of the runtime [`arc::core::Controller`] and of the compile-time
//! specialised controller (`from_spec!`) on `examples/specs/motor.toml` must
//! allocate exactly zero times; so must the runtime law alone, a refused sample
//! (non-finite input) and a deep runtime design (ρ = 6 with all 9 parameters
//! uncertain: a tape of about a million operations). `counter_counts` is the positive control: a `Vec` and a `Box` are
//! counted, so these tests can fail.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;
use std::path::Path;

use arc::codegen::spec::Spec;
use arc::core::Controller;

arc::derive::from_spec!("../examples/specs/motor.toml", name = motor_gen);

thread_local! {
    /// Allocations made by this thread (const-initialised and without a
    /// destructor: reading it never allocates).
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

/// The system allocator, counting.
struct Counting;

fn count() {
    // `try_with`: the slot may be gone while a thread is being torn down.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

#[allow(unsafe_code)]
// SAFETY: every method forwards its arguments unchanged to `System`, which
// upholds the `GlobalAlloc` contract; the counting touches only a
// thread-local `Cell` and never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's guarantees for `layout` are passed on as they are.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: `ptr` was allocated by `System` (through this wrapper) with `layout`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` (through this wrapper) with `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations this thread makes while running `f`.
fn allocations_in<R>(f: impl FnOnce() -> R) -> (u64, R) {
    let before = ALLOCATIONS.with(Cell::get);
    let r = f();
    (ALLOCATIONS.with(Cell::get) - before, r)
}

/// Control samples per check.
const N: usize = 5_000;

/// The motor's reference at sample `k` (a 1 Hz sine of 5 cm, as in the
/// paper's first experiment) and a measured position a little off it.
fn sample(k: usize) -> (f64, f64, [f64; 3]) {
    let t = k as f64 * 4e-4;
    let w = std::f64::consts::TAU;
    let yr = [
        0.05 * (w * t).sin(),
        0.05 * w * (w * t).cos(),
        -0.05 * w * w * (w * t).sin(),
    ];
    (t, yr[0] + 1e-4 * (3.0 * t).sin(), yr)
}

/// One warm-up sample, then the allocations of samples `1..=N` of
/// [`sample`] through `step` (which returns the sample's `u`), and the sum
/// of those `u`.
fn samples_allocations(mut step: impl FnMut(f64, f64, &[f64; 3]) -> f64) -> (u64, f64) {
    let (t, y, yr) = sample(0);
    step(t, y, &yr);
    allocations_in(|| {
        let mut acc = 0.0;
        for k in 1..=N {
            let (t, y, yr) = sample(k);
            acc += step(t, y, &yr);
        }
        acc
    })
}

fn spec(path: &str) -> Spec {
    Spec::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(path)).expect("spec")
}

#[test]
fn counter_counts() {
    let (n, v) = allocations_in(|| black_box(vec![1.0_f64; 16]));
    assert!(n >= 1, "a Vec was not counted");
    drop(v);
    let (n, b) = allocations_in(|| black_box(Box::new([0u8; 64])));
    assert_eq!(n, 1, "a Box was not counted once");
    drop(b);
    let (n, _) = allocations_in(|| black_box(1.0_f64 + 2.0));
    assert_eq!(n, 0, "arithmetic was counted");
}

#[test]
fn runtime_step_does_not_allocate() {
    let spec = spec("examples/specs/motor.toml");
    let mut ctl =
        Controller::new(spec.design, spec.basis.clone(), 4e-4, spec.u_max).expect("controller");
    let (n, u_sum) = samples_allocations(|t, y, yr| {
        ctl.step(black_box(t), black_box(y), black_box(yr))
            .expect("sample")
            .u
    });
    assert!(u_sum.is_finite());
    assert_eq!(n, 0, "{N} runtime control samples allocated {n} times");

    let (n, _) = allocations_in(|| {
        for k in 1..=N {
            let (t, y, yr) = sample(k);
            black_box(
                ctl.law(black_box(t), black_box(y), black_box(&yr))
                    .expect("law"),
            );
        }
    });
    assert_eq!(n, 0, "{N} runtime law evaluations allocated {n} times");

    let mut ctl = Controller::new(spec.design, spec.basis, 4e-4, spec.u_max).expect("controller");
    let mut slot = arc::core::Sample::zeros();
    let (n, u_sum) = samples_allocations(|t, y, yr| {
        ctl.step_into(black_box(t), black_box(y), black_box(yr), &mut slot)
            .expect("sample");
        slot.u
    });
    assert!(u_sum.is_finite());
    assert_eq!(n, 0, "{N} runtime samples into a slot allocated {n} times");

    // A refused sample builds its error without allocating either.
    let (_, _, yr) = sample(0);
    let (n, refused) = allocations_in(|| ctl.step(0.0, black_box(f64::NAN), &yr).is_err());
    assert!(refused);
    assert_eq!(n, 0, "a refused runtime sample allocated {n} times");
}

#[test]
fn runtime_step_with_the_estimator_does_not_allocate() {
    // The flagship's ARC1: the least-squares estimator runs in every sample,
    // under the spec's ramp hold of y.
    let spec = spec("examples/specs/motor-friction.toml");
    let hold = spec.output_hold;
    let est = spec
        .estimator
        .clone()
        .expect("ARC1's spec has an estimator");
    let mut ctl = Controller::new(spec.design, spec.basis, 4e-4, spec.u_max)
        .and_then(|c| c.with_output_hold(hold).with_estimator(&est.spec()))
        .expect("controller");
    let (n, u_sum) = samples_allocations(|t, y, yr| {
        ctl.step_u(black_box(t), black_box(y), black_box(yr))
            .expect("sample")
            .u
    });
    assert!(u_sum.is_finite());
    assert_eq!(n, 0, "{N} samples with the estimator allocated {n} times");
}

#[test]
fn specialised_step_does_not_allocate() {
    let mut ctl = motor_gen::Controller::new();
    let (t, y, yr) = sample(0);
    ctl.step(t, y, &yr).expect("warm-up sample");
    let (n, u_sum) = allocations_in(|| {
        let mut acc = 0.0;
        for k in 1..=N {
            let (t, y, yr) = sample(k);
            acc += ctl
                .step(black_box(t), black_box(y), black_box(&yr))
                .expect("sample");
        }
        acc
    });
    assert!(u_sum.is_finite());
    assert_eq!(n, 0, "{N} specialised control samples allocated {n} times");
}

#[test]
fn deep_runtime_step_does_not_allocate() {
    let spec = spec("tests/specs/rho6_nine_uncertain.toml");
    assert_eq!((spec.design.rho(), spec.design.uncertain().len()), (6, 9));
    let ts = spec.sample_time.expect("sample_time");
    let ctl = Controller::new(spec.design, spec.basis, ts, spec.u_max).expect("ctl");
    // Open loop, such a design's u grows within a few samples: step fresh
    // copies (made before counting) once each instead.
    let mut copies = vec![ctl; 8];
    let yr = |t: f64| {
        [
            t.sin(),
            t.cos(),
            -t.sin(),
            -t.cos(),
            t.sin(),
            t.cos(),
            -t.sin(),
        ]
        .map(|v| 0.01 * v)
    };
    copies[0]
        .clone()
        .step(0.0, 0.0, &yr(0.0))
        .expect("warm-up sample");
    let (n, _) = allocations_in(|| {
        for (k, c) in copies.iter_mut().enumerate() {
            let t = k as f64 * ts;
            // The law first, on the fresh state: after one open-loop sample
            // of this high-gain design λ is already huge.
            black_box(c.law(t, 0.0, &yr(t)).expect("law"));
            black_box(c.step(t, 0.009 * t.sin(), &yr(t)).expect("sample"));
        }
    });
    assert_eq!(
        n, 0,
        "8 runtime samples and laws at ρ = 6 allocated {n} times"
    );
}
