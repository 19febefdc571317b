//! The CI-sized soak: the run of `examples/soak` (see `examples/soak/run.rs`
//! for the conditions) with 375 000 samples (150 s of plant time) and 50 s
//! windows instead of 10⁸ samples and minutes. The first window after the
//! transient is then [50, 100) s: shorter windows put it inside the
//! adaptation transient (with 20 s windows [20, 40) s has max |e| 28.5 µm,
//! below the 33.2 µm steady state that the 10⁸-sample run sees from 60 s to
//! the end), and the check would compare the transient with the steady state.

#[path = "../../examples/soak/run.rs"]
#[allow(dead_code)]
mod run;

#[test]
fn short_soak_meets_the_soak_conditions() {
    let window = 50.0;
    let report = run::soak(&run::SoakConfig {
        samples: 375_000,
        window,
        progress_every: 0,
    });
    eprintln!("{}", run::summary(&report, window));
    let failures = report.failures();
    assert!(failures.is_empty(), "{failures:#?}");
    // The soak conditions are relative (the last window against the first);
    // this is the absolute one: a regression ceiling, 1.5× the 33.1 µm max |e|
    // of both windows measured on this test's base (main at ff38777).
    let (first, last) = report.first_and_last();
    for (name, w) in [("first", first), ("last", last)] {
        assert!(
            w.max_e <= 50e-6,
            "{name} window: max |e| {:.2} µm above the 50 µm ceiling",
            w.max_e * 1e6
        );
    }
}
