//! Data sets as ndarray arrays: EM, GMR and scoring take them directly, without
//! copying, and give the same bits as the row-major slices they view.

use ndarray::{Array2, s};
use riepbd_manifold_core::rotation;
use riepbd_manifold_core::{Batch, ManifoldError};
use riepbd_stats::{EmOptions, Gaussian, Gmm, Gmr, GmrOptions, Init, Par, StatsError, fit};

use crate::common::{prod, quat, r, random_spd, rng};

/// Time, position and orientation samples of a two-component mixture, as a
/// row-major `Vec` and as a 2-D array of the same numbers.
fn samples() -> (Vec<f64>, Array2<f64>) {
    let m = prod(vec![r(1), r(3), quat()]);
    let mut g = rng(41);
    let comps = [(0.0, [0.1, -0.3, 0.2]), (1.0, [0.9, 0.4, -0.5])]
        .iter()
        .map(|(t, w)| {
            let mut mean = vec![*t, 0.2 * t, 0.0, -0.1];
            mean.extend(rotation::quat_from_rotation_vector(w));
            Gaussian::new(m.clone(), mean, random_spd(7, 0.002, 0.01, &mut g)).unwrap()
        })
        .collect();
    let truth = Gmm::new(vec![0.5, 0.5], comps).unwrap();
    let flat = truth.sample(&mut rng(42), 600).unwrap();
    let array = Array2::from_shape_vec((600, 8), flat.clone()).unwrap();
    (flat, array)
}

#[test]
fn em_gmr_and_scores_on_an_array_equal_those_on_its_slice() {
    let (flat, array) = samples();
    let m = prod(vec![r(1), r(3), quat()]);
    let times: Vec<f64> = flat.chunks_exact(8).map(|p| p[0]).collect();
    let opts = EmOptions::new();
    let (from_slice, _) = fit(m.clone(), &flat, 2, Init::KBins(&times), &opts).unwrap();
    let (from_array, _) = fit(m.clone(), &array, 2, Init::KBins(&times), &opts).unwrap();
    let (from_view, _) = fit(m, &array.view(), 2, Init::KBins(&times), &opts).unwrap();
    let json = |g: &Gmm| serde_json::to_string(g).unwrap();
    assert_eq!(json(&from_array), json(&from_slice));
    assert_eq!(json(&from_view), json(&from_slice));
    assert_eq!(
        from_slice.log_likelihood(&flat, Par::Seq).unwrap(),
        from_array.log_likelihood(&array, Par::Rayon).unwrap()
    );
    // GMR from the time column of the array: a strided batch of the same
    // memory (stride 8, width 1), no copy.
    let gmr = Gmr::new(&from_slice, &[0], GmrOptions::new()).unwrap();
    let whole = Batch::try_from(array.view()).unwrap();
    let times_view = whole.columns(0, 1).unwrap();
    let by_view = gmr.predict_batch(&times_view).unwrap();
    let by_slice = gmr.predict_batch(&times).unwrap();
    assert_eq!(by_view.len(), 600);
    for (a, b) in by_view.iter().zip(&by_slice) {
        assert_eq!(a.mean(), b.mean());
        assert_eq!(a.cov(), b.cov());
    }
}

#[test]
fn an_array_of_the_wrong_width_or_layout_is_refused_by_name() {
    let (_, array) = samples();
    let m = prod(vec![r(1), r(3), quat()]);
    let err = fit(
        m.clone(),
        &array.slice(s![.., ..7]),
        2,
        Init::KBins(&[0.0; 600]),
        &EmOptions::new(),
    )
    .unwrap_err();
    match &err {
        StatsError::Manifold { context, source } => {
            assert_eq!(context, "data");
            assert!(
                matches!(source, ManifoldError::BatchLayout { row_stride: 8, .. }),
                "{err}"
            );
        }
        other => panic!("{other}"),
    }
    let narrow = Array2::<f64>::zeros((10, 7));
    let err = fit(m, &narrow, 2, Init::KBins(&[0.0; 10]), &EmOptions::new()).unwrap_err();
    assert!(
        err.to_string()
            .contains("the rows of data (points of R^1 × R^3 × Quat) has 7 numbers but 8"),
        "{err}"
    );
}
