//! Shared control (ch. 5): SSC against the information-form fusion on R^n and
//! the geodesic midpoint on quaternions, the confidence structures of §5.3.3,
//! HSC stiffness against confidence, the variant prior, and the simulated
//! teleoperation loop measuring authority inside and outside the
//! demonstrated region.

mod common;

use common::*;
use riepbd_control::shared::{
    OperatorScript, TeleopReport, hsc, operator_intention, ssc, teleoperation, with_variant,
};
use riepbd_control::{ControlError, LqrConfig, Weight};
use riepbd_manifold_core::{InputError, ManifoldExt, rotation};
use riepbd_stats::{GaussNewton, Gaussian, Gmm, Gmr, GmrOptions, Par};

#[test]
fn ssc_on_rn_is_the_information_weighted_average() {
    let m = r(2);
    let assist = Gaussian::new(m.clone(), vec![1.0, 2.0], vec![0.2, 0.05, 0.05, 0.1]).unwrap();
    for (conf, want_level) in [
        (Weight::Full(vec![0.2, 0.05, 0.05, 0.1]), Some(0.5)),
        (Weight::Isotropic(0.3), None),
        (Weight::Diagonal(vec![0.4, 0.01]), None),
    ] {
        let op = operator_intention(m.clone(), vec![-1.0, 0.5], &conf).unwrap();
        let s = ssc(&assist, &op, &GaussNewton::default(), Par::Rayon).unwrap();
        // closed form (Λ_A + Λ_H)⁻¹ (Λ_A μ_A + Λ_H μ_H)
        let (la, lh) = (assist.precision(), op.precision());
        let info = [la[0] + lh[0], la[1] + lh[1], la[2] + lh[2], la[3] + lh[3]];
        let (ma, mh) = ([1.0, 2.0], [-1.0, 0.5]);
        let eta: Vec<f64> = (0..2)
            .map(|i| {
                (0..2)
                    .map(|j| la[i * 2 + j] * ma[j] + lh[i * 2 + j] * mh[j])
                    .sum()
            })
            .collect();
        let det = info[0] * info[3] - info[1] * info[2];
        let mean = [
            (info[3] * eta[0] - info[1] * eta[1]) / det,
            (info[0] * eta[1] - info[2] * eta[0]) / det,
        ];
        assert_close(s.fused.mean(), &mean, 1e-12, "fused mean");
        // μ_d = W_A μ_A + (I − W_A) μ_H
        let w = &s.assist_weight;
        let rec: Vec<f64> = (0..2)
            .map(|i| {
                (0..2)
                    .map(|j| {
                        let eye = if i == j { 1.0 } else { 0.0 };
                        w[i * 2 + j] * ma[j] + (eye - w[i * 2 + j]) * mh[j]
                    })
                    .sum()
            })
            .collect();
        assert_close(&rec, &mean, 1e-12, "W_A reconstruction");
        if let Some(l) = want_level {
            assert!((s.level_of_automation - l).abs() < 1e-12);
        }
        assert!((0.0..=1.0).contains(&s.level_of_automation));
    }
    // §5.3.3 parameter counts
    assert_eq!(Weight::Isotropic(1.0).parameter_count(6), 1);
    assert_eq!(Weight::Diagonal(vec![1.0; 6]).parameter_count(6), 6);
    assert_eq!(Weight::Full(vec![0.0; 36]).parameter_count(6), 21);
}

#[test]
fn ssc_with_equal_confidence_on_quaternions_is_the_geodesic_midpoint() {
    let q = quat();
    let qa = rotation::quat_from_rotation_vector(&[0.0, 0.0, 0.8]).to_vec();
    let qh = rotation::quat_from_rotation_vector(&[0.3, 0.0, 0.0]).to_vec();
    let assist = operator_intention(q.clone(), qa.clone(), &Weight::Isotropic(0.01)).unwrap();
    let op = operator_intention(q.clone(), qh.clone(), &Weight::Isotropic(0.01)).unwrap();
    let s = ssc(&assist, &op, &GaussNewton::default(), Par::Rayon).unwrap();
    let half: Vec<f64> = q.log(&qh, &qa).unwrap().iter().map(|x| 0.5 * x).collect();
    assert_close(
        &q.log(&qh, s.fused.mean()).unwrap(),
        &half,
        1e-9,
        "midpoint",
    );
    assert!((s.level_of_automation - 0.5).abs() < 1e-9);
    // more confident assistance → more automation
    let sharp = operator_intention(q.clone(), qa, &Weight::Isotropic(0.001)).unwrap();
    assert!(
        ssc(&sharp, &op, &GaussNewton::default(), Par::Rayon)
            .unwrap()
            .level_of_automation
            > 0.9
    );
}

#[test]
fn hsc_stiffness_grows_with_assistance_confidence_and_falls_with_r() {
    let m = r(1);
    let stiffness = |var: f64, rr: f64| {
        let a = Gaussian::new(m.clone(), vec![0.0], vec![var]).unwrap();
        let cfg = LqrConfig::unit()
            .control_cost(Weight::Isotropic(rr))
            .regularization(0.0);
        hsc(&a, &cfg).unwrap().gain()[0]
    };
    // double integrator, unit mass: L = [√(q/r), √(2√(q/r))]: stiffness √(1/(var r))
    for (var, rr) in [(0.01, 1.0), (1.0, 4.0), (10.0, 75.0)] {
        assert!((stiffness(var, rr) - (1.0 / (var * rr)).sqrt()).abs() < 1e-10);
    }
    assert!(stiffness(0.01, 1.0) > stiffness(0.1, 1.0));
    assert!(stiffness(0.1, 1.0) > stiffness(0.1, 10.0));
}

/// R² (position) × Quat (orientation): a skill within ~2 cm of x = 0 holding a
/// rotation of 0.4 rad about z, and the variant prior N(0, 10 I).
fn task_model() -> Gmr {
    let m = prod(vec![r(2), quat()]);
    let q_skill = rotation::quat_from_rotation_vector(&[0.0, 0.0, 0.4]);
    let mut cov = vec![0.0; 25];
    for i in 0..5 {
        cov[i * 6] = if i < 2 { 5e-4 } else { 1e-4 };
    }
    let skill = Gaussian::new(m.clone(), [&[0.0, 0.0][..], &q_skill[..]].concat(), cov).unwrap();
    let task = Gmm::new(vec![1.0], vec![skill]).unwrap();
    let model = with_variant(
        &task,
        vec![0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        &Weight::Isotropic(10.0),
        0.5,
    )
    .unwrap();
    assert_eq!(model.priors(), &[0.5, 0.5]);
    Gmr::new(&model, &[0], GmrOptions::default()).unwrap()
}

#[test]
fn variant_prior_makes_the_assistance_wide_outside_the_demonstrations() {
    let gmr = task_model();
    let inside = gmr.predict(&[0.02, -0.01]).unwrap();
    let outside = gmr.predict(&[1.5, 0.0]).unwrap();
    assert!(inside.cov()[0] < 1e-3, "inside {}", inside.cov()[0]);
    assert!(outside.cov()[0] > 5.0, "outside {}", outside.cov()[0]);
    assert!(matches!(
        with_variant(
            &Gmm::new(vec![1.0], vec![inside.clone()]).unwrap(),
            inside.mean().to_vec(),
            &Weight::Isotropic(10.0),
            1.0
        ),
        Err(ControlError::Input(InputError::InvalidParameter { .. }))
    ));
}

#[test]
fn teleoperation_gives_authority_inside_the_demonstrated_region_only() {
    let gmr = task_model();
    let (inside, outside) = (300, 300);
    let mut g = rng(8);
    let mut inputs = vec![];
    for k in 0..inside + outside {
        let base = if k < inside { [0.0, 0.0] } else { [1.5, 0.0] };
        inputs.extend([
            base[0] + 0.01 * rand::RngExt::random_range(&mut g, -1.0..1.0),
            base[1],
        ]);
    }
    // the operator wants a rotation of 0.3 rad about x throughout: neither the
    // skill's orientation nor the variant's (the identity)
    let q_op = rotation::quat_from_rotation_vector(&[0.3, 0.0, 0.0]);
    let intentions: Vec<f64> = (0..inside + outside).flat_map(|_| q_op).collect();
    let script = OperatorScript::new()
        .inputs(inputs)
        .intentions(intentions)
        .confidence(Weight::Isotropic(0.1))
        .noise(0.005)
        .stiffness(5.0)
        .damping(0.2)
        .seed(3);
    let interface = LqrConfig::unit()
        .inertia(Weight::Isotropic(0.01))
        .damping(Weight::Isotropic(0.1))
        .control_cost(Weight::Isotropic(1.0))
        .regularization(0.0);
    let rep = teleoperation(&gmr, &script, &interface, 500.0).unwrap();
    let ssc_in = TeleopReport::mean(&rep.ssc_authority, 200..inside).unwrap();
    let ssc_out = TeleopReport::mean(&rep.ssc_authority, inside + 200..inside + outside).unwrap();
    let hsc_in = TeleopReport::mean(&rep.hsc_authority, 200..inside).unwrap();
    let hsc_out = TeleopReport::mean(&rep.hsc_authority, inside + 200..inside + outside).unwrap();
    assert!(
        ssc_in > 0.95 && ssc_out < 0.02,
        "SSC authority {ssc_in} inside, {ssc_out} outside"
    );
    assert!(
        hsc_in > 0.8 && hsc_out < 0.1,
        "HSC authority {hsc_in} inside, {hsc_out} outside"
    );
    // the SSC level of automation and the HSC stiffness follow the same pattern
    assert!(rep.ssc_level[100] > 0.9 && rep.ssc_level[inside + 100] < 0.02);
    assert!(rep.hsc_stiffness[100] > 10.0 * rep.hsc_stiffness[inside + 100]);
    // The executed commands: at the end of each area the interface and the
    // fused command sit by the assistance inside it and by the operator's
    // orientation outside it.
    let om = gmr.output_manifold();
    assert_eq!(rep.ssc_states.len(), 4 * (inside + outside));
    assert_eq!(rep.hsc_states.len(), rep.ssc_states.len());
    for (k, assisted) in [(inside - 1, true), (inside + outside - 1, false)] {
        let skill = gmr.predict(&script.inputs[2 * k..2 * k + 2]).unwrap();
        for states in [&rep.ssc_states, &rep.hsc_states] {
            let x = &states[4 * k..4 * k + 4];
            om.check(x).unwrap();
            let (to_skill, to_operator) = (
                om.dist(x, skill.mean()).unwrap(),
                om.dist(x, &q_op).unwrap(),
            );
            assert_eq!(
                to_skill < to_operator,
                assisted,
                "sample {k}: {to_skill} from the skill, {to_operator} from the operator"
            );
        }
    }
    let bad = script.clone().intentions(vec![1.0, 0.0, 0.0]);
    assert!(matches!(
        teleoperation(&gmr, &bad, &interface, 500.0),
        Err(ControlError::Dimension { .. })
    ));
    // an empty script is an error, not a panic
    assert!(matches!(
        teleoperation(&gmr, &OperatorScript::new(), &interface, 500.0),
        Err(ControlError::Input(InputError::InvalidParameter {
            name: "operator script samples",
            ..
        }))
    ));
    let e = teleoperation(&gmr, &script.clone().damping(-1.0), &interface, 500.0).unwrap_err();
    assert!(
        matches!(
            e,
            ControlError::Input(InputError::InvalidParameter {
                name: "OperatorScript",
                ..
            })
        ),
        "{e}"
    );
}
