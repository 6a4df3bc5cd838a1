//! Deterministic data parallelism: work is cut into fixed-size chunks whose
//! results come back in chunk order, so a reduction over them is the same
//! floating-point sum whatever the number of threads, on the calling thread
//! alone ([`Par::Seq`]), or without the `parallel` feature.

/// Rows per chunk of the parallel passes over data. Fixed, so that the
/// reduction order — and therefore every bit of a fitted model — does not
/// depend on the thread count.
pub const CHUNK_ROWS: usize = 256;

/// Where the data-parallel passes of an operation run: the `par` field of
/// [`EmOptions`](crate::EmOptions), [`KMeansOptions`](crate::KMeansOptions)
/// and [`GmrOptions`](crate::GmrOptions), and the argument of the other
/// parallel entry points (as faer's `Par`). The work is cut into the same
/// fixed chunks either way and reduced in chunk order, so the result is the
/// same bit for bit whatever is chosen and however many threads there are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum Par {
    /// On the calling thread, chunk by chunk in order: for a caller's own
    /// parallel loop, where nested parallelism only adds overhead.
    Seq,
    /// On the current rayon pool: the global one, or the caller's own when
    /// called inside its `ThreadPool::install`. Without the crate's
    /// `parallel` feature this is [`Par::Seq`].
    #[default]
    Rayon,
}

impl Par {
    /// Whether this runs on rayon in this build.
    #[must_use]
    pub fn is_parallel(self) -> bool {
        cfg!(feature = "parallel") && self == Par::Rayon
    }
}

/// Maps `f(scratch, chunk_index, chunk)` over the consecutive chunks of `buf`
/// of `chunk_len` numbers (the last may be shorter), in parallel with the
/// `parallel` feature, and returns the results in chunk order. `init` makes a
/// scratch value per worker, reused across its chunks; `par` says where.
pub(crate) fn map_chunks_mut<S, T, I, F>(
    par: Par,
    buf: &mut [f64],
    chunk_len: usize,
    init: I,
    f: F,
) -> Vec<T>
where
    T: Send,
    I: Fn() -> S + Sync + Send,
    F: Fn(&mut S, usize, &mut [f64]) -> T + Sync + Send,
{
    if par.is_parallel() {
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            return buf
                .par_chunks_mut(chunk_len.max(1))
                .enumerate()
                .map_init(&init, |s, (i, c)| f(s, i, c))
                .collect();
        }
    }
    let mut s = init();
    buf.chunks_mut(chunk_len.max(1))
        .enumerate()
        .map(|(i, c)| f(&mut s, i, c))
        .collect()
}

/// Maps `f` over `0..n` where `par` says, results in index order: the loop
/// over independent tasks (restarts, models, folds, candidate K) of this
/// crate and of the crates built on it.
pub fn map_indices<T, F>(par: Par, n: usize, f: F) -> Vec<T>
where
    T: Send,
    F: Fn(usize) -> T + Sync + Send,
{
    if par.is_parallel() {
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            return (0..n).into_par_iter().map(f).collect();
        }
    }
    (0..n).map(f).collect()
}

/// Runs `f` on every item of `items` where `par` says (each item on one
/// thread; the items are independent).
pub fn for_each_mut<T, F>(par: Par, items: &mut [T], f: F)
where
    T: Send,
    F: Fn(&mut T) + Sync + Send,
{
    if par.is_parallel() {
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            items.par_iter_mut().for_each(f);
            return;
        }
    }
    items.iter_mut().for_each(f);
}

/// Like [`map_chunks_mut`] over two buffers cut into the same number of
/// chunks (`a` by `a_len`, `b` by `b_len` numbers): `f(scratch, chunk_index,
/// a_chunk, b_chunk)`, results in chunk order.
pub(crate) fn map_chunks2_mut<S, T, I, F>(
    par: Par,
    a: &mut [f64],
    a_len: usize,
    b: &mut [f64],
    b_len: usize,
    init: I,
    f: F,
) -> Vec<T>
where
    T: Send,
    I: Fn() -> S + Sync + Send,
    F: Fn(&mut S, usize, &mut [f64], &mut [f64]) -> T + Sync + Send,
{
    if par.is_parallel() {
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            return a
                .par_chunks_mut(a_len.max(1))
                .zip(b.par_chunks_mut(b_len.max(1)))
                .enumerate()
                .map_init(&init, |s, (i, (x, y))| f(s, i, x, y))
                .collect();
        }
    }
    let mut s = init();
    a.chunks_mut(a_len.max(1))
        .zip(b.chunks_mut(b_len.max(1)))
        .enumerate()
        .map(|(i, (x, y))| f(&mut s, i, x, y))
        .collect()
}

#[cfg(all(test, feature = "parallel"))]
mod tests {
    use super::*;
    use std::thread::ThreadId;

    /// The calling thread, and the threads `map_indices` ran its items on,
    /// in a two-thread pool.
    fn threads_used(par: Par) -> (ThreadId, Vec<ThreadId>) {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        pool.install(|| {
            let ids = map_indices(par, 64, |_| {
                // Long enough that both workers take items.
                std::thread::sleep(std::time::Duration::from_millis(1));
                std::thread::current().id()
            });
            (std::thread::current().id(), ids)
        })
    }

    #[test]
    fn for_each_mut_visits_every_item_once_either_way() {
        for par in [Par::Seq, Par::Rayon] {
            let mut items: Vec<u64> = (0..100).collect();
            for_each_mut(par, &mut items, |x| *x = *x * *x + 1);
            assert!(
                items
                    .iter()
                    .enumerate()
                    .all(|(i, &x)| x == (i * i + 1) as u64)
            );
        }
    }

    #[test]
    fn seq_keeps_the_work_on_the_calling_thread_and_rayon_uses_the_callers_pool() {
        let (caller, ids) = threads_used(Par::Seq);
        assert!(ids.iter().all(|&id| id == caller));
        let (caller, ids) = threads_used(Par::Rayon);
        assert!(
            ids.iter().any(|&id| id != caller),
            "rayon used both workers"
        );
        assert_eq!(Par::default(), Par::Rayon);
    }
}
