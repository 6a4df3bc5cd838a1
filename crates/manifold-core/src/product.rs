//! Cartesian products M₁ × … × M_P of manifolds (thesis §2.2.1, "Cartesian product").
//!
//! A product's point is the concatenation of its parts' points and its tangent
//! vector the concatenation of their tangent vectors, so Exp, Log, transport and
//! the distance act part by part:
//!
//! Log_(a, b)(a', b') = (Log_a a', Log_b b'),  dist² = Σ_p dist_p²,
//! and the transport matrix is block diagonal.
//!
//! Products flatten: a part that is itself a product contributes its parts, so
//! R¹ × (R³ × Quat) × (R³ × Quat) has the five parts R¹, R³, Quat, R³, Quat and
//! parts are always numbered in this flat order. Batched calls hand each part one
//! batched call on its columns per block of [`BLOCK_ROWS`] rows, so a batch
//! costs a few virtual calls per part, never one per point.

use std::ops::Range;
use std::sync::Arc;

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::{Arg, Batch, BatchMut, Manifold, ManifoldError, validate};

/// Rows per block of a product's batched calls. Each part runs over one block
/// while its rows are still in cache, instead of streaming the whole batch from
/// memory once per part: with rows of up to ~64 numbers, the three views of a
/// block stay within a few hundred kilobytes of L2.
pub const BLOCK_ROWS: usize = 256;

/// (start, len) of the blocks of `rows` rows.
fn blocks(rows: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..rows)
        .step_by(BLOCK_ROWS)
        .map(move |start| (start, BLOCK_ROWS.min(rows - start)))
}

/// A shared, type-erased manifold: how products and models hold their spaces.
pub type SharedManifold = Arc<dyn Manifold>;

/// The product manifold M₁ × … × M_P (wire name `product`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "ProductSpec", into = "ProductSpec")]
pub struct Product {
    parts: Vec<SharedManifold>,
    /// `point_offsets[p] .. point_offsets[p + 1]` are part p's point coordinates.
    point_offsets: Vec<usize>,
    /// `tangent_offsets[p] .. tangent_offsets[p + 1]` are part p's tangent coordinates.
    tangent_offsets: Vec<usize>,
}

/// The serialised form: only the parts; offsets are derived on load.
#[derive(Serialize, Deserialize)]
struct ProductSpec {
    parts: Vec<SharedManifold>,
}

impl TryFrom<ProductSpec> for Product {
    type Error = ManifoldError;
    fn try_from(spec: ProductSpec) -> Result<Self, ManifoldError> {
        Product::new(spec.parts)
    }
}

impl From<Product> for ProductSpec {
    fn from(p: Product) -> Self {
        ProductSpec { parts: p.parts }
    }
}

impl Product {
    /// The product of `parts`, flattening parts that are products themselves.
    ///
    /// # Errors
    /// [`ManifoldError::InvalidParameter`] if there are no parts.
    pub fn new(parts: Vec<SharedManifold>) -> Result<Self, ManifoldError> {
        let mut flat = Vec::with_capacity(parts.len());
        for part in parts {
            match part.as_product() {
                Some(inner) => flat.extend(inner.parts.iter().cloned()),
                None => flat.push(part),
            }
        }
        if flat.is_empty() {
            return Err(ManifoldError::InvalidParameter {
                manifold: "product",
                name: "parts",
                value: "[]".into(),
                reason: "a product needs at least one part",
            });
        }
        let mut point_offsets = vec![0];
        let mut tangent_offsets = vec![0];
        for part in &flat {
            point_offsets.push(point_offsets.last().copied().unwrap_or(0) + part.ambient_dim());
            tangent_offsets.push(tangent_offsets.last().copied().unwrap_or(0) + part.dim());
        }
        Ok(Self {
            parts: flat,
            point_offsets,
            tangent_offsets,
        })
    }

    /// `m` seen as a product: itself if it is one, else the product of one part.
    #[must_use]
    pub fn wrap(m: SharedManifold) -> Self {
        match m.as_product() {
            Some(p) => p.clone(),
            None => Self {
                point_offsets: vec![0, m.ambient_dim()],
                tangent_offsets: vec![0, m.dim()],
                parts: vec![m],
            },
        }
    }

    /// The parts, in flat order.
    #[must_use]
    pub fn parts(&self) -> &[SharedManifold] {
        &self.parts
    }

    /// Number of parts.
    #[must_use]
    pub fn len(&self) -> usize {
        self.parts.len()
    }

    /// Always false: a product has at least one part.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.parts.is_empty()
    }

    /// Part `p`, if it exists.
    #[must_use]
    pub fn part(&self, p: usize) -> Option<&SharedManifold> {
        self.parts.get(p)
    }

    /// The point coordinates of part `p` within a product point.
    ///
    /// # Panics
    /// If `p >= self.len()`.
    #[must_use]
    pub fn point_range(&self, p: usize) -> Range<usize> {
        self.point_offsets[p]..self.point_offsets[p + 1]
    }

    /// The tangent coordinates of part `p` within a product tangent vector.
    ///
    /// # Panics
    /// If `p >= self.len()`.
    #[must_use]
    pub fn tangent_range(&self, p: usize) -> Range<usize> {
        self.tangent_offsets[p]..self.tangent_offsets[p + 1]
    }

    /// The sub-manifold made of `parts` (in the given order), with the index
    /// maps that gather its coordinates out of joint points and tangents. One
    /// part selects that part itself; several select their product.
    ///
    /// # Errors
    /// [`ManifoldError::InvalidSelection`] for an empty list, an index out of
    /// range or a repeated index.
    pub fn select(&self, parts: &[usize]) -> Result<Selection, ManifoldError> {
        let invalid = |reason| ManifoldError::InvalidSelection {
            parts: parts.to_vec(),
            count: self.len(),
            reason,
        };
        if parts.is_empty() {
            return Err(invalid("select at least one part"));
        }
        let mut seen = vec![false; self.len()];
        for &p in parts {
            match seen.get_mut(p) {
                None => return Err(invalid("a part index is out of range")),
                Some(true) => return Err(invalid("a part is listed twice")),
                Some(s) => *s = true,
            }
        }
        let manifold = if let [p] = parts {
            self.parts[*p].clone()
        } else {
            Arc::new(Product::new(
                parts.iter().map(|&p| self.parts[p].clone()).collect(),
            )?) as SharedManifold
        };
        Ok(Selection {
            parts: parts.to_vec(),
            point_indices: parts.iter().flat_map(|&p| self.point_range(p)).collect(),
            tangent_indices: parts.iter().flat_map(|&p| self.tangent_range(p)).collect(),
            joint_ambient_dim: self.ambient_dim(),
            joint_dim: self.dim(),
            manifold,
        })
    }

    /// Splits the product into an input and an output selection, e.g. time and
    /// pose for regression (thesis §2.5.4, eq. 2.50).
    ///
    /// # Errors
    /// As [`select`](Self::select), and [`ManifoldError::InvalidSelection`] if a
    /// part is both input and output.
    pub fn split(
        &self,
        input: &[usize],
        output: &[usize],
    ) -> Result<(Selection, Selection), ManifoldError> {
        if let Some(&p) = input.iter().find(|p| output.contains(p)) {
            return Err(ManifoldError::InvalidSelection {
                parts: vec![p],
                count: self.len(),
                reason: "a part cannot be both input and output",
            });
        }
        Ok((self.select(input)?, self.select(output)?))
    }

    /// The parts not in `parts`, in order: the output of a conditioning on `parts`.
    #[must_use]
    pub fn complement(&self, parts: &[usize]) -> Vec<usize> {
        (0..self.len()).filter(|p| !parts.contains(p)).collect()
    }

    fn wrap_err(&self, p: usize) -> impl Fn(ManifoldError) -> ManifoldError + '_ {
        move |e| e.in_part(p, self.parts[p].label())
    }

    fn check_lengths(
        &self,
        points: &[(Arg, &[f64])],
        tangents: &[(Arg, &[f64])],
    ) -> Result<(), ManifoldError> {
        for (arg, x) in points {
            validate::length(self, *arg, self.ambient_dim(), x.len())?;
        }
        for (arg, v) in tangents {
            validate::length(self, *arg, self.dim(), v.len())?;
        }
        Ok(())
    }
}

/// Some parts of a [`Product`] as a manifold of their own, with the positions of
/// their coordinates inside joint points and tangent vectors.
///
/// This is how conditioning, marginals and regression pick their blocks: the
/// covariance block of the selection is `Σ[tangent_indices, tangent_indices]`.
#[derive(Debug, Clone)]
pub struct Selection {
    parts: Vec<usize>,
    manifold: SharedManifold,
    point_indices: Vec<usize>,
    tangent_indices: Vec<usize>,
    joint_ambient_dim: usize,
    joint_dim: usize,
}

impl Selection {
    /// The selected part indices of the joint product.
    #[must_use]
    pub fn parts(&self) -> &[usize] {
        &self.parts
    }

    /// The selected sub-manifold.
    #[must_use]
    pub fn manifold(&self) -> &SharedManifold {
        &self.manifold
    }

    /// Positions of the selection's point coordinates in a joint point.
    #[must_use]
    pub fn point_indices(&self) -> &[usize] {
        &self.point_indices
    }

    /// Positions of the selection's tangent coordinates in a joint tangent vector.
    #[must_use]
    pub fn tangent_indices(&self) -> &[usize] {
        &self.tangent_indices
    }

    /// Copies the selected coordinates of the joint point `joint` into `out`.
    ///
    /// # Errors
    /// [`ManifoldError::WrongLength`] for wrongly sized slices.
    pub fn gather_point(&self, joint: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        gather(
            &*self.manifold,
            &self.point_indices,
            self.joint_ambient_dim,
            joint,
            out,
        )
    }

    /// Copies the selected coordinates of the joint tangent `joint` into `out`.
    ///
    /// # Errors
    /// [`ManifoldError::WrongLength`] for wrongly sized slices.
    pub fn gather_tangent(&self, joint: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        gather(
            &*self.manifold,
            &self.tangent_indices,
            self.joint_dim,
            joint,
            out,
        )
    }

    /// Writes the selection's point `part` into its coordinates of `joint`.
    ///
    /// # Errors
    /// [`ManifoldError::WrongLength`] for wrongly sized slices.
    pub fn scatter_point(&self, part: &[f64], joint: &mut [f64]) -> Result<(), ManifoldError> {
        scatter(
            &*self.manifold,
            &self.point_indices,
            self.joint_ambient_dim,
            part,
            joint,
        )
    }

    /// Writes the selection's tangent `part` into its coordinates of `joint`.
    ///
    /// # Errors
    /// [`ManifoldError::WrongLength`] for wrongly sized slices.
    pub fn scatter_tangent(&self, part: &[f64], joint: &mut [f64]) -> Result<(), ManifoldError> {
        scatter(
            &*self.manifold,
            &self.tangent_indices,
            self.joint_dim,
            part,
            joint,
        )
    }
}

fn gather(
    m: &dyn Manifold,
    indices: &[usize],
    joint_len: usize,
    joint: &[f64],
    out: &mut [f64],
) -> Result<(), ManifoldError> {
    validate::length(m, Arg::Point, joint_len, joint.len())?;
    validate::length(m, Arg::Output, indices.len(), out.len())?;
    for (o, &i) in out.iter_mut().zip(indices) {
        *o = joint[i];
    }
    Ok(())
}

fn scatter(
    m: &dyn Manifold,
    indices: &[usize],
    joint_len: usize,
    part: &[f64],
    joint: &mut [f64],
) -> Result<(), ManifoldError> {
    validate::length(m, Arg::Point, indices.len(), part.len())?;
    validate::length(m, Arg::Output, joint_len, joint.len())?;
    for (&v, &i) in part.iter().zip(indices) {
        joint[i] = v;
    }
    Ok(())
}

#[typetag::serde(name = "product")]
impl Manifold for Product {
    fn dim(&self) -> usize {
        self.tangent_offsets.last().copied().unwrap_or(0)
    }

    fn ambient_dim(&self) -> usize {
        self.point_offsets.last().copied().unwrap_or(0)
    }

    fn label(&self) -> String {
        self.parts
            .iter()
            .map(|p| p.label())
            .collect::<Vec<_>>()
            .join(" × ")
    }

    fn origin(&self) -> Vec<f64> {
        self.parts.iter().flat_map(|p| p.origin()).collect()
    }

    fn injectivity_radius(&self) -> f64 {
        self.parts
            .iter()
            .map(|p| p.injectivity_radius())
            .fold(f64::INFINITY, f64::min)
    }

    fn check(&self, x: &[f64]) -> Result<(), ManifoldError> {
        self.check_lengths(&[(Arg::Point, x)], &[])?;
        for (p, part) in self.parts.iter().enumerate() {
            part.check(&x[self.point_range(p)])
                .map_err(self.wrap_err(p))?;
        }
        Ok(())
    }

    fn project(&self, x: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.check_lengths(&[(Arg::Point, x), (Arg::Output, out)], &[])?;
        for (p, part) in self.parts.iter().enumerate() {
            let r = self.point_range(p);
            part.project(&x[r.clone()], &mut out[r])
                .map_err(self.wrap_err(p))?;
        }
        Ok(())
    }

    fn exp_into(&self, x: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.check_lengths(&[(Arg::Base, x), (Arg::Output, out)], &[(Arg::Tangent, v)])?;
        for (p, part) in self.parts.iter().enumerate() {
            let (r, t) = (self.point_range(p), self.tangent_range(p));
            part.exp_into(&x[r.clone()], &v[t], &mut out[r])
                .map_err(self.wrap_err(p))?;
        }
        Ok(())
    }

    fn log_into(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.check_lengths(&[(Arg::Base, x), (Arg::Target, y)], &[(Arg::Output, out)])?;
        for (p, part) in self.parts.iter().enumerate() {
            let (r, t) = (self.point_range(p), self.tangent_range(p));
            part.log_into(&x[r.clone()], &y[r], &mut out[t])
                .map_err(self.wrap_err(p))?;
        }
        Ok(())
    }

    fn transport_into(
        &self,
        x: &[f64],
        y: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        self.check_lengths(
            &[(Arg::Base, x), (Arg::Target, y)],
            &[(Arg::Tangent, v), (Arg::Output, out)],
        )?;
        for (p, part) in self.parts.iter().enumerate() {
            let (r, t) = (self.point_range(p), self.tangent_range(p));
            part.transport_into(&x[r.clone()], &y[r], &v[t.clone()], &mut out[t])
                .map_err(self.wrap_err(p))?;
        }
        Ok(())
    }

    /// Block diagonal: each part's transport matrix on its tangent block.
    fn transport_matrix_into(
        &self,
        x: &[f64],
        y: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let d = self.dim();
        self.check_lengths(&[(Arg::Base, x), (Arg::Target, y)], &[])?;
        validate::length(self, Arg::Output, d * d, out.len())?;
        out.fill(0.0);
        // Parts up to 8-dimensional (every plugin's common sizes) use a stack
        // block; larger ones a heap buffer.
        let mut stack = [0.0; 64];
        let mut heap = Vec::new();
        for (p, part) in self.parts.iter().enumerate() {
            let (r, t) = (self.point_range(p), self.tangent_range(p));
            let dp = t.len();
            let block = crate::numeric::scratch(&mut stack, &mut heap, dp * dp);
            part.transport_matrix_into(&x[r.clone()], &y[r], block)
                .map_err(self.wrap_err(p))?;
            for i in 0..dp {
                let row = (t.start + i) * d + t.start;
                out[row..row + dp].copy_from_slice(&block[i * dp..(i + 1) * dp]);
            }
        }
        Ok(())
    }

    /// dist² = Σ_p dist_p².
    fn dist(&self, x: &[f64], y: &[f64]) -> Result<f64, ManifoldError> {
        self.check_lengths(&[(Arg::Base, x), (Arg::Target, y)], &[])?;
        let mut sq = 0.0;
        for (p, part) in self.parts.iter().enumerate() {
            let r = self.point_range(p);
            let d = part.dist(&x[r.clone()], &y[r]).map_err(self.wrap_err(p))?;
            sq += d * d;
        }
        Ok(sq.sqrt())
    }

    /// Each part draws its own random point.
    fn random_point(&self, rng: &mut dyn Rng, out: &mut [f64]) -> Result<(), ManifoldError> {
        self.check_lengths(&[(Arg::Output, out)], &[])?;
        for (p, part) in self.parts.iter().enumerate() {
            part.random_point(rng, &mut out[self.point_range(p)])
                .map_err(self.wrap_err(p))?;
        }
        Ok(())
    }

    /// Block by block (see [`BLOCK_ROWS`]), one batched call per part.
    fn exp_batch(
        &self,
        x: Batch<'_>,
        v: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, Some(&v), None, &out, self.ambient_dim())?;
        for (start, len) in blocks(x.len()) {
            let (xb, vb) = (x.rows_range(start, len)?, v.rows_range(start, len)?);
            let mut ob = out.rows_range_mut(start, len)?;
            for (p, part) in self.parts.iter().enumerate() {
                let (r, t) = (self.point_range(p), self.tangent_range(p));
                part.exp_batch(
                    xb.columns(r.start, r.len())?,
                    vb.columns(t.start, t.len())?,
                    ob.columns_mut(r.start, r.len())?,
                )
                .map_err(|e| self.wrap_err(p)(e.offset_row(start)))?;
            }
        }
        Ok(())
    }

    /// Block by block (see [`BLOCK_ROWS`]), one batched call per part.
    fn log_batch(
        &self,
        x: Batch<'_>,
        y: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, None, Some(&y), &out, self.dim())?;
        for (start, len) in blocks(x.len()) {
            let (xb, yb) = (x.rows_range(start, len)?, y.rows_range(start, len)?);
            let mut ob = out.rows_range_mut(start, len)?;
            for (p, part) in self.parts.iter().enumerate() {
                let (r, t) = (self.point_range(p), self.tangent_range(p));
                part.log_batch(
                    xb.columns(r.start, r.len())?,
                    yb.columns(r.start, r.len())?,
                    ob.columns_mut(t.start, t.len())?,
                )
                .map_err(|e| self.wrap_err(p)(e.offset_row(start)))?;
            }
        }
        Ok(())
    }

    /// Block by block (see [`BLOCK_ROWS`]), one batched call per part.
    fn transport_batch(
        &self,
        x: Batch<'_>,
        y: Batch<'_>,
        v: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, Some(&v), Some(&y), &out, self.dim())?;
        for (start, len) in blocks(x.len()) {
            let (xb, yb) = (x.rows_range(start, len)?, y.rows_range(start, len)?);
            let vb = v.rows_range(start, len)?;
            let mut ob = out.rows_range_mut(start, len)?;
            for (p, part) in self.parts.iter().enumerate() {
                let (r, t) = (self.point_range(p), self.tangent_range(p));
                part.transport_batch(
                    xb.columns(r.start, r.len())?,
                    yb.columns(r.start, r.len())?,
                    vb.columns(t.start, t.len())?,
                    ob.columns_mut(t.start, t.len())?,
                )
                .map_err(|e| self.wrap_err(p)(e.offset_row(start)))?;
            }
        }
        Ok(())
    }

    /// Flat when every part is.
    fn is_flat(&self) -> bool {
        self.parts.iter().all(|p| p.is_flat())
    }

    fn as_product(&self) -> Option<&Product> {
        Some(self)
    }
}
