//! Cross-validation by demonstration.
//!
//! Data from demonstrations are not independent points: a split keeps each
//! demonstration (a group of rows) whole, on the training or the test side.
//! Splits are k-fold or every m-of-n combination (thesis §2.6 evaluates the
//! C(12, 8) = 495 ways of training on 8 of 12 demonstrations); they are
//! evaluated in parallel by [`cross_validate`], which returns one metric per
//! split in split order.

use rand::SeedableRng;
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use riepbd_manifold_core::InputError;

use crate::error::{Result, StatsError};
use crate::par::{self, Par};

/// Most splits [`combinations`] will enumerate.
pub const MAX_SPLITS: usize = 1_000_000;

/// Demonstrations to train on and to test on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Split {
    /// Training demonstrations, ascending.
    pub train: Vec<usize>,
    /// Test demonstrations, ascending.
    pub test: Vec<usize>,
}

/// k folds of `n` demonstrations: fold f tests on every demonstration i with
/// i mod k = f after an optional seeded shuffle, and trains on the rest.
///
/// # Errors
/// k < 2 or k > n.
pub fn k_fold(n: usize, k: usize, shuffle: Option<u64>) -> Result<Vec<Split>> {
    if k < 2 || k > n {
        return Err(StatsError::Input(InputError::InvalidParameter {
            name: "k-fold k",
            value: format!("{k} (with {n} demonstrations)"),
            reason: "needs 2 <= k <= number of demonstrations",
        }));
    }
    let mut order: Vec<usize> = (0..n).collect();
    if let Some(seed) = shuffle {
        order.shuffle(&mut StdRng::seed_from_u64(seed));
    }
    Ok((0..k)
        .map(|f| {
            let mut test: Vec<usize> = order.iter().copied().skip(f).step_by(k).collect();
            test.sort_unstable();
            let train = (0..n).filter(|i| test.binary_search(i).is_err()).collect();
            Split { train, test }
        })
        .collect())
}

/// Every way of training on `m` of `n` demonstrations and testing on the other
/// n − m, in lexicographic order of the training set.
///
/// # Errors
/// m = 0, m ≥ n, or more than [`MAX_SPLITS`] combinations.
pub fn combinations(n: usize, m: usize) -> Result<Vec<Split>> {
    if m == 0 || m >= n {
        return Err(StatsError::Input(InputError::InvalidParameter {
            name: "training demonstrations m",
            value: format!("{m} of {n}"),
            reason: "needs 1 <= m < n so both sides are non-empty",
        }));
    }
    let count = binomial(n, m);
    if count > MAX_SPLITS as u128 {
        return Err(StatsError::Input(InputError::InvalidParameter {
            name: "training demonstrations m",
            value: format!("{m} of {n} ({count} combinations)"),
            reason: "too many splits to enumerate; use k-fold",
        }));
    }
    let mut out = Vec::with_capacity(count as usize);
    let mut idx: Vec<usize> = (0..m).collect();
    loop {
        let test = (0..n).filter(|i| idx.binary_search(i).is_err()).collect();
        out.push(Split {
            train: idx.clone(),
            test,
        });
        // Next combination: bump the rightmost index that can move.
        let Some(p) = (0..m).rev().find(|&p| idx[p] < n - m + p) else {
            break;
        };
        idx[p] += 1;
        for q in p + 1..m {
            idx[q] = idx[q - 1] + 1;
        }
    }
    Ok(out)
}

/// C(n, m) without overflow for the sizes of interest.
#[must_use]
pub fn binomial(n: usize, m: usize) -> u128 {
    let m = m.min(n - m.min(n));
    (0..m).fold(1u128, |acc, i| acc * (n - i) as u128 / (i + 1) as u128)
}

/// The rows (of `width` numbers) of `data` whose demonstration, given per row
/// by `demo_of_row`, is in `demos`.
///
/// # Errors
/// `demo_of_row` does not have one entry per row.
pub fn rows_of(
    data: &[f64],
    width: usize,
    demo_of_row: &[usize],
    demos: &[usize],
) -> Result<Vec<f64>> {
    if width == 0 || data.len() != demo_of_row.len() * width {
        return Err(StatsError::Input(InputError::Shape {
            what: "demonstration index (one per data row)".into(),
            expected: data.len() / width.max(1),
            got: demo_of_row.len(),
        }));
    }
    let mut out = Vec::new();
    for (row, d) in data.chunks_exact(width).zip(demo_of_row) {
        if demos.contains(d) {
            out.extend_from_slice(row);
        }
    }
    Ok(out)
}

/// Evaluates `metric(split index, split)` on every split, in parallel with the
/// `parallel` feature, and returns the metrics in split order.
///
/// # Errors
/// The first failing split's error (in split order).
pub fn cross_validate<T, F>(splits: &[Split], par: Par, metric: F) -> Result<Vec<T>>
where
    T: Send,
    F: Fn(usize, &Split) -> Result<T> + Sync + Send,
{
    par::map_indices(par, splits.len(), |i| metric(i, &splits[i]))
        .into_iter()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_8_of_12_splits_are_the_495_of_the_thesis() {
        let s = combinations(12, 8).unwrap();
        assert_eq!(s.len(), 495);
        assert_eq!(binomial(12, 8), 495);
        let mut seen = std::collections::HashSet::new();
        for sp in &s {
            assert_eq!(sp.train.len(), 8);
            assert_eq!(sp.test.len(), 4);
            assert!(sp.train.iter().all(|i| !sp.test.contains(i)));
            assert!(seen.insert(sp.train.clone()));
        }
        assert_eq!(s[0].train, (0..8).collect::<Vec<_>>());
        assert_eq!(s[494].train, (4..12).collect::<Vec<_>>());
        assert!(combinations(12, 12).is_err());
        assert!(combinations(60, 30).is_err());
    }

    #[test]
    fn k_fold_partitions_the_demonstrations() {
        for shuffle in [None, Some(3)] {
            let s = k_fold(10, 3, shuffle).unwrap();
            let mut all: Vec<usize> = s.iter().flat_map(|f| f.test.clone()).collect();
            all.sort_unstable();
            assert_eq!(all, (0..10).collect::<Vec<_>>());
            for f in &s {
                assert_eq!(f.train.len() + f.test.len(), 10);
            }
        }
        assert!(k_fold(3, 4, None).is_err());
    }

    #[test]
    fn rows_follow_their_demonstration_and_metrics_keep_order() {
        let data = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let demo = [0, 1, 0];
        assert_eq!(
            rows_of(&data, 2, &demo, &[0]).unwrap(),
            vec![0.0, 1.0, 4.0, 5.0]
        );
        assert!(rows_of(&data, 2, &[0, 1], &[0]).is_err());
        let splits = combinations(5, 2).unwrap();
        let m = cross_validate(&splits, Par::Seq, |i, s| Ok((i, s.train[0]))).unwrap();
        assert!(m.iter().enumerate().all(|(i, v)| v.0 == i));
    }
}
