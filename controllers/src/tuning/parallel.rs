//! The parallel evaluation of a batch of positions on the current rayon pool, results in
//! position order (so that any thread count gives the same run), ticking an [`Observer`] as
//! each finishes: what the PSO's [`minimize`](super::minimize), the [`Local`](super::Local)
//! executor and a remote worker's [`evaluate_batch`](super::evaluate_batch) run.

use rayon::prelude::*;

use super::observer::Observer;

/// Evaluates `f` on every position in parallel (current rayon pool), results in position
/// order, ticking the observer after each evaluation.
pub(crate) fn evaluate_parallel<T, F, O>(positions: &[Vec<f64>], observer: &O, f: F) -> Vec<T>
where
    T: Send,
    F: Fn(&[f64]) -> T + Sync,
    O: Observer,
{
    let done = std::sync::atomic::AtomicUsize::new(0);
    let n = positions.len();
    positions
        .par_iter()
        .map(|x| {
            let out = f(x);
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            observer.on_evaluation(k, n);
            out
        })
        .collect()
}
