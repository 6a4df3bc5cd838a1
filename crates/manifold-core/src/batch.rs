//! Strided views over N points or N tangent vectors for the batched operations.
//!
//! A batch is N rows of `width` numbers; row `i` starts at `i · stride` in the
//! buffer and is contiguous. Three layouts fall out of the one type:
//!
//! - a contiguous N × width array (`stride = width`), the usual dataset layout;
//! - the columns of one product part inside such an array
//!   ([`Batch::columns`]), which is how [`Product`](crate::Product) hands each
//!   part one batched call;
//! - one point repeated N times (`stride = 0`, [`Batch::broadcast`]), e.g. the
//!   mean of a Gaussian against N data points.
//!
//! The shape is checked once when the view is built; the row accessors then
//! cannot go out of bounds.

use crate::ManifoldError;

fn check_shape(
    buffer: usize,
    len: usize,
    width: usize,
    stride: usize,
) -> Result<(), ManifoldError> {
    let fits = width > 0
        && (len == 0
            || (len - 1)
                .checked_mul(stride)
                .and_then(|s| s.checked_add(width))
                .is_some_and(|end| end <= buffer));
    if fits {
        Ok(())
    } else {
        Err(ManifoldError::BatchShape {
            len,
            width,
            stride,
            buffer,
        })
    }
}

fn contiguous_len(buffer: usize, width: usize) -> Result<usize, ManifoldError> {
    if width == 0 || !buffer.is_multiple_of(width) {
        return Err(ManifoldError::BatchShape {
            len: buffer.checked_div(width).unwrap_or(0),
            width,
            stride: width,
            buffer,
        });
    }
    Ok(buffer / width)
}

/// Where the column view `offset .. offset + width` of a batch starts in its
/// buffer (0 for an empty batch, whose buffer may be empty).
fn column_start(
    len: usize,
    row_width: usize,
    stride: usize,
    offset: usize,
    width: usize,
) -> Result<usize, ManifoldError> {
    if width == 0 || offset + width > row_width {
        return Err(ManifoldError::BatchShape {
            len,
            width,
            stride,
            buffer: row_width.saturating_sub(offset),
        });
    }
    Ok(if len == 0 { 0 } else { offset })
}

/// Where the row view `start .. start + len` of a batch starts in its buffer.
fn row_range_start(
    rows: usize,
    width: usize,
    stride: usize,
    start: usize,
    len: usize,
) -> Result<usize, ManifoldError> {
    if start.checked_add(len).is_none_or(|end| end > rows) {
        return Err(ManifoldError::BatchShape {
            len,
            width,
            stride,
            buffer: rows.saturating_sub(start),
        });
    }
    Ok(if len == 0 { 0 } else { start * stride })
}

/// Runs `f` on row i of `a`, `b` and `out` for every row, wrapping the first
/// error in [`ManifoldError::InBatch`] with its index: the loop of every
/// two-argument batched operation. The batches must have equally many rows
/// (as [`validate::batch_shapes`](crate::validate::batch_shapes) checks).
///
/// # Errors
/// The first error of `f`.
#[inline]
pub fn for_each_row<F>(
    a: &Batch<'_>,
    b: &Batch<'_>,
    out: &mut BatchMut<'_>,
    mut f: F,
) -> Result<(), ManifoldError>
where
    F: FnMut(&[f64], &[f64], &mut [f64]) -> Result<(), ManifoldError>,
{
    let (mut ra, mut rb, mut ro) = (a.rows(), b.rows(), out.rows_mut());
    for i in 0..a.len() {
        let (Some(xa), Some(xb), Some(o)) = (ra.next(), rb.next(), ro.next()) else {
            break;
        };
        f(xa, xb, o).map_err(|e| e.in_batch(i))?;
    }
    Ok(())
}

/// [`for_each_row`] for three-argument operations (transport).
///
/// # Errors
/// The first error of `f`.
#[inline]
pub fn for_each_row3<F>(
    a: &Batch<'_>,
    b: &Batch<'_>,
    c: &Batch<'_>,
    out: &mut BatchMut<'_>,
    mut f: F,
) -> Result<(), ManifoldError>
where
    F: FnMut(&[f64], &[f64], &[f64], &mut [f64]) -> Result<(), ManifoldError>,
{
    let (mut ra, mut rb, mut rc, mut ro) = (a.rows(), b.rows(), c.rows(), out.rows_mut());
    for i in 0..a.len() {
        let (Some(xa), Some(xb), Some(xc), Some(o)) = (ra.next(), rb.next(), rc.next(), ro.next())
        else {
            break;
        };
        f(xa, xb, xc, o).map_err(|e| e.in_batch(i))?;
    }
    Ok(())
}

/// A read-only batch of N rows (points or tangent vectors).
#[derive(Debug, Clone, Copy)]
pub struct Batch<'a> {
    data: &'a [f64],
    len: usize,
    width: usize,
    stride: usize,
}

impl<'a> Batch<'a> {
    /// Contiguous rows of `width` numbers; `data.len()` must be a multiple of `width`.
    ///
    /// # Errors
    /// [`ManifoldError::BatchShape`] if `width` is 0 or does not divide the length.
    pub fn new(data: &'a [f64], width: usize) -> Result<Self, ManifoldError> {
        let len = contiguous_len(data.len(), width)?;
        Ok(Self {
            data,
            len,
            width,
            stride: width,
        })
    }

    /// Rows of `width` numbers starting every `stride` numbers.
    ///
    /// # Errors
    /// [`ManifoldError::BatchShape`] if the rows do not fit in `data`.
    pub fn with_stride(
        data: &'a [f64],
        len: usize,
        width: usize,
        stride: usize,
    ) -> Result<Self, ManifoldError> {
        check_shape(data.len(), len, width, stride)?;
        Ok(Self {
            data,
            len,
            width,
            stride,
        })
    }

    /// The single row `row` repeated `len` times (stride 0).
    ///
    /// # Errors
    /// [`ManifoldError::BatchShape`] if `row` is empty.
    pub fn broadcast(row: &'a [f64], len: usize) -> Result<Self, ManifoldError> {
        Self::with_stride(row, len, row.len(), 0)
    }

    /// Number of rows.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// True if the batch has no rows.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Numbers per row.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Distance between the starts of consecutive rows (0 for a broadcast row).
    #[must_use]
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Row `i`.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    #[inline]
    #[must_use]
    pub fn row(&self, i: usize) -> &'a [f64] {
        assert!(i < self.len, "row {i} of a batch of {}", self.len);
        let start = i * self.stride;
        &self.data[start..start + self.width]
    }

    /// The rows one after the other, without per-row index arithmetic: the
    /// form the batched kernels loop over.
    #[inline]
    #[must_use]
    pub fn rows(&self) -> Rows<'a> {
        Rows {
            data: self.data,
            width: self.width,
            stride: self.stride,
            remaining: self.len,
        }
    }

    /// The rows as the standard library's [`Chunks`](std::slice::Chunks) of the
    /// buffer, each row at the start of its chunk (a chunk may hold the gap to
    /// the next row after the row's `width` numbers), or `None` when rows
    /// overlap or repeat (`stride < width` with several rows, e.g. a broadcast
    /// row). Zipped with
    /// other such iterators it compiles to one indexed loop, without the
    /// per-row bookkeeping of [`rows`](Self::rows): the form for kernels so
    /// cheap per row that the loop itself is the cost.
    #[inline]
    #[must_use]
    pub fn row_chunks(&self) -> Option<std::slice::Chunks<'a, f64>> {
        match self.len {
            0 => Some(self.data[..0].chunks(1)),
            1 => Some(self.data[..self.width].chunks(self.width)),
            _ if self.stride < self.width => None,
            len => Some(self.data[..(len - 1) * self.stride + self.width].chunks(self.stride)),
        }
    }

    /// The view of rows `start .. start + len`.
    ///
    /// # Errors
    /// [`ManifoldError::BatchShape`] if the rows are not all in the batch.
    pub fn rows_range(&self, start: usize, len: usize) -> Result<Batch<'a>, ManifoldError> {
        let first = row_range_start(self.len, self.width, self.stride, start, len)?;
        Batch::with_stride(&self.data[first..], len, self.width, self.stride)
    }

    /// The view of columns `offset .. offset + width` of every row.
    ///
    /// # Errors
    /// [`ManifoldError::BatchShape`] if the columns do not fit in a row.
    pub fn columns(&self, offset: usize, width: usize) -> Result<Batch<'a>, ManifoldError> {
        let start = column_start(self.len, self.width, self.stride, offset, width)?;
        let data = &self.data[start..];
        Batch::with_stride(data, self.len, width, self.stride)
    }
}

/// A writable batch of N rows, the output of a batched operation.
#[derive(Debug)]
pub struct BatchMut<'a> {
    data: &'a mut [f64],
    len: usize,
    width: usize,
    stride: usize,
}

impl<'a> BatchMut<'a> {
    /// Contiguous rows of `width` numbers; `data.len()` must be a multiple of `width`.
    ///
    /// # Errors
    /// [`ManifoldError::BatchShape`] if `width` is 0 or does not divide the length.
    pub fn new(data: &'a mut [f64], width: usize) -> Result<Self, ManifoldError> {
        let len = contiguous_len(data.len(), width)?;
        Ok(Self {
            data,
            len,
            width,
            stride: width,
        })
    }

    /// Rows of `width` numbers starting every `stride` numbers; the rows must not
    /// overlap (`stride >= width`, or a single row).
    ///
    /// # Errors
    /// [`ManifoldError::BatchShape`] if the rows overlap or do not fit in `data`.
    pub fn with_stride(
        data: &'a mut [f64],
        len: usize,
        width: usize,
        stride: usize,
    ) -> Result<Self, ManifoldError> {
        check_shape(data.len(), len, width, stride)?;
        if len > 1 && stride < width {
            return Err(ManifoldError::BatchShape {
                len,
                width,
                stride,
                buffer: data.len(),
            });
        }
        Ok(Self {
            data,
            len,
            width,
            stride,
        })
    }

    /// Number of rows.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// True if the batch has no rows.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Numbers per row.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Row `i`, writable.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    #[inline]
    pub fn row_mut(&mut self, i: usize) -> &mut [f64] {
        assert!(i < self.len, "row {i} of a batch of {}", self.len);
        let start = i * self.stride;
        &mut self.data[start..start + self.width]
    }

    /// Row `i`, read-only.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    #[inline]
    #[must_use]
    pub fn row(&self, i: usize) -> &[f64] {
        assert!(i < self.len, "row {i} of a batch of {}", self.len);
        let start = i * self.stride;
        &self.data[start..start + self.width]
    }

    /// The rows one after the other, writable.
    #[inline]
    pub fn rows_mut(&mut self) -> RowsMut<'_> {
        RowsMut {
            data: &mut *self.data,
            width: self.width,
            stride: self.stride,
            remaining: self.len,
        }
    }

    /// The rows as the standard library's [`ChunksMut`](std::slice::ChunksMut)
    /// of the buffer, each row at the start of its chunk; see
    /// [`Batch::row_chunks`]. Writable rows never overlap, so this always exists.
    #[inline]
    pub fn row_chunks_mut(&mut self) -> std::slice::ChunksMut<'_, f64> {
        match self.len {
            0 => self.data[..0].chunks_mut(1),
            1 => self.data[..self.width].chunks_mut(self.width),
            len => self.data[..(len - 1) * self.stride + self.width].chunks_mut(self.stride),
        }
    }

    /// A shorter-lived view of the same rows.
    pub fn reborrow(&mut self) -> BatchMut<'_> {
        BatchMut {
            data: self.data,
            len: self.len,
            width: self.width,
            stride: self.stride,
        }
    }

    /// The writable view of rows `start .. start + len`.
    ///
    /// # Errors
    /// [`ManifoldError::BatchShape`] if the rows are not all in the batch.
    pub fn rows_range_mut(
        &mut self,
        start: usize,
        len: usize,
    ) -> Result<BatchMut<'_>, ManifoldError> {
        let first = row_range_start(self.len, self.width, self.stride, start, len)?;
        BatchMut::with_stride(&mut self.data[first..], len, self.width, self.stride)
    }

    /// The writable view of columns `offset .. offset + width` of every row.
    ///
    /// # Errors
    /// [`ManifoldError::BatchShape`] if the columns do not fit in a row.
    pub fn columns_mut(
        &mut self,
        offset: usize,
        width: usize,
    ) -> Result<BatchMut<'_>, ManifoldError> {
        let start = column_start(self.len, self.width, self.stride, offset, width)?;
        let data = &mut self.data[start..];
        BatchMut::with_stride(data, self.len, width, self.stride)
    }

    /// This batch as a read-only view.
    #[must_use]
    pub fn as_batch(&self) -> Batch<'_> {
        Batch {
            data: self.data,
            len: self.len,
            width: self.width,
            stride: self.stride,
        }
    }
}

/// Iterator over the rows of a [`Batch`].
#[derive(Debug, Clone)]
pub struct Rows<'a> {
    data: &'a [f64],
    width: usize,
    stride: usize,
    remaining: usize,
}

impl<'a> Iterator for Rows<'a> {
    type Item = &'a [f64];

    #[inline(always)]
    fn next(&mut self) -> Option<&'a [f64]> {
        if self.remaining == 0 {
            return None;
        }
        self.remaining -= 1;
        let row = &self.data[..self.width];
        if self.remaining > 0 {
            self.data = &self.data[self.stride..];
        }
        Some(row)
    }

    #[inline]
    fn size_hint(&self) -> (usize, Option<usize>) {
        (self.remaining, Some(self.remaining))
    }
}

impl ExactSizeIterator for Rows<'_> {}

/// Iterator over the rows of a [`BatchMut`].
#[derive(Debug)]
pub struct RowsMut<'a> {
    data: &'a mut [f64],
    width: usize,
    stride: usize,
    remaining: usize,
}

impl<'a> Iterator for RowsMut<'a> {
    type Item = &'a mut [f64];

    #[inline(always)]
    fn next(&mut self) -> Option<&'a mut [f64]> {
        if self.remaining == 0 {
            return None;
        }
        self.remaining -= 1;
        let data = std::mem::take(&mut self.data);
        // Rows do not overlap (stride ≥ width, checked at construction), so the
        // row and the rest of the buffer are disjoint.
        let (row, rest) = if self.remaining > 0 {
            data.split_at_mut(self.stride)
        } else {
            data.split_at_mut(self.width)
        };
        self.data = rest;
        Some(&mut row[..self.width])
    }

    #[inline]
    fn size_hint(&self) -> (usize, Option<usize>) {
        (self.remaining, Some(self.remaining))
    }
}

impl ExactSizeIterator for RowsMut<'_> {}

/// Data that can be viewed as a [`Batch`] of rows of a given width without
/// copying: a row-major slice or `Vec` of N·width numbers, a `Batch`, and
/// (feature `ndarray`) a two-dimensional ndarray array or view. Functions
/// that take data sets (`riepbd_stats::em`, `Gmr::predict_batch`, …) accept
/// any of them.
pub trait AsRows {
    /// The rows as a batch of `width`-number rows.
    ///
    /// # Errors
    /// [`ManifoldError::BatchShape`] if a slice is not whole rows of `width`
    /// numbers, [`ManifoldError::RowWidth`] for a batch or an array of
    /// another width, [`ManifoldError::BatchLayout`] for an array in a layout a
    /// batch cannot view.
    fn as_rows(&self, width: usize) -> Result<Batch<'_>, ManifoldError>;
}

impl AsRows for [f64] {
    fn as_rows(&self, width: usize) -> Result<Batch<'_>, ManifoldError> {
        Batch::new(self, width)
    }
}

impl AsRows for Vec<f64> {
    fn as_rows(&self, width: usize) -> Result<Batch<'_>, ManifoldError> {
        Batch::new(self, width)
    }
}

impl<const N: usize> AsRows for [f64; N] {
    fn as_rows(&self, width: usize) -> Result<Batch<'_>, ManifoldError> {
        Batch::new(self, width)
    }
}

impl AsRows for Batch<'_> {
    fn as_rows(&self, width: usize) -> Result<Batch<'_>, ManifoldError> {
        if self.width() == width {
            Ok(*self)
        } else {
            Err(ManifoldError::RowWidth {
                expected: width,
                got: self.width(),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contiguous_rows_and_columns() {
        let data: Vec<f64> = (0..12).map(f64::from).collect();
        let b = Batch::new(&data, 4).unwrap();
        assert_eq!(b.len(), 3);
        assert_eq!(b.row(2), &[8.0, 9.0, 10.0, 11.0]);
        let c = b.columns(1, 2).unwrap();
        assert_eq!(c.len(), 3);
        assert_eq!(c.row(0), &[1.0, 2.0]);
        assert_eq!(c.row(2), &[9.0, 10.0]);
        assert!(b.columns(3, 2).is_err());
        assert!(Batch::new(&data, 5).is_err());
        assert!(Batch::new(&data, 0).is_err());
    }

    #[test]
    fn row_iterators_visit_every_row() {
        let data: Vec<f64> = (0..12).map(f64::from).collect();
        let cols = Batch::new(&data, 4).unwrap().columns(1, 2).unwrap();
        let rows: Vec<&[f64]> = cols.rows().collect();
        assert_eq!(rows, [&[1.0, 2.0][..], &[5.0, 6.0], &[9.0, 10.0]]);
        assert_eq!(cols.rows().len(), 3);
        let mut buf = data.clone();
        let mut b = BatchMut::new(&mut buf, 4).unwrap();
        let mut c = b.columns_mut(2, 2).unwrap();
        for (i, row) in c.rows_mut().enumerate() {
            row[0] = -(i as f64);
        }
        assert_eq!(buf[2], 0.0);
        assert_eq!(buf[6], -1.0);
        assert_eq!(buf[10], -2.0);
        assert_eq!(buf[11], 11.0);
        assert_eq!(Batch::broadcast(&[3.0], 4).unwrap().rows().count(), 4);
    }

    #[test]
    fn row_chunks_start_with_the_rows() {
        let data: Vec<f64> = (0..12).map(f64::from).collect();
        let b = Batch::new(&data, 4).unwrap();
        for view in [
            b,
            b.columns(1, 2).unwrap(),
            b.columns(3, 1).unwrap(),
            b.rows_range(1, 1).unwrap(),
            b.rows_range(2, 0).unwrap(),
        ] {
            let chunks: Vec<&[f64]> = view.row_chunks().unwrap().collect();
            assert_eq!(chunks.len(), view.len());
            for (c, r) in chunks.iter().zip(view.rows()) {
                assert_eq!(&c[..view.width()], r);
            }
        }
        assert!(
            Batch::broadcast(&data[..2], 3)
                .unwrap()
                .row_chunks()
                .is_none()
        );
        assert_eq!(
            Batch::broadcast(&data[..2], 1)
                .unwrap()
                .row_chunks()
                .unwrap()
                .count(),
            1
        );
        let mut buf = data.clone();
        let mut m = BatchMut::new(&mut buf, 4).unwrap();
        let mut c = m.columns_mut(2, 2).unwrap();
        assert_eq!(c.row_chunks_mut().count(), 3);
        for (i, row) in c.row_chunks_mut().enumerate() {
            row[..2].fill(-(i as f64));
        }
        assert_eq!(
            buf,
            [
                0.0, 1.0, 0.0, 0.0, 4.0, 5.0, -1.0, -1.0, 8.0, 9.0, -2.0, -2.0
            ]
        );
        let mut one = [0.0; 3];
        let mut single = BatchMut::with_stride(&mut one, 1, 3, 0).unwrap();
        assert_eq!(single.row_chunks_mut().next().map(|r| r.len()), Some(3));
    }

    #[test]
    fn row_ranges_select_consecutive_rows() {
        let data: Vec<f64> = (0..12).map(f64::from).collect();
        let b = Batch::new(&data, 2).unwrap();
        let r = b.rows_range(2, 3).unwrap();
        assert_eq!(r.len(), 3);
        assert_eq!(r.row(0), &[4.0, 5.0]);
        assert_eq!(r.row(2), &[8.0, 9.0]);
        assert!(b.rows_range(5, 2).is_err());
        assert!(b.rows_range(6, 0).unwrap().is_empty());
        let bc = Batch::broadcast(&data[..2], 10)
            .unwrap()
            .rows_range(7, 3)
            .unwrap();
        assert_eq!(bc.row(2), &[0.0, 1.0]);
        let mut buf = data.clone();
        let mut m = BatchMut::new(&mut buf, 3).unwrap();
        m.rows_range_mut(1, 2).unwrap().row_mut(1).fill(-1.0);
        assert_eq!(&buf[6..9], &[-1.0, -1.0, -1.0]);
    }

    #[test]
    fn broadcast_repeats_one_row() {
        let p = [1.0, 2.0];
        let b = Batch::broadcast(&p, 5).unwrap();
        assert_eq!(b.len(), 5);
        assert!(b.rows().all(|r| r == p));
    }

    #[test]
    fn mutable_columns_write_through() {
        let mut data = vec![0.0; 8];
        let mut b = BatchMut::new(&mut data, 4).unwrap();
        {
            let mut c = b.columns_mut(2, 2).unwrap();
            c.row_mut(1).copy_from_slice(&[7.0, 8.0]);
        }
        assert_eq!(b.row(1), &[0.0, 0.0, 7.0, 8.0]);
        assert_eq!(data, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 7.0, 8.0]);
    }

    #[test]
    fn overlapping_or_oversized_views_are_refused() {
        let mut data = vec![0.0; 8];
        assert!(BatchMut::with_stride(&mut data, 3, 4, 2).is_err());
        assert!(Batch::with_stride(&[0.0; 8], 3, 4, 4).is_err());
        assert!(Batch::with_stride(&[0.0; 8], 0, 4, 4).is_ok());
    }
}
