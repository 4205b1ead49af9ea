//! The one thread pool of a run: `--jobs` workers (0 or 1: one, items in order), results in
//! input order whatever the number of workers, so the output bytes do not depend on `--jobs`.
//!
//! `--jobs` also bounds the trials of one study run together (`optimizer … { batch = q }`):
//! the pool has `jobs` slots; each item of [`Pool::map_sharing`] holds one while it runs and
//! may borrow the free ones for helper threads through [`Spare::map`]. A borrow never waits
//! (an item short of slots runs its work itself), so items cannot deadlock on each other;
//! an item starting waits until helpers give back what they borrowed.

use rayon::prelude::*;
use std::sync::{Condvar, Mutex, MutexGuard};

/// A rayon pool of `jobs` threads (items run in parallel when `jobs > 1`). The optimizers'
/// own parallel parts (GP fit starts, acquisition scoring and refinement) run on the pool of
/// the item calling them, so a run never uses more than `jobs` threads for them; with one
/// job the items run in order on the pool's single thread.
pub struct Pool {
    threads: Option<rayon::ThreadPool>,
    slots: Slots,
}

/// Free slots out of `jobs`.
struct Slots {
    free: Mutex<usize>,
    freed: Condvar,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

impl Slots {
    fn acquire(&self) {
        let mut free = lock(&self.free);
        while *free == 0 {
            free = self
                .freed
                .wait(free)
                .unwrap_or_else(|poisoned| poisoned.into_inner());
        }
        *free -= 1;
    }

    fn try_acquire(&self) -> bool {
        let mut free = lock(&self.free);
        if *free == 0 {
            return false;
        }
        *free -= 1;
        true
    }

    fn release(&self) {
        *lock(&self.free) += 1;
        self.freed.notify_one();
    }
}

/// Gives a slot back when dropped (also when the holder panics).
struct Held<'a>(&'a Slots);

impl Drop for Held<'_> {
    fn drop(&mut self) {
        self.0.release();
    }
}

/// The free slots of the pool an item of [`Pool::map_sharing`] may borrow.
pub struct Spare<'a>(&'a Slots);

impl Pool {
    pub fn new(jobs: usize) -> Self {
        let jobs = jobs.max(1);
        Pool {
            threads: rayon::ThreadPoolBuilder::new()
                .num_threads(jobs)
                .build()
                .ok(),
            slots: Slots {
                free: Mutex::new(jobs),
                freed: Condvar::new(),
            },
        }
    }

    /// `f` over `items` in order; in parallel with one `init()` per worker when pooled.
    pub fn map<T: Sync, S, R: Send>(
        &self,
        items: &[T],
        init: impl Fn() -> S + Sync + Send,
        f: impl Fn(&mut S, &T) -> R + Sync + Send,
    ) -> Vec<R> {
        let in_order = || {
            let mut state = init();
            items.iter().map(|t| f(&mut state, t)).collect()
        };
        match &self.threads {
            Some(pool) if pool.current_num_threads() > 1 => {
                pool.install(|| items.par_iter().map_init(&init, &f).collect())
            }
            Some(pool) => pool.install(in_order),
            None => in_order(),
        }
    }

    /// `f` over `items` in order, each holding one of the `jobs` slots while it runs and
    /// given the [`Spare`] slots to run parts of its work on.
    pub fn map_sharing<T: Sync, R: Send>(
        &self,
        items: &[T],
        f: impl Fn(&T, &Spare<'_>) -> R + Sync + Send,
    ) -> Vec<R> {
        let spare = Spare(&self.slots);
        self.map(
            items,
            || (),
            |_, item| {
                self.slots.acquire();
                let _held = Held(&self.slots);
                f(item, &spare)
            },
        )
    }
}

impl Spare<'_> {
    /// `f` over `items`, results in order: on the calling thread and on one helper thread per
    /// free slot borrowed (at most `items.len() - 1`), each taking the next item left.
    pub fn map<T: Send, R: Send>(&self, items: Vec<T>, f: impl Fn(T) -> R + Sync) -> Vec<R> {
        let n = items.len();
        let mut helpers = 0;
        while helpers + 1 < n && self.0.try_acquire() {
            helpers += 1;
        }
        if helpers == 0 {
            return items.into_iter().map(f).collect();
        }
        let queue = Mutex::new(items.into_iter().enumerate());
        let results: Mutex<Vec<Option<R>>> = Mutex::new((0..n).map(|_| None).collect());
        let work = || loop {
            let next = lock(&queue).next();
            let Some((i, item)) = next else {
                break;
            };
            let r = f(item);
            lock(&results)[i] = Some(r);
        };
        std::thread::scope(|scope| {
            for _ in 0..helpers {
                scope.spawn(|| {
                    let _held = Held(self.0);
                    work();
                });
            }
            work();
        });
        results
            .into_inner()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .into_iter()
            .flatten()
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::Duration;

    /// Items and their helpers never run more than `jobs` pieces of work at once, every
    /// piece runs, and results keep their order.
    #[test]
    fn sharing_stays_within_jobs_and_keeps_order() {
        for jobs in [1, 2, 4] {
            let pool = Pool::new(jobs);
            let (running, peak) = (AtomicUsize::new(0), AtomicUsize::new(0));
            let piece = |v: usize| {
                let now = running.fetch_add(1, Ordering::SeqCst) + 1;
                peak.fetch_max(now, Ordering::SeqCst);
                std::thread::sleep(Duration::from_millis(5));
                running.fetch_sub(1, Ordering::SeqCst);
                v
            };
            let units: Vec<usize> = (0..3).collect();
            let out = pool.map_sharing(&units, |u, spare| {
                spare.map((0..4).map(|k| u * 10 + k).collect(), piece)
            });
            let want: Vec<Vec<usize>> = (0..3)
                .map(|u| (0..4).map(|k| u * 10 + k).collect())
                .collect();
            assert_eq!(out, want);
            let peak = peak.load(Ordering::SeqCst);
            assert!(peak <= jobs, "jobs {jobs}: {peak} at once");
            if jobs == 4 {
                assert!(peak > 1);
            }
        }
    }
}
