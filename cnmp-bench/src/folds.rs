//! Running the folds of a benchmark on a few threads.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use crate::error::Result;
use crate::shapes::Shape;

/// Runs `fold` on the folds `held_out` (every demo when `None`) of every
/// shape on `jobs` threads, calling `done` after each fold (from the
/// worker threads, one at a time) with its result, the number finished so
/// far and the number in all. The first error stops the handing out of
/// folds and is returned; otherwise the results are in shape, then fold
/// order.
pub fn run_folds<R: Send>(
    shapes: &[Shape],
    held_out: Option<&[usize]>,
    jobs: usize,
    fold: &(dyn Fn(&Shape, usize) -> Result<R> + Sync),
    done: &(dyn Fn(&R, usize, usize) + Sync),
) -> Result<Vec<R>> {
    let mut work = Vec::new();
    for (s, shape) in shapes.iter().enumerate() {
        match held_out {
            Some(h) => work.extend(h.iter().map(|&h| (s, h))),
            None => work.extend((0..shape.data.demos.len()).map(|h| (s, h))),
        }
    }
    run_parallel(&work, jobs, &|&(s, h)| fold(&shapes[s], h), done)
}

/// Runs `f` on every item of `work` on `jobs` threads, calling `done` after
/// each success (from the worker threads, one at a time) with the result,
/// the number finished so far and the number in all. The first error stops
/// the handing out of work and is returned; otherwise the results are in
/// `work`'s order.
fn run_parallel<W: Sync, R: Send>(
    work: &[W],
    jobs: usize,
    f: &(dyn Fn(&W) -> Result<R> + Sync),
    done: &(dyn Fn(&R, usize, usize) + Sync),
) -> Result<Vec<R>> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<R>>>> =
        Mutex::new((0..work.len()).map(|_| None).collect());
    let finished = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, work.len().max(1)) {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(w) = work.get(k) else { break };
                let r = f(w);
                let mut all = results.lock().unwrap_or_else(|e| e.into_inner());
                if let Ok(r) = &r {
                    done(r, finished.fetch_add(1, Ordering::Relaxed) + 1, work.len());
                }
                let failed = r.is_err();
                all[k] = Some(r);
                if failed {
                    // Stop handing out work: the first error is reported.
                    next.store(work.len(), Ordering::Relaxed);
                }
            });
        }
    });
    let all = results.into_inner().unwrap_or_else(|e| e.into_inner());
    all.into_iter().flatten().collect()
}
