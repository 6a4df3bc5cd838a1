//! Deterministic data parallelism: work is cut into fixed-size chunks whose
//! results come back in chunk order, so a reduction over them is the same
//! floating-point sum whatever the number of threads, on the calling thread
//! alone ([`sequential`]), or without the `parallel` feature.

/// Rows per chunk of the parallel passes over data. Fixed, so that the
/// reduction order — and therefore every bit of a fitted model — does not
/// depend on the thread count.
pub const CHUNK_ROWS: usize = 256;

#[cfg(feature = "parallel")]
thread_local! {
    /// Set by [`sequential`] for the duration of its closure.
    static SEQUENTIAL: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `f` with every pass of this crate that it starts (EM, GMR batches,
/// model selection, cross-validation) done on the calling thread, chunk by
/// chunk in order: what a build without the `parallel` feature does. The
/// result is bit-identical to a parallel run, since the chunks and the
/// reduction order are fixed. Useful inside a caller's own parallel loop,
/// where nested parallelism only adds overhead.
pub fn sequential<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(feature = "parallel")]
    {
        /// Restores the previous setting, also when `f` unwinds.
        struct Restore(bool);
        impl Drop for Restore {
            fn drop(&mut self) {
                SEQUENTIAL.with(|s| s.set(self.0));
            }
        }
        let _restore = Restore(SEQUENTIAL.with(|s| s.replace(true)));
        f()
    }
    #[cfg(not(feature = "parallel"))]
    f()
}

/// Whether the passes run on rayon here: the `parallel` feature, outside
/// [`sequential`].
#[cfg(feature = "parallel")]
fn on_rayon() -> bool {
    !SEQUENTIAL.with(std::cell::Cell::get)
}

/// Maps `f(scratch, chunk_index, chunk)` over the consecutive chunks of `buf`
/// of `chunk_len` numbers (the last may be shorter), in parallel with the
/// `parallel` feature, and returns the results in chunk order. `init` makes a
/// scratch value per worker, reused across its chunks.
pub(crate) fn map_chunks_mut<S, T, I, F>(buf: &mut [f64], chunk_len: usize, init: I, f: F) -> Vec<T>
where
    T: Send,
    I: Fn() -> S + Sync + Send,
    F: Fn(&mut S, usize, &mut [f64]) -> T + Sync + Send,
{
    #[cfg(feature = "parallel")]
    if on_rayon() {
        use rayon::prelude::*;
        return buf
            .par_chunks_mut(chunk_len.max(1))
            .enumerate()
            .map_init(&init, |s, (i, c)| f(s, i, c))
            .collect();
    }
    let mut s = init();
    buf.chunks_mut(chunk_len.max(1))
        .enumerate()
        .map(|(i, c)| f(&mut s, i, c))
        .collect()
}

/// Maps `f` over `0..n` (in parallel with the `parallel` feature), results in
/// index order.
pub(crate) fn map_indices<T, F>(n: usize, f: F) -> Vec<T>
where
    T: Send,
    F: Fn(usize) -> T + Sync + Send,
{
    #[cfg(feature = "parallel")]
    if on_rayon() {
        use rayon::prelude::*;
        return (0..n).into_par_iter().map(f).collect();
    }
    (0..n).map(f).collect()
}

/// Like [`map_chunks_mut`] over two buffers cut into the same number of
/// chunks (`a` by `a_len`, `b` by `b_len` numbers): `f(scratch, chunk_index,
/// a_chunk, b_chunk)`, results in chunk order.
pub(crate) fn map_chunks2_mut<S, T, I, F>(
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
    #[cfg(feature = "parallel")]
    if on_rayon() {
        use rayon::prelude::*;
        return a
            .par_chunks_mut(a_len.max(1))
            .zip(b.par_chunks_mut(b_len.max(1)))
            .enumerate()
            .map_init(&init, |s, (i, (x, y))| f(s, i, x, y))
            .collect();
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
    /// in a two-thread pool, inside [`sequential`] or not.
    fn threads_used(alone: bool) -> (ThreadId, Vec<ThreadId>) {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        pool.install(|| {
            let work = || {
                map_indices(64, |_| {
                    // Long enough that both workers take items.
                    std::thread::sleep(std::time::Duration::from_millis(1));
                    std::thread::current().id()
                })
            };
            let ids = if alone { sequential(work) } else { work() };
            (std::thread::current().id(), ids)
        })
    }

    #[test]
    fn sequential_keeps_the_work_on_the_calling_thread_and_restores_rayon() {
        let (caller, ids) = threads_used(true);
        assert!(ids.iter().all(|&id| id == caller));
        // Nested calls keep it, and leaving restores the parallel passes.
        sequential(|| sequential(|| assert!(!on_rayon())));
        assert!(on_rayon());
        let (caller, ids) = threads_used(false);
        assert!(
            ids.iter().any(|&id| id != caller),
            "rayon used both workers"
        );
    }
}
