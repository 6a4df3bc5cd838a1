#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use riepbd_manifold_core::{Arg, Batch, BatchMut, Kind, Manifold, ManifoldError};
use riepbd_manifold_core::{validate, with_const_dim};
use serde::{Deserialize, Serialize};

/// R^n with the standard inner product.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "EuclideanSpec")]
pub struct Euclidean {
    n: usize,
}

#[derive(Deserialize)]
struct EuclideanSpec {
    n: usize,
}

impl TryFrom<EuclideanSpec> for Euclidean {
    type Error = ManifoldError;
    fn try_from(s: EuclideanSpec) -> Result<Self, ManifoldError> {
        Euclidean::new(s.n)
    }
}

impl Euclidean {
    /// R^n for n ≥ 1.
    ///
    /// # Errors
    /// [`ManifoldError::InvalidParameter`] for n = 0.
    pub fn new(n: usize) -> Result<Self, ManifoldError> {
        Ok(Self {
            n: validate::dimension("euclidean", n)?,
        })
    }

    /// The dimension n.
    #[must_use]
    pub fn n(&self) -> usize {
        self.n
    }

    #[inline(always)]
    fn point(&self, arg: Arg, x: &[f64]) -> Result<(), ManifoldError> {
        validate::coordinates(self, arg, x)
    }

    /// out = b + sign·a (sign = ±1, so the result is exactly b ± a) in one pass.
    /// The result is finite exactly when both inputs are finite and nothing
    /// overflowed, so one test of the output validates everything; the cold path
    /// then says which.
    #[inline(always)]
    fn combine(
        &self,
        operation: &'static str,
        (arg_a, a): (Arg, &[f64]),
        (arg_b, b): (Arg, &[f64]),
        sign: f64,
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let n = self.n;
        validate::length(self, arg_a, n, a.len())?;
        validate::length(self, arg_b, n, b.len())?;
        validate::length(self, Arg::Output, n, out.len())?;
        let mut probe = 0.0;
        for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
            *o = y + sign * x;
            probe += *o * 0.0;
        }
        if probe.is_nan() {
            return Err(self.combine_error(operation, (arg_a, a), (arg_b, b)));
        }
        Ok(())
    }

    /// [`combine`](Self::combine) over batches whose shapes are checked: one
    /// tight loop over the rows, compiled for the row width when it is 1 to 8,
    /// with a running finiteness flag; only if the flag is raised are the rows
    /// re-run one by one to name the first bad one.
    fn combine_rows(
        &self,
        operation: &'static str,
        (arg_a, a): (Arg, &Batch<'_>),
        (arg_b, b): (Arg, &Batch<'_>),
        sign: f64,
        out: &mut BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        // Widths up to 8 (poses, R⁷ feature vectors) are compiled for their
        // constant size; `with_const_dim!` covers 1–4.
        let finite = match self.n {
            5 => combine_rows_of_width(5, a, b, sign, out),
            6 => combine_rows_of_width(6, a, b, sign, out),
            7 => combine_rows_of_width(7, a, b, sign, out),
            8 => combine_rows_of_width(8, a, b, sign, out),
            n => with_const_dim!(n, [1 2 3 4], k => combine_rows_of_width(k, a, b, sign, out)),
        };
        if !finite {
            let mut scratch = vec![0.0; self.n];
            for (i, (xa, xb)) in a.rows().zip(b.rows()).enumerate() {
                self.combine(operation, (arg_a, xa), (arg_b, xb), sign, &mut scratch)
                    .map_err(|e| e.in_batch(i))?;
            }
        }
        Ok(())
    }

    #[cold]
    #[inline(never)]
    fn combine_error(
        &self,
        operation: &'static str,
        (arg_a, a): (Arg, &[f64]),
        (arg_b, b): (Arg, &[f64]),
    ) -> ManifoldError {
        match validate::finite(arg_a, a).and_then(|()| validate::finite(arg_b, b)) {
            Err(e) => e,
            Ok(()) => ManifoldError::Overflow {
                manifold: self.label(),
                operation,
            },
        }
    }
}

/// out = b + sign·a row by row for rows of `k` numbers; false if some result
/// is not finite. The finiteness flag is an integer `or`, not a floating-point
/// sum, so it adds no latency chain across the rows; inlined into
/// [`with_const_dim!`] the inner loop is unrolled for constant `k`.
#[inline(always)]
fn combine_rows_of_width(
    k: usize,
    a: &Batch<'_>,
    b: &Batch<'_>,
    sign: f64,
    out: &mut BatchMut<'_>,
) -> bool {
    #[inline(always)]
    fn row(k: usize, xa: &[f64], xb: &[f64], sign: f64, o: &mut [f64], bad: &mut bool) {
        let (xa, xb, o) = (&xa[..k], &xb[..k], &mut o[..k]);
        for j in 0..k {
            let r = xb[j] + sign * xa[j];
            o[j] = r;
            *bad |= !r.is_finite();
        }
    }
    let mut bad = false;
    if let (Some(ca), Some(cb)) = (a.row_chunks(), b.row_chunks()) {
        // One indexed loop over the three buffers.
        for ((xa, xb), o) in ca.zip(cb).zip(out.row_chunks_mut()) {
            row(k, xa, xb, sign, o, &mut bad);
        }
    } else if let (0, false, Some(cb)) = (a.stride(), a.is_empty(), b.row_chunks()) {
        // A broadcast first operand (the base of a Log against many points).
        let xa = a.row(0);
        for (xb, o) in cb.zip(out.row_chunks_mut()) {
            row(k, xa, xb, sign, o, &mut bad);
        }
    } else {
        for ((xa, xb), o) in a.rows().zip(b.rows()).zip(out.rows_mut()) {
            row(k, xa, xb, sign, o, &mut bad);
        }
    }
    !bad
}

/// Rⁿ for the spec token `Rn`.
fn spec_euclidean(n: usize) -> Result<riepbd_manifold_core::SharedManifold, ManifoldError> {
    Ok(std::sync::Arc::new(Euclidean::new(n)?))
}
riepbd_manifold_core::register_spec_token!(riepbd_manifold_core::spec::SpecToken::sized(
    "R",
    "Euclidean space R^n (n numbers)",
    spec_euclidean
));

#[typetag::serde(name = "euclidean")]
impl Manifold for Euclidean {
    fn dim(&self) -> usize {
        self.n
    }

    fn ambient_dim(&self) -> usize {
        self.n
    }

    fn label(&self) -> String {
        format!("R^{}", self.n)
    }

    fn origin(&self) -> Vec<f64> {
        vec![0.0; self.n]
    }

    fn kind(&self) -> Option<Kind> {
        Some(Kind::Euclidean(self.n))
    }

    fn injectivity_radius(&self) -> f64 {
        f64::INFINITY
    }

    /// Every finite vector of length n is a point.
    fn check(&self, x: &[f64]) -> Result<(), ManifoldError> {
        self.point(Arg::Point, x)
    }

    /// The identity on valid points.
    fn project(&self, x: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.point(Arg::Point, x)?;
        validate::length(self, Arg::Output, self.n, out.len())?;
        out.copy_from_slice(x);
        Ok(())
    }

    /// x + v.
    fn exp_into(&self, x: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.combine("exp", (Arg::Tangent, v), (Arg::Base, x), 1.0, out)
    }

    /// y − x.
    fn log_into(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.combine("log", (Arg::Base, x), (Arg::Target, y), -1.0, out)
    }

    /// The identity: R^n is flat.
    fn transport_into(
        &self,
        x: &[f64],
        y: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        self.point(Arg::Base, x)?;
        self.point(Arg::Target, y)?;
        validate::tangent(self, v)?;
        validate::length(self, Arg::Output, self.n, out.len())?;
        out.copy_from_slice(v);
        Ok(())
    }

    fn transport_matrix_into(
        &self,
        x: &[f64],
        y: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        self.point(Arg::Base, x)?;
        self.point(Arg::Target, y)?;
        validate::length(self, Arg::Output, self.n * self.n, out.len())?;
        out.fill(0.0);
        for i in 0..self.n {
            out[i * self.n + i] = 1.0;
        }
        Ok(())
    }

    fn is_flat(&self) -> bool {
        true
    }

    fn dist(&self, x: &[f64], y: &[f64]) -> Result<f64, ManifoldError> {
        self.point(Arg::Base, x)?;
        self.point(Arg::Target, y)?;
        Ok(x.iter()
            .zip(y)
            .map(|(a, b)| (b - a) * (b - a))
            .sum::<f64>()
            .sqrt())
    }

    /// y − x row by row in one tight loop.
    fn log_batch(
        &self,
        x: Batch<'_>,
        y: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, None, Some(&y), &out, self.n)?;
        self.combine_rows("log", (Arg::Base, &x), (Arg::Target, &y), -1.0, &mut out)
    }

    /// x + v row by row in one tight loop.
    fn exp_batch(
        &self,
        x: Batch<'_>,
        v: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, Some(&v), None, &out, self.n)?;
        self.combine_rows("exp", (Arg::Tangent, &v), (Arg::Base, &x), 1.0, &mut out)
    }

    /// Independent standard normal coordinates.
    fn random_point(&self, rng: &mut dyn Rng, out: &mut [f64]) -> Result<(), ManifoldError> {
        validate::length(self, Arg::Output, self.n, out.len())?;
        for o in out.iter_mut() {
            *o = rng.sample(StandardNormal);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use riepbd_manifold_core::ManifoldExt;

    #[test]
    fn zero_dimension_is_refused() {
        assert!(matches!(
            Euclidean::new(0),
            Err(ManifoldError::InvalidParameter { name: "n", .. })
        ));
        let json = r#"{"manifold":"euclidean","n":0}"#;
        assert!(serde_json::from_str::<Euclidean>(json).is_err());
    }

    #[test]
    fn exp_overflow_is_an_error() {
        let r2 = Euclidean::new(2).unwrap();
        let r = r2.exp(&[f64::MAX, 0.0], &[f64::MAX, 0.0]);
        assert!(matches!(
            r,
            Err(ManifoldError::Overflow {
                operation: "exp",
                ..
            })
        ));
    }

    #[test]
    fn batches_of_every_width_equal_the_points_and_name_bad_rows() {
        for n in 1..=6 {
            let m = Euclidean::new(n).unwrap();
            let rows = 37;
            let xs: Vec<f64> = (0..rows * n).map(|i| (i as f64 * 0.37).sin()).collect();
            let vs: Vec<f64> = (0..rows * n).map(|i| (i as f64 * 0.91).cos()).collect();
            let mut out = vec![0.0; rows * n];
            m.exp_batch(
                Batch::new(&xs, n).unwrap(),
                Batch::new(&vs, n).unwrap(),
                BatchMut::new(&mut out, n).unwrap(),
            )
            .unwrap();
            for i in 0..rows {
                let r = i * n..(i + 1) * n;
                assert_eq!(out[r.clone()], m.exp(&xs[r.clone()], &vs[r]).unwrap()[..]);
            }
            // An overflow in row 30 and a NaN in row 12 are named by their rows.
            let mut big = xs.clone();
            big[30 * n + n - 1] = f64::MAX;
            let mut bigv = vs.clone();
            bigv[30 * n + n - 1] = f64::MAX;
            let err = m
                .exp_batch(
                    Batch::new(&big, n).unwrap(),
                    Batch::new(&bigv, n).unwrap(),
                    BatchMut::new(&mut out, n).unwrap(),
                )
                .unwrap_err();
            assert!(
                matches!(&err, ManifoldError::InBatch { index: 30, source } if matches!(**source, ManifoldError::Overflow { .. })),
                "{err:?}"
            );
            big[12 * n] = f64::NAN;
            let err = m
                .log_batch(
                    Batch::new(&big, n).unwrap(),
                    Batch::new(&xs, n).unwrap(),
                    BatchMut::new(&mut out, n).unwrap(),
                )
                .unwrap_err();
            assert!(
                matches!(&err, ManifoldError::InBatch { index: 12, source } if matches!(**source, ManifoldError::NonFinite { .. })),
                "{err:?}"
            );
        }
    }

    #[test]
    fn closed_forms() {
        let r3 = Euclidean::new(3).unwrap();
        let (x, y) = ([1.0, -2.0, 0.5], [4.0, 2.0, 0.5]);
        assert_eq!(r3.dist(&x, &y).unwrap(), 5.0);
        assert_eq!(r3.exp(&x, &[3.0, 4.0, 0.0]).unwrap(), y);
        assert_eq!(
            r3.transport(&x, &y, &[1.0, 2.0, 3.0]).unwrap(),
            [1.0, 2.0, 3.0]
        );
        assert_eq!(
            r3.transport_matrix(&x, &y).unwrap(),
            [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        );
    }
}
