//! Parallel transport as a block-diagonal linear map.
//!
//! On a product M₁ × … × M_P the transport Γ_{x→y} acts on each part's tangent
//! coordinates separately, so its d×d matrix is block diagonal, and on flat
//! parts (R^n) the block is the identity. Covariances and precisions move
//! between tangent spaces by the congruence Σ' = Γ Σ Γᵀ (thesis eqs. 2.49,
//! 2.52, 2.61); done block by block it costs a few hundred multiplications on
//! R¹ × R³ × Quat instead of the 2d³ of dense products, which is what the GMR
//! and the Gaussian product spend most of their time on.
//!
//! A manifold that is not a product is one dense block.

use crate::{Arg, Manifold, ManifoldError, validate};

/// One diagonal block: tangent rows/columns `start..start + len`, its len×len
/// entries at `values[at..]`, or the identity. The block of a
/// [flat](Manifold::is_flat) part is always the identity.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Block {
    start: usize,
    len: usize,
    at: usize,
    identity: bool,
    flat: bool,
}

/// A parallel transport Γ (or a composition of transports) stored as its
/// diagonal blocks, one per part of a product (see the [module](self) docs).
///
/// With the plugins `riepbd-euclidean` and `riepbd-quaternion` (not
/// dependencies of this crate, so this example runs as a test of
/// `crates/conformance`, `tests/transport.rs`):
///
/// ```ignore
/// use riepbd_euclidean::Euclidean;
/// use riepbd_manifold_core::{Manifold, ManifoldExt, Product, transport::BlockTransport};
/// use riepbd_quaternion::Quaternion;
///
/// let pose = Product::new(vec![Euclidean::new(3)?.shared(), Quaternion.shared()])?;
/// let (x, y) = (pose.origin(), [1.0, 2.0, 3.0, 0.6, 0.8, 0.0, 0.0]);
/// let mut gamma = BlockTransport::new(&pose);
/// gamma.set(&pose, &x, &y)?;
/// // The position block is the identity; the dense matrix agrees.
/// assert_eq!(gamma.to_dense(), pose.transport_matrix(&x, &y)?);
/// let sigma: Vec<f64> = (0..36).map(|k| if k % 7 == 0 { 2.0 } else { 0.1 }).collect();
/// let mut moved = vec![0.0; 36];
/// gamma.congruence(&sigma, &mut moved)?;
/// assert_eq!(&moved[..3], &sigma[..3]); // positions are not rotated
/// # Ok::<(), riepbd_manifold_core::ManifoldError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BlockTransport {
    dim: usize,
    blocks: Vec<Block>,
    values: Vec<f64>,
}

impl BlockTransport {
    /// The identity on the tangent spaces of `m`, laid out in `m`'s blocks.
    #[must_use]
    pub fn new(m: &dyn Manifold) -> Self {
        let mut t = BlockTransport {
            dim: 0,
            blocks: Vec::new(),
            values: Vec::new(),
        };
        t.lay_out(m);
        t
    }

    fn lay_out(&mut self, m: &dyn Manifold) {
        self.blocks.clear();
        let mut at = 0;
        let mut push = |start: usize, len: usize, flat: bool, blocks: &mut Vec<Block>| {
            blocks.push(Block {
                start,
                len,
                at,
                identity: true,
                flat,
            });
            at += len * len;
        };
        match m.as_product() {
            Some(p) => {
                for (i, part) in p.parts().iter().enumerate() {
                    let r = p.tangent_range(i);
                    push(r.start, r.len(), part.is_flat(), &mut self.blocks);
                }
            }
            None => push(0, m.dim(), m.is_flat(), &mut self.blocks),
        }
        self.dim = m.dim();
        self.values.clear();
        self.values.resize(at, 0.0);
    }

    fn fits(&self, m: &dyn Manifold) -> bool {
        if self.dim != m.dim() {
            return false;
        }
        match m.as_product() {
            Some(p) => {
                p.len() == self.blocks.len()
                    && self
                        .blocks
                        .iter()
                        .zip(p.parts())
                        .enumerate()
                        .all(|(i, (b, part))| {
                            p.tangent_range(i) == (b.start..b.start + b.len)
                                && b.flat == part.is_flat()
                        })
            }
            None => self.blocks.len() == 1 && self.blocks[0].flat == m.is_flat(),
        }
    }

    /// Sets Γ to the transport of `m` from `x` to `y`
    /// ([`Manifold::transport_matrix_into`] of each part), re-laying the
    /// blocks out if `m` is not the manifold of the last call.
    ///
    /// # Errors
    /// Wrong lengths, invalid points, or a part's [`ManifoldError::CutLocus`]
    /// (wrapped in [`ManifoldError::InPart`] for a product). Γ is then
    /// unspecified.
    pub fn set(&mut self, m: &dyn Manifold, x: &[f64], y: &[f64]) -> Result<(), ManifoldError> {
        if !self.fits(m) {
            self.lay_out(m);
        }
        let amb = m.ambient_dim();
        validate::length(m, Arg::Base, amb, x.len())?;
        validate::length(m, Arg::Target, amb, y.len())?;
        match m.as_product() {
            Some(p) => {
                for (i, (b, part)) in self.blocks.iter_mut().zip(p.parts()).enumerate() {
                    let r = p.point_range(i);
                    let g = &mut self.values[b.at..b.at + b.len * b.len];
                    set_block(b, &**part, &x[r.clone()], &y[r], g)
                        .map_err(|e| e.in_part(i, part.label()))?;
                }
            }
            None => set_block(&mut self.blocks[0], m, x, y, &mut self.values)?,
        }
        Ok(())
    }

    /// The tangent dimension d.
    #[must_use]
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Γ as a dense d×d row-major matrix.
    #[must_use]
    pub fn to_dense(&self) -> Vec<f64> {
        let d = self.dim;
        let mut out = vec![0.0; d * d];
        for b in &self.blocks {
            for i in 0..b.len {
                for j in 0..b.len {
                    out[(b.start + i) * d + b.start + j] = if b.identity {
                        f64::from(u8::from(i == j))
                    } else {
                        self.values[b.at + i * b.len + j]
                    };
                }
            }
        }
        out
    }

    /// Sets `self` to `after · before` (transport by `before`, then by
    /// `after`); both must be laid out for the same manifold.
    ///
    /// # Errors
    /// [`ManifoldError::InvalidParameter`] if their block layouts differ.
    pub fn compose(
        &mut self,
        after: &BlockTransport,
        before: &BlockTransport,
    ) -> Result<(), ManifoldError> {
        let same = after.blocks.len() == before.blocks.len()
            && after
                .blocks
                .iter()
                .zip(&before.blocks)
                .all(|(a, b)| a.start == b.start && a.len == b.len);
        if !same {
            return Err(ManifoldError::InvalidParameter {
                manifold: "parallel transport",
                name: "composed transports",
                value: format!("{} and {} blocks", after.blocks.len(), before.blocks.len()),
                reason: "both must come from the same manifold",
            });
        }
        self.dim = after.dim;
        self.blocks.clone_from(&after.blocks);
        self.values.resize(after.values.len(), 0.0);
        for (k, (a, b)) in after.blocks.iter().zip(&before.blocks).enumerate() {
            let n = a.len;
            let out = &mut self.values[a.at..a.at + n * n];
            let (ga, gb) = (
                &after.values[a.at..a.at + n * n],
                &before.values[b.at..b.at + n * n],
            );
            let identity = match (a.identity, b.identity) {
                (true, true) => true,
                (true, false) => {
                    out.copy_from_slice(gb);
                    false
                }
                (false, true) => {
                    out.copy_from_slice(ga);
                    false
                }
                (false, false) => {
                    crate::with_const_dim!(n, [1 2 3 4], k => crate::linalg::matmul_kernel(ga, gb, k, out));
                    false
                }
            };
            self.blocks[k].identity = identity;
        }
        Ok(())
    }

    /// out = Γ v.
    ///
    /// # Errors
    /// [`ManifoldError::WrongLength`] unless `v` and `out` have d entries.
    pub fn apply(&self, v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.length(Arg::Tangent, self.dim, v.len())?;
        self.length(Arg::Output, self.dim, out.len())?;
        for b in &self.blocks {
            let (vb, ob) = (
                &v[b.start..b.start + b.len],
                &mut out[b.start..b.start + b.len],
            );
            if b.identity {
                ob.copy_from_slice(vb);
                continue;
            }
            let g = &self.values[b.at..b.at + b.len * b.len];
            for (o, row) in ob.iter_mut().zip(g.chunks_exact(b.len)) {
                *o = row.iter().zip(vb).map(|(a, c)| a * c).sum();
            }
        }
        Ok(())
    }

    /// out = Γ S Γᵀ for a symmetric d×d `s` (row-major); the result is
    /// exactly symmetric. Identity blocks cost nothing but copies.
    ///
    /// # Errors
    /// [`ManifoldError::WrongLength`] unless `s` and `out` have d² entries.
    pub fn congruence(&self, s: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        let n = self.dim;
        self.length(Arg::Matrix, n * n, s.len())?;
        self.length(Arg::Output, n * n, out.len())?;
        // With Γ = diag(Γ_1, …, Γ_P), block (p, q) of the result is
        // Γ_p S_pq Γ_qᵀ. Only the blocks on and below the diagonal are
        // computed; each is also written transposed above it, so the result
        // is symmetric by construction.
        for (p, bp) in self.blocks.iter().enumerate() {
            for bq in &self.blocks[..=p] {
                BlockPair {
                    gp: (!bp.identity).then(|| &self.values[bp.at..bp.at + bp.len * bp.len]),
                    gq: (!bq.identity).then(|| &self.values[bq.at..bq.at + bq.len * bq.len]),
                    rp: bp.start,
                    rq: bq.start,
                    lp: bp.len,
                    lq: bq.len,
                }
                .congruence(s, out, n);
            }
        }
        Ok(())
    }

    fn length(&self, arg: Arg, expected: usize, got: usize) -> Result<(), ManifoldError> {
        if expected == got {
            Ok(())
        } else {
            Err(self.length_error(arg, expected, got))
        }
    }

    #[cold]
    #[inline(never)]
    fn length_error(&self, arg: Arg, expected: usize, got: usize) -> ManifoldError {
        ManifoldError::WrongLength {
            manifold: format!(
                "parallel transport on a {}-dimensional tangent space",
                self.dim
            ),
            arg,
            expected,
            got,
        }
    }
}

/// Block (p, q) of a congruence: Γ_p (lp×lp, rows from `rp`) and Γ_q
/// (lq×lq, columns from `rq`), `None` for an identity block.
struct BlockPair<'a> {
    gp: Option<&'a [f64]>,
    gq: Option<&'a [f64]>,
    rp: usize,
    rq: usize,
    lp: usize,
    lq: usize,
}

impl BlockPair<'_> {
    /// out_pq = Γ_p S_pq Γ_qᵀ and out_qp = out_pqᵀ in the n×n matrices.
    /// Blocks of sizes 1–4 (every plugin's common sizes) take kernels of
    /// constant sizes, unrolled on stack arrays; larger ones a loop.
    fn congruence(&self, s: &[f64], out: &mut [f64], n: usize) {
        match self.lp {
            1 => self.rows_of::<1>(s, out, n),
            2 => self.rows_of::<2>(s, out, n),
            3 => self.rows_of::<3>(s, out, n),
            4 => self.rows_of::<4>(s, out, n),
            _ => self.any_size(s, out, n),
        }
    }

    #[inline(always)]
    fn rows_of<const LP: usize>(&self, s: &[f64], out: &mut [f64], n: usize) {
        match self.lq {
            1 => self.fixed::<LP, 1>(s, out, n),
            2 => self.fixed::<LP, 2>(s, out, n),
            3 => self.fixed::<LP, 3>(s, out, n),
            4 => self.fixed::<LP, 4>(s, out, n),
            _ => self.any_size(s, out, n),
        }
    }

    #[inline(always)]
    fn fixed<const LP: usize, const LQ: usize>(&self, s: &[f64], out: &mut [f64], n: usize) {
        let (rp, rq) = (self.rp, self.rq);
        let mut a = [[0.0; LQ]; LP];
        for (i, row) in a.iter_mut().enumerate() {
            row.copy_from_slice(&s[(rp + i) * n + rq..][..LQ]);
        }
        if let Some(g) = self.gp {
            let g = &g[..LP * LP];
            let w = a;
            for (i, row) in a.iter_mut().enumerate() {
                for (j, x) in row.iter_mut().enumerate() {
                    *x = (0..LP).map(|k| g[i * LP + k] * w[k][j]).sum();
                }
            }
        }
        if let Some(g) = self.gq {
            let g = &g[..LQ * LQ];
            for row in &mut a {
                let w = *row;
                for (j, x) in row.iter_mut().enumerate() {
                    *x = (0..LQ).map(|k| w[k] * g[j * LQ + k]).sum();
                }
            }
        }
        if rp == rq && LP == LQ {
            // A diagonal block: the entries below its diagonal, on both sides.
            for i in 0..LP {
                for j in 0..i {
                    a[j][i] = a[i][j];
                }
            }
        }
        for (i, row) in a.iter().enumerate() {
            out[(rp + i) * n + rq..][..LQ].copy_from_slice(row);
        }
        for j in 0..LQ {
            let col = &mut out[(rq + j) * n + rp..][..LP];
            for (i, x) in col.iter_mut().enumerate() {
                *x = a[i][j];
            }
        }
    }

    /// The same for blocks of any sizes, one row of Γ_p S_pq at a time.
    fn any_size(&self, s: &[f64], out: &mut [f64], n: usize) {
        let (rp, rq, lp, lq) = (self.rp, self.rq, self.lp, self.lq);
        let (mut stack, mut heap) = ([0.0; 16], Vec::new());
        let w = crate::numeric::scratch(&mut stack, &mut heap, lq);
        for i in 0..lp {
            match self.gp {
                None => w.copy_from_slice(&s[(rp + i) * n + rq..][..lq]),
                Some(g) => {
                    w.fill(0.0);
                    for (k, &gik) in g[i * lp..(i + 1) * lp].iter().enumerate() {
                        for (x, &y) in w.iter_mut().zip(&s[(rp + k) * n + rq..][..lq]) {
                            *x += gik * y;
                        }
                    }
                }
            }
            for j in 0..lq {
                let v = match self.gq {
                    None => w[j],
                    Some(g) => g[j * lq..(j + 1) * lq]
                        .iter()
                        .zip(w.iter())
                        .map(|(a, b)| a * b)
                        .sum(),
                };
                // On a diagonal block the later write, of the entry below
                // the diagonal, wins on both sides.
                out[(rp + i) * n + rq + j] = v;
                out[(rq + j) * n + rp + i] = v;
            }
        }
    }
}

/// Sets block `b` to the transport of `m` from `x` to `y`, or, on a flat
/// `m`, checks the points and keeps the identity.
#[inline(always)]
fn set_block(
    b: &mut Block,
    m: &dyn Manifold,
    x: &[f64],
    y: &[f64],
    g: &mut [f64],
) -> Result<(), ManifoldError> {
    if b.flat {
        return m.check(x).and_then(|()| m.check(y));
    }
    let g = &mut g[..b.len * b.len];
    m.transport_matrix_into(x, y, g)?;
    b.identity = is_identity(g, b.len);
    Ok(())
}

/// Whether the len×len block is exactly the identity.
fn is_identity(g: &[f64], len: usize) -> bool {
    g.chunks_exact(len.max(1)).enumerate().all(|(i, row)| {
        row.iter()
            .enumerate()
            .all(|(j, &v)| v == f64::from(u8::from(i == j)))
    })
}
