//! `from_spec!(…, arc_core = PATH)`: the expansion reaches `libm` through the
//! arc-core at PATH — here `::arc_core` itself, as for a crate that depends on
//! arc-core and arc-derive without the facade `arc` — and steps like the
//! default expansion (through `::arc::core`).

arc_derive::from_spec!(
    "../examples/specs/motor.toml",
    name = direct,
    arc_core = ::arc_core
);
arc_derive::from_spec!("../examples/specs/motor.toml", name = facade);

#[test]
fn both_paths_give_the_same_samples() {
    let (mut a, mut b) = (direct::Controller::new(), facade::Controller::new());
    for k in 0..50 {
        let t = k as f64 * direct::SAMPLE_TIME;
        let y = 1e-3 * (3.0 * t).sin();
        let yr = [0.0; direct::RHO + 1];
        let (ua, ub) = (
            a.step(t, y, &yr).expect("step"),
            b.step(t, y, &yr).expect("step"),
        );
        assert_eq!(ua.to_bits(), ub.to_bits(), "sample {k}");
    }
}
