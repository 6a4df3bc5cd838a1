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
/// entries at `values[at..]`, or the identity.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Block {
    start: usize,
    len: usize,
    at: usize,
    identity: bool,
}

/// A parallel transport Γ (or a composition of transports) stored as its
/// diagonal blocks, one per part of a product (see the [module](self) docs).
///
/// ```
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
        let mut push = |start: usize, len: usize, blocks: &mut Vec<Block>| {
            blocks.push(Block {
                start,
                len,
                at,
                identity: true,
            });
            at += len * len;
        };
        match m.as_product() {
            Some(p) => {
                for i in 0..p.len() {
                    let r = p.tangent_range(i);
                    push(r.start, r.len(), &mut self.blocks);
                }
            }
            None => push(0, m.dim(), &mut self.blocks),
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
                        .enumerate()
                        .all(|(i, b)| p.tangent_range(i) == (b.start..b.start + b.len))
            }
            None => self.blocks.len() == 1,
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
                for (i, b) in self.blocks.iter_mut().enumerate() {
                    let r = p.point_range(i);
                    let part = &p.parts()[i];
                    let g = &mut self.values[b.at..b.at + b.len * b.len];
                    part.transport_matrix_into(&x[r.clone()], &y[r], g)
                        .map_err(|e| e.in_part(i, part.label()))?;
                    b.identity = is_identity(g, b.len);
                }
            }
            None => {
                let b = &mut self.blocks[0];
                let g = &mut self.values[..b.len * b.len];
                m.transport_matrix_into(x, y, g)?;
                b.identity = is_identity(g, b.len);
            }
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
                    for i in 0..n {
                        for j in 0..n {
                            out[i * n + j] = (0..n).map(|l| ga[i * n + l] * gb[l * n + j]).sum();
                        }
                    }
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
        // W = Γ S, one block of rows at a time; then W Γᵀ, one block of
        // columns at a time, in place row by row. Block sizes 1–4 (every
        // plugin's common sizes) get kernels with constant loop bounds.
        for b in &self.blocks {
            let rows = b.start * n..(b.start + b.len) * n;
            if b.identity {
                out[rows.clone()].copy_from_slice(&s[rows]);
                continue;
            }
            let g = &self.values[b.at..b.at + b.len * b.len];
            crate::with_small_size!(b.len, l => left_block(g, l, &s[rows.clone()], &mut out[rows], n));
        }
        let mut any = false;
        for b in self.blocks.iter().filter(|b| !b.identity) {
            any = true;
            let g = &self.values[b.at..b.at + b.len * b.len];
            crate::with_small_size!(b.len, l => right_block(g, l, b.start, out, n));
        }
        if any {
            for i in 0..n {
                for j in 0..i {
                    let v = 0.5 * (out[i * n + j] + out[j * n + i]);
                    out[i * n + j] = v;
                    out[j * n + i] = v;
                }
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

/// out = G S for the l×l block G and the l×n rows S of the block.
#[inline(always)]
fn left_block(g: &[f64], l: usize, s: &[f64], out: &mut [f64], n: usize) {
    let (g, s, out) = (&g[..l * l], &s[..l * n], &mut out[..l * n]);
    for (o, grow) in out.chunks_exact_mut(n).zip(g.chunks_exact(l)) {
        o.fill(0.0);
        for (&gik, sk) in grow.iter().zip(s.chunks_exact(n)) {
            for (x, &y) in o.iter_mut().zip(sk) {
                *x += gik * y;
            }
        }
    }
}

/// W[:, start..start + l] ← W[:, start..start + l] Gᵀ for the l×l block G of
/// the n×n matrix W.
#[inline(always)]
fn right_block(g: &[f64], l: usize, start: usize, w: &mut [f64], n: usize) {
    let g = &g[..l * l];
    let (mut stack, mut heap) = ([0.0; 16], Vec::new());
    let tmp = crate::numeric::scratch(&mut stack, &mut heap, l);
    for row in w.chunks_exact_mut(n) {
        let cols = &mut row[start..start + l];
        tmp.copy_from_slice(cols);
        for (c, grow) in cols.iter_mut().zip(g.chunks_exact(l)) {
            *c = grow.iter().zip(tmp.iter()).map(|(a, v)| a * v).sum();
        }
    }
}

/// Whether the len×len block is exactly the identity.
fn is_identity(g: &[f64], len: usize) -> bool {
    g.iter()
        .enumerate()
        .all(|(k, &v)| v == if k % (len + 1) == 0 { 1.0 } else { 0.0 })
}
