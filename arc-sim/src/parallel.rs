//! Many simulations at once, one per core (rayon), in input order.

use rayon::prelude::*;

/// Run `f` on every job in parallel; results come back in the jobs' order.
pub fn run_parallel<J: Sync, R: Send>(jobs: &[J], f: impl Fn(&J) -> R + Sync + Send) -> Vec<R> {
    jobs.par_iter().map(f).collect()
}
