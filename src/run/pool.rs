//! The one thread pool of a run: `--jobs` workers (0 or 1: sequential), results in input
//! order whatever the number of workers, so the output bytes do not depend on `--jobs`.

use rayon::prelude::*;

/// A rayon pool of `jobs` threads, or sequential.
pub struct Pool(Option<rayon::ThreadPool>);

impl Pool {
    pub fn new(jobs: usize) -> Self {
        Pool(if jobs > 1 {
            rayon::ThreadPoolBuilder::new()
                .num_threads(jobs)
                .build()
                .ok()
        } else {
            None
        })
    }

    /// `f` over `items` in order; in parallel with one `init()` per worker when pooled.
    pub fn map<T: Sync, S, R: Send>(
        &self,
        items: &[T],
        init: impl Fn() -> S + Sync + Send,
        f: impl Fn(&mut S, &T) -> R + Sync + Send,
    ) -> Vec<R> {
        match &self.0 {
            Some(pool) => pool.install(|| items.par_iter().map_init(&init, &f).collect()),
            None => {
                let mut state = init();
                items.iter().map(|t| f(&mut state, t)).collect()
            }
        }
    }
}
