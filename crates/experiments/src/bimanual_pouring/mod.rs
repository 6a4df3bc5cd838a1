//! Bimanual pouring with one Riemannian Gaussian (thesis §2.6, Figs.
//! 2.15–2.16).
//!
//! Data: 18 synthetic demonstrations, 3 at each of 6 bottle locations
//! ([`data`] describes the generator: the left hand holds the bottle
//! horizontally, the right hand pours, its orientation a function of both
//! hands' positions and the left orientation). A sample is a point
//! x = (x_L, q_L, x_R, q_R) of B = (R³ × S³)², and all of them are encoded in
//! a single Gaussian N_B(μ, Σ) fitted by the MLE of eqs. (2.38–2.45); Σ is
//! 12 × 12 in T_μB and its correlation matrix (Fig. 2.15b) shows the
//! coordination.
//!
//! Reproduction: the right-hand orientation is predicted by conditioning,
//! q̂_R = E[P(q_R | x_R, q_L, x_L)] (eqs. 2.50–2.52, Table 2.3).
//!
//! Cross-validation (Fig. 2.16): 12 of the 18 demonstrations (2 per
//! location) are split into 8 for training and 4 for validation in all
//! C(12, 8) = 495 ways, evaluated in parallel. The statistic of a split is
//! the average rotation error (1/N) Σ_i ‖Log_{q̂_R,i}(q_R,i)‖ over the
//! validation samples (in the quaternion tangent units of the thesis: half
//! the rotation angle). A Euclidean baseline does the same with a Gaussian
//! on R³ × R⁴ × R³ × R⁴ (quaternions as 4-vectors on one hemisphere) and
//! renormalises its conditional mean. Splits whose validation set holds both
//! demonstrations of some location (a workspace area the training set never
//! saw) are reported separately: the thesis attributes its outliers to them.
//! `--quick` evaluates every 11th split (45 of them).

pub(crate) mod data;

use rand::SeedableRng;
use rand::rngs::StdRng;
use rayon::prelude::*;
use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::{Manifold, ManifoldExt, Product, SharedManifold};
use riepbd_quaternion::Quaternion;
use riepbd_stats::cv::{self, Split};
use riepbd_stats::mle::{self, MleOptions};
use riepbd_stats::{Conditioner, Gaussian, Regularization, correlation};
use serde::Serialize;

use crate::plot::{BoxPlot, Chart, Figure, GREY, Heatmap, palette, quantile};
use crate::{Result, Run};
use data::{LOCATIONS, PouringDemo, WIDTH};

/// Demonstrations per location, and those of them used in cross-validation.
const PER_LOCATION: usize = 3;
const CV_PER_LOCATION: usize = 2;
/// Training demonstrations per split (of 12).
const TRAIN: usize = 8;
/// Variance floor of every fit (squared tangent units).
const FLOOR: f64 = 1e-6;
/// Input parts x_L, q_L, x_R; the output is q_R (part 3).
const INPUTS: [usize; 3] = [0, 1, 2];
/// Ambient numbers of the inputs at the start of a row.
const INPUT_WIDTH: usize = 10;

/// Runs the demo.
pub(crate) fn run(run: &mut Run) -> Result<()> {
    let mut rng = StdRng::seed_from_u64(run.seed());
    let steps = run.size(50, 30);
    let demos = data::pouring_demos(&mut rng, PER_LOCATION, steps)?;
    let manifold = data::two_hands()?;
    let all: Vec<f64> = demos.iter().flat_map(|d| d.rows.iter().copied()).collect();
    let model = fit(&manifold, &all)?;
    let corr = correlation(model.cov(), model.dim())?;
    run.detail("model_mean", model.mean());
    run.detail("model_correlation", &corr);
    let positions = position_chart(&demos, &model);
    let heat = Heatmap::new(
        "(b) correlation of the pouring Gaussian",
        tangent_labels(),
        corr,
    );

    let cv_demos: Vec<&PouringDemo> = demos
        .iter()
        .enumerate()
        .filter(|(i, _)| i % PER_LOCATION < CV_PER_LOCATION)
        .map(|(_, d)| d)
        .collect();
    let splits = chosen_splits(run, cv_demos.len())?;
    let errors = cross_validation(run, &cv_demos, &splits)?;
    report_cross_validation(run, &cv_demos, &splits, &errors);
    let oracle = oracle_error(&demos)?;
    run.metric(
        "oracle_rotation_error",
        oracle,
        "rad",
        "average ‖Log‖ between the noisy right-hand orientations and their noise-free values (the noise floor)",
    );

    let held_out: Vec<&PouringDemo> = demos
        .iter()
        .enumerate()
        .filter(|(i, _)| i % PER_LOCATION >= CV_PER_LOCATION)
        .map(|(_, d)| d)
        .collect();
    let reproduction = reproduction_chart(run, &manifold, &cv_demos, held_out[0])?;
    let boxes = BoxPlot::new(
        "(d) cross-validation, 8 of 12 demos",
        "rotation error (rad)",
    )
    .add("Riemannian", errors.iter().map(|e| e.riemannian).collect())
    .add("Euclidean", errors.iter().map(|e| e.euclidean).collect());
    run.figure(
        "pouring",
        &Figure::grid(
            vec![
                positions.into(),
                heat.into(),
                reproduction.into(),
                boxes.into(),
            ],
            2,
        ),
    )?;
    Ok(())
}

/// The Riemannian MLE of `rows` on `manifold` with the variance floor.
fn fit(manifold: &SharedManifold, rows: &[f64]) -> Result<Gaussian> {
    let opts = MleOptions::new().regularization(Regularization::floor(FLOOR));
    Ok(mle::fit(manifold.clone(), rows, None, &opts)?.0)
}

/// Labels of the 12 tangent coordinates: positions and rotations of each hand.
fn tangent_labels() -> Vec<String> {
    let mut labels = Vec::new();
    for hand in ["L", "R"] {
        for k in 1..=3 {
            labels.push(format!("x{hand}{k}"));
        }
        for k in 1..=3 {
            labels.push(format!("w{hand}{k}"));
        }
    }
    labels
}

/// Fig. 2.15a as a top view: both hands' paths and the spatial marginals.
fn position_chart(demos: &[PouringDemo], model: &Gaussian) -> Chart {
    let mut chart = Chart::new("(a) hand positions, top view")
        .labels("x1 (m)", "x2 (m)")
        .equal_aspect();
    for d in demos {
        for offset in [0, 7] {
            let path = d
                .rows
                .chunks_exact(WIDTH)
                .map(|r| (r[offset], r[offset + 1]))
                .collect();
            chart.thin_line(path, GREY);
        }
    }
    let (mean, cov, dim) = (model.mean(), model.cov(), model.dim());
    for (hand, (point, tangent)) in [(0usize, 0usize), (7, 6)].into_iter().enumerate() {
        let c = [
            cov[tangent * dim + tangent],
            cov[tangent * dim + tangent + 1],
            cov[(tangent + 1) * dim + tangent],
            cov[(tangent + 1) * dim + tangent + 1],
        ];
        let label = if hand == 0 { "left hand" } else { "right hand" };
        chart.ellipse((mean[point], mean[point + 1]), c, 2.0, palette(hand));
        chart.points(
            vec![(mean[point], mean[point + 1])],
            palette(hand),
            Some(label),
        );
    }
    chart
}

/// The 495 splits, or every 11th of them for `--quick`.
fn chosen_splits(run: &Run, demos: usize) -> Result<Vec<Split>> {
    let all = cv::combinations(demos, TRAIN)?;
    let step = run.size(1, 11);
    Ok(all.into_iter().step_by(step).collect())
}

/// The error statistic of one split for both models.
#[derive(Debug, Clone, Copy, Serialize)]
struct SplitError {
    riemannian: f64,
    euclidean: f64,
    /// Some location has no demonstration in the training set.
    unseen_location: bool,
}

/// R³ × R⁴ × R³ × R⁴: the Euclidean baseline's space.
fn euclidean_hands() -> Result<SharedManifold> {
    let r3 = Euclidean::new(3)?.shared();
    let r4 = Euclidean::new(4)?.shared();
    Ok(Product::new(vec![r3.clone(), r4.clone(), r3, r4])?.shared())
}

/// A predictor of q_R from a row's inputs.
struct Predictor {
    conditioner: Conditioner,
    /// Whether the output is an R⁴ vector to renormalise.
    renormalise: bool,
}

impl Predictor {
    fn train(manifold: &SharedManifold, rows: &[f64], renormalise: bool) -> Result<Self> {
        let model = fit(manifold, rows)?;
        Ok(Predictor {
            conditioner: Conditioner::new(&model, &INPUTS)?,
            renormalise,
        })
    }

    /// q̂_R for the inputs (x_L, q_L, x_R) at the start of `row`.
    fn predict(&self, row: &[f64]) -> Result<Vec<f64>> {
        let out = self.conditioner.condition(&row[..INPUT_WIDTH])?;
        let mut q = out.mean().to_vec();
        if self.renormalise {
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            if n.is_nan() || n <= 1e-12 {
                return Err(crate::ExperimentError::Data(
                    "Euclidean conditional quaternion has zero norm".into(),
                ));
            }
            q.iter_mut().for_each(|v| *v /= n);
        }
        Ok(q)
    }

    /// (1/N) Σ ‖Log_{q̂}(q)‖ over the rows.
    fn error(&self, rows: &[f64]) -> Result<f64> {
        let quat = Quaternion;
        let mut sum = 0.0;
        let mut n = 0;
        for row in rows.chunks_exact(WIDTH) {
            sum += quat.dist(&self.predict(row)?, &row[INPUT_WIDTH..])?;
            n += 1;
        }
        Ok(sum / n.max(1) as f64)
    }
}

/// Both models' errors on every split, in parallel (rayon; the result is in
/// split order whatever the scheduling).
fn cross_validation(
    run: &Run,
    demos: &[&PouringDemo],
    splits: &[Split],
) -> Result<Vec<SplitError>> {
    let riemannian = data::two_hands()?;
    let euclidean = euclidean_hands()?;
    let rows: Vec<f64> = demos.iter().flat_map(|d| d.rows.iter().copied()).collect();
    let demo_of_row: Vec<usize> = demos
        .iter()
        .enumerate()
        .flat_map(|(i, d)| std::iter::repeat_n(i, d.rows.len() / WIDTH))
        .collect();
    let bar = run.progress(splits.len() as u64, "cross-validation");
    let errors = splits
        .par_iter()
        .map(|split| {
            let train = cv::rows_of(&rows, WIDTH, &demo_of_row, &split.train)?;
            let test = cv::rows_of(&rows, WIDTH, &demo_of_row, &split.test)?;
            let r = Predictor::train(&riemannian, &train, false)?.error(&test)?;
            let e = Predictor::train(&euclidean, &train, true)?.error(&test)?;
            let seen: Vec<usize> = split.train.iter().map(|&i| demos[i].location).collect();
            bar.inc(1);
            Ok(SplitError {
                riemannian: r,
                euclidean: e,
                unseen_location: (0..LOCATIONS).any(|l| !seen.contains(&l)),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    bar.finish_and_clear();
    Ok(errors)
}

/// Median of `values` (sorted copy).
fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    quantile(&v, 0.5)
}

/// The headline metrics of the cross-validation, and its table.
fn report_cross_validation(
    run: &mut Run,
    demos: &[&PouringDemo],
    splits: &[Split],
    errors: &[SplitError],
) {
    let riem: Vec<f64> = errors.iter().map(|e| e.riemannian).collect();
    let eucl: Vec<f64> = errors.iter().map(|e| e.euclidean).collect();
    let mut sorted = riem.clone();
    sorted.sort_by(f64::total_cmp);
    let seen: Vec<f64> = errors
        .iter()
        .filter(|e| !e.unseen_location)
        .map(|e| e.riemannian)
        .collect();
    let unseen: Vec<f64> = errors
        .iter()
        .filter(|e| e.unseen_location)
        .map(|e| e.riemannian)
        .collect();
    run.metric(
        "cv_splits",
        splits.len() as f64,
        "",
        "train/validation splits evaluated (C(12, 8) = 495 in a full run)",
    );
    run.metric(
        "cv_median_rotation_error",
        median(&riem),
        "rad",
        "median over splits of the average ‖Log_q̂R(qR)‖ of conditioning P(qR | xR, qL, xL) (thesis: about 0.15)",
    );
    run.metric(
        "cv_iqr_rotation_error",
        quantile(&sorted, 0.75) - quantile(&sorted, 0.25),
        "rad",
        "interquartile range of the split errors",
    );
    run.metric(
        "cv_max_rotation_error",
        sorted[sorted.len() - 1],
        "rad",
        "largest split error",
    );
    run.metric(
        "cv_median_euclidean_error",
        median(&eucl),
        "rad",
        "the same median for the Euclidean baseline (quaternions as R^4, renormalised)",
    );
    run.metric(
        "cv_median_seen_locations",
        median(&seen),
        "rad",
        "median split error when every location is in the training set",
    );
    run.metric(
        "cv_median_unseen_location",
        if unseen.is_empty() {
            f64::NAN
        } else {
            median(&unseen)
        },
        "rad",
        "median split error when some location is only in the validation set",
    );
    #[derive(Serialize)]
    struct Row<'a> {
        train: &'a [usize],
        error: SplitError,
    }
    let rows: Vec<Row<'_>> = splits
        .iter()
        .zip(errors)
        .map(|(s, e)| Row {
            train: &s.train,
            error: *e,
        })
        .collect();
    run.detail(
        "cv_locations",
        demos.iter().map(|d| d.location).collect::<Vec<_>>(),
    );
    run.detail("cv_splits", rows);
}

/// Average ‖Log_{q_clean}(q)‖ of the right-hand noise.
fn oracle_error(demos: &[PouringDemo]) -> Result<f64> {
    let quat = Quaternion;
    let mut sum = 0.0;
    let mut n = 0;
    for d in demos {
        for (row, clean) in d.rows.chunks_exact(WIDTH).zip(&d.clean_right) {
            sum += quat.dist(clean, &row[INPUT_WIDTH..])?;
            n += 1;
        }
    }
    Ok(sum / n.max(1) as f64)
}

/// A reproduction on a demonstration left out of training: the right-hand
/// orientation as Log_{μ_qR}(q_R), demonstrated and predicted.
fn reproduction_chart(
    run: &mut Run,
    manifold: &SharedManifold,
    train: &[&PouringDemo],
    demo: &PouringDemo,
) -> Result<Chart> {
    let rows: Vec<f64> = train.iter().flat_map(|d| d.rows.iter().copied()).collect();
    let predictor = Predictor::train(manifold, &rows, false)?;
    let centre = predictor.conditioner.mean_out().to_vec();
    let quat = Quaternion;
    let mut chart = Chart::new("(c) right-hand orientation on a held-out demo")
        .labels("phase", "Log of qR at its mean (rad)");
    let mut shown = vec![Vec::new(); 6];
    for (row, s) in demo.rows.chunks_exact(WIDTH).zip(&demo.phases) {
        let demonstrated = quat.log(&centre, &row[INPUT_WIDTH..])?;
        let predicted = quat.log(&centre, &predictor.predict(row)?)?;
        for k in 0..3 {
            shown[k].push((*s, demonstrated[k]));
            shown[3 + k].push((*s, predicted[k]));
        }
    }
    let error = predictor.error(&demo.rows)?;
    run.metric(
        "held_out_rotation_error",
        error,
        "rad",
        "average rotation error on a demonstration outside the cross-validation set, model of the 12",
    );
    for k in 0..3 {
        chart.points(shown[k].clone(), palette(k), None);
        let label = format!("axis {} predicted", k + 1);
        chart.line(shown[3 + k].clone(), palette(k), Some(&label));
    }
    Ok(chart)
}
