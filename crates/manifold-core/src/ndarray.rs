//! ndarray at the data boundary (feature `ndarray`): [`Batch`] and
//! [`BatchMut`] views of two-dimensional arrays without copying, so that data
//! held in ndarray (linfa's data sets, numpy arrays through the `numpy`
//! crate) reach the manifold batches, EM and GMR directly.
//!
//! A batch is N rows of `width` contiguous numbers, row i starting i·stride
//! numbers after row 0. An array maps onto one when its column stride is 1
//! (or it has at most one column) and its row stride is non-negative and its
//! elements between rows belong to it:
//!
//! | array | batch |
//! |---|---|
//! | standard (row-major, C) layout, N × W | N rows of width W, stride W |
//! | one row broadcast to N rows (row stride 0) | [`Batch::broadcast`] |
//! | at most one row | one row |
//!
//! A view with gaps between its rows (the columns 1..4 of a wider array, every
//! other row) cannot be borrowed as one slice safely: the gaps may belong to
//! another, mutable, view. Take the columns from the whole array instead —
//! `Batch::try_from(a.view())?.columns(1, 3)?` is such a strided batch without
//! a copy — or copy the view with `as_standard_layout()`. Column-major,
//! transposed and reversed views are refused the same way, with
//! [`ManifoldError::BatchLayout`] naming their strides.
//!
//! ```
//! use ndarray::{Array2, s};
//! use riepbd_manifold_core::{AsRows, Batch};
//!
//! let a = Array2::from_shape_fn((4, 7), |(i, j)| (10 * i + j) as f64);
//! let all = Batch::try_from(a.view())?;
//! assert_eq!((all.len(), all.width()), (4, 7));
//! // The columns 1..4 of every row, a strided batch of the same memory.
//! let part = all.columns(1, 3)?;
//! assert_eq!(part.row(2), &[21.0, 22.0, 23.0]);
//! // A gappy view is refused, with the way out in the message.
//! let err = Batch::try_from(a.slice(s![.., 1..4])).unwrap_err();
//! assert!(err.to_string().contains("as_standard_layout"));
//! // Arrays are data sets wherever a slice of rows is taken.
//! assert_eq!(a.as_rows(7)?.len(), 4);
//! # Ok::<(), riepbd_manifold_core::ManifoldError>(())
//! ```

use ndarray::{ArrayBase, ArrayView2, ArrayViewMut2, Data, Ix2};

use crate::{AsRows, Batch, BatchMut, ManifoldError};

fn layout_error(rows: usize, cols: usize, strides: &[isize]) -> ManifoldError {
    ManifoldError::BatchLayout {
        rows,
        cols,
        row_stride: strides[0],
        col_stride: strides[1],
    }
}

impl<'a> TryFrom<ArrayView2<'a, f64>> for Batch<'a> {
    type Error = ManifoldError;

    /// A batch over the array's rows, without copying; see the
    /// [module docs](crate::ndarray) for the layouts accepted.
    fn try_from(a: ArrayView2<'a, f64>) -> Result<Self, ManifoldError> {
        let (rows, cols) = a.dim();
        let strides = a.strides().to_vec();
        if cols == 0 {
            return Err(ManifoldError::BatchShape {
                len: rows,
                width: 0,
                stride: 0,
                buffer: 0,
            });
        }
        if rows > 1 && strides[0] == 0 && (cols == 1 || strides[1] == 1) {
            // One row broadcast: the row is contiguous.
            let first = a.index_axis_move(ndarray::Axis(0), 0);
            let row = first
                .to_slice()
                .ok_or_else(|| layout_error(rows, cols, &strides))?;
            return Batch::broadcast(row, rows);
        }
        if rows <= 1 {
            let row = match rows {
                0 => &[][..],
                _ => a
                    .index_axis_move(ndarray::Axis(0), 0)
                    .to_slice()
                    .ok_or_else(|| layout_error(rows, cols, &strides))?,
            };
            return Batch::with_stride(row, rows, cols, cols);
        }
        let data = a
            .to_slice()
            .ok_or_else(|| layout_error(rows, cols, &strides))?;
        Batch::new(data, cols)
    }
}

impl<'a> TryFrom<ArrayViewMut2<'a, f64>> for BatchMut<'a> {
    type Error = ManifoldError;

    /// A mutable batch over the rows of an array in standard (row-major)
    /// layout, without copying.
    fn try_from(a: ArrayViewMut2<'a, f64>) -> Result<Self, ManifoldError> {
        let (rows, cols) = a.dim();
        let strides = a.strides().to_vec();
        if rows <= 1 && cols > 0 {
            let row = match rows {
                0 => &mut [][..],
                _ => a
                    .index_axis_move(ndarray::Axis(0), 0)
                    .into_slice()
                    .ok_or_else(|| layout_error(rows, cols, &strides))?,
            };
            return BatchMut::new(row, cols);
        }
        let data = a
            .into_slice()
            .ok_or_else(|| layout_error(rows, cols, &strides))?;
        BatchMut::new(data, cols)
    }
}

impl<S: Data<Elem = f64>> AsRows for ArrayBase<S, Ix2> {
    fn as_rows(&self, width: usize) -> Result<Batch<'_>, ManifoldError> {
        let b = Batch::try_from(self.view())?;
        if b.width() == width {
            Ok(b)
        } else {
            Err(ManifoldError::RowWidth {
                expected: width,
                got: b.width(),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use ndarray::{Array2, s};

    use super::*;

    fn array() -> Array2<f64> {
        Array2::from_shape_fn((5, 4), |(i, j)| (10 * i + j) as f64)
    }

    #[test]
    fn standard_broadcast_and_single_rows_are_borrowed_in_place() {
        let a = array();
        let b = Batch::try_from(a.view()).unwrap();
        assert_eq!((b.len(), b.width(), b.stride()), (5, 4, 4));
        assert!(std::ptr::eq(b.row(0).as_ptr(), a.as_ptr()));
        assert_eq!(b.row(3), &[30.0, 31.0, 32.0, 33.0]);
        // One row broadcast to six rows: stride 0.
        let row = a.row(2);
        let wide = row.broadcast((6, 4)).unwrap();
        let b = Batch::try_from(wide).unwrap();
        assert_eq!((b.len(), b.stride()), (6, 0));
        assert_eq!(b.row(5), &[20.0, 21.0, 22.0, 23.0]);
        // One row of a wider array, and no rows.
        let one = Batch::try_from(a.slice(s![1..2, 1..3])).unwrap();
        assert_eq!((one.len(), one.row(0)), (1, &[11.0, 12.0][..]));
        assert_eq!(Batch::try_from(a.slice(s![0..0, ..])).unwrap().len(), 0);
        // A strided batch of some columns, from the whole array.
        let cols = Batch::try_from(a.view()).unwrap().columns(1, 2).unwrap();
        assert_eq!((cols.stride(), cols.row(4)), (4, &[41.0, 42.0][..]));
    }

    #[test]
    fn gappy_transposed_and_reversed_views_are_refused_with_their_strides() {
        let a = array();
        for (view, strides) in [
            (a.slice(s![.., 1..3]), (4, 1)),
            (a.slice(s![..;2, ..]), (8, 1)),
            (a.t(), (1, 4)),
            (a.slice(s![..;-1, ..]), (-4, 1)),
        ] {
            match Batch::try_from(view) {
                Err(ManifoldError::BatchLayout {
                    row_stride,
                    col_stride,
                    ..
                }) => assert_eq!((row_stride, col_stride), strides),
                other => panic!("{strides:?}: {other:?}"),
            }
        }
        let mut m = array();
        let err = BatchMut::try_from(m.slice_mut(s![.., ..2])).unwrap_err();
        assert!(err.to_string().contains("strides (4, 1)"), "{err}");
    }

    #[test]
    fn mutable_views_write_through_and_arrays_are_row_sources() {
        let mut m = Array2::<f64>::zeros((3, 2));
        {
            let mut b = BatchMut::try_from(m.view_mut()).unwrap();
            b.row_mut(1).copy_from_slice(&[7.0, 8.0]);
        }
        assert_eq!(m[[1, 1]], 8.0);
        let a = array();
        assert_eq!(a.as_rows(4).unwrap().row(1), &[10.0, 11.0, 12.0, 13.0]);
        assert!(matches!(
            a.as_rows(3),
            Err(ManifoldError::RowWidth {
                expected: 3,
                got: 4
            })
        ));
        assert!(a.slice(s![.., 1..]).as_rows(3).is_err());
    }
}
