//! Deterministic data parallelism: work is cut into fixed-size chunks whose
//! results come back in chunk order, so a reduction over them is the same
//! floating-point sum whatever the number of threads (or without the
//! `parallel` feature).

/// Rows per chunk of the parallel passes over data. Fixed, so that the
/// reduction order — and therefore every bit of a fitted model — does not
/// depend on the thread count.
pub const CHUNK_ROWS: usize = 256;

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
    {
        use rayon::prelude::*;
        buf.par_chunks_mut(chunk_len.max(1))
            .enumerate()
            .map_init(&init, |s, (i, c)| f(s, i, c))
            .collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        let mut s = init();
        buf.chunks_mut(chunk_len.max(1))
            .enumerate()
            .map(|(i, c)| f(&mut s, i, c))
            .collect()
    }
}

/// Maps `f` over `0..n` (in parallel with the `parallel` feature), results in
/// index order.
pub(crate) fn map_indices<T, F>(n: usize, f: F) -> Vec<T>
where
    T: Send,
    F: Fn(usize) -> T + Sync + Send,
{
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        (0..n).into_par_iter().map(f).collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        (0..n).map(f).collect()
    }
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
    {
        use rayon::prelude::*;
        a.par_chunks_mut(a_len.max(1))
            .zip(b.par_chunks_mut(b_len.max(1)))
            .enumerate()
            .map_init(&init, |s, (i, (x, y))| f(s, i, x, y))
            .collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        let mut s = init();
        a.chunks_mut(a_len.max(1))
            .zip(b.chunks_mut(b_len.max(1)))
            .enumerate()
            .map(|(i, (x, y))| f(&mut s, i, x, y))
            .collect()
    }
}
