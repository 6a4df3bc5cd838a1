//! The law suite on small manifolds written here, with no plugin: R^n, the
//! circle and the plane in a turning frame pass it; flawed versions are
//! rejected, and the case reported is the small one proptest shrinks to, not
//! the random one that first failed. The suite over the plugins is in
//! `crates/conformance/tests/laws.rs`.

use std::f64::consts::PI;

use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::TestRunner;
use rand_distr::StandardNormal;
use riepbd_manifold_core::laws::{
    Case, CaseKind, LawConfig, LawViolation, check_all, random_cases,
};
use riepbd_manifold_core::numeric::norm;
use riepbd_manifold_core::rand::{Rng, RngExt};
use riepbd_manifold_core::{Arg, Kind, Manifold, ManifoldError, ManifoldExt, tol, validate};
use serde::{Deserialize, Serialize};

/// The relative error of the flawed maps: a thousand times the default
/// tolerance of the laws at unit norm.
const FLAW: f64 = 1e-3;
/// ‖v‖ beyond which the exponential of [`Flaw::LongExpOvershoots`] is wrong.
const EXP_THRESHOLD: f64 = 1.5;
/// dist(x, y) beyond which the transport of [`Flaw::FarTransportShrinks`] is wrong.
const TRANSPORT_THRESHOLD: f64 = 1.0;

/// What is wrong with a [`Flat`] space.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
enum Flaw {
    /// Exp_x(v) = x + (1 + FLAW) v once ‖v‖ > [`EXP_THRESHOLD`].
    LongExpOvershoots,
    /// Γ v = (1 − FLAW) v once dist(x, y) > [`TRANSPORT_THRESHOLD`].
    FarTransportShrinks,
    /// Log_x(y) = (1 + FLAW)(y − x) at every distance.
    LogOvershoots,
}

/// R^n: Exp_x(v) = x + v, Log_x(y) = y − x, the identity transport; or one
/// of them flawed.
#[derive(Debug, Serialize, Deserialize)]
struct Flat {
    n: usize,
    flaw: Option<Flaw>,
}

impl Flat {
    fn new(n: usize) -> Self {
        Flat { n, flaw: None }
    }

    fn flawed(n: usize, flaw: Flaw) -> Self {
        Flat {
            n,
            flaw: Some(flaw),
        }
    }

    fn factor(&self, flaw: Flaw, beyond: bool, factor: f64) -> f64 {
        if self.flaw == Some(flaw) && beyond {
            factor
        } else {
            1.0
        }
    }
}

fn difference(x: &[f64], y: &[f64]) -> Vec<f64> {
    y.iter().zip(x).map(|(b, a)| b - a).collect()
}

/// Checks `out` has `len` numbers.
fn output(m: &dyn Manifold, len: usize, out: &[f64]) -> Result<(), ManifoldError> {
    validate::length(m, Arg::Output, len, out.len())
}

/// The manifolds of this file: how each checks a point given as `arg`, and
/// with it all the inputs of a call.
trait Points: Manifold {
    fn point(&self, arg: Arg, x: &[f64]) -> Result<(), ManifoldError>;

    /// Checks the base point, the target (if any) and the tangent (if any).
    fn inputs(&self, x: &[f64], y: Option<&[f64]>, v: Option<&[f64]>) -> Result<(), ManifoldError> {
        self.point(Arg::Base, x)?;
        if let Some(y) = y {
            self.point(Arg::Target, y)?;
        }
        if let Some(v) = v {
            validate::tangent(self, v)?;
        }
        Ok(())
    }
}

impl Points for Flat {
    fn point(&self, arg: Arg, x: &[f64]) -> Result<(), ManifoldError> {
        validate::coordinates(self, arg, x)
    }
}

impl Points for Circle {
    fn point(&self, arg: Arg, x: &[f64]) -> Result<(), ManifoldError> {
        validate::unit_vector(self, arg, x, tol::POINT)
    }
}

impl Points for TurningFrame {
    fn point(&self, arg: Arg, x: &[f64]) -> Result<(), ManifoldError> {
        validate::coordinates(self, arg, x)
    }
}

fn finite_or_overflow(m: &dyn Manifold, out: &[f64]) -> Result<(), ManifoldError> {
    if out.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(ManifoldError::Overflow {
            manifold: m.label(),
            operation: "exp",
        })
    }
}

#[typetag::serde(name = "core_test_flat")]
impl Manifold for Flat {
    fn dim(&self) -> usize {
        self.n
    }
    fn ambient_dim(&self) -> usize {
        self.n
    }
    fn label(&self) -> String {
        match self.flaw {
            None => format!("flat R^{}", self.n),
            Some(flaw) => format!("flat R^{} with the flaw {flaw:?}", self.n),
        }
    }
    fn origin(&self) -> Vec<f64> {
        vec![0.0; self.n]
    }
    fn injectivity_radius(&self) -> f64 {
        f64::INFINITY
    }
    fn is_flat(&self) -> bool {
        true
    }
    fn kind(&self) -> Option<Kind> {
        // A flawed space is not the standard R^n.
        self.flaw.is_none().then_some(Kind::Euclidean(self.n))
    }
    fn check(&self, x: &[f64]) -> Result<(), ManifoldError> {
        self.point(Arg::Base, x)
    }
    fn project(&self, x: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.check(x)?;
        output(self, self.n, out)?;
        out.copy_from_slice(x);
        Ok(())
    }
    fn exp_into(&self, x: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.inputs(x, None, Some(v))?;
        output(self, self.n, out)?;
        let s = self.factor(Flaw::LongExpOvershoots, norm(v) > EXP_THRESHOLD, 1.0 + FLAW);
        for ((o, a), b) in out.iter_mut().zip(x).zip(v) {
            *o = a + s * b;
        }
        finite_or_overflow(self, out)
    }
    fn log_into(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.inputs(x, Some(y), None)?;
        output(self, self.n, out)?;
        let s = self.factor(Flaw::LogOvershoots, true, 1.0 + FLAW);
        for (o, d) in out.iter_mut().zip(difference(x, y)) {
            *o = s * d;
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
        self.inputs(x, Some(y), Some(v))?;
        output(self, self.n, out)?;
        let far = norm(&difference(x, y)) > TRANSPORT_THRESHOLD;
        let s = self.factor(Flaw::FarTransportShrinks, far, 1.0 - FLAW);
        for (o, c) in out.iter_mut().zip(v) {
            *o = s * c;
        }
        Ok(())
    }
    fn random_point(&self, rng: &mut dyn Rng, out: &mut [f64]) -> Result<(), ManifoldError> {
        output(self, self.n, out)?;
        for o in out.iter_mut() {
            *o = rng.sample(StandardNormal);
        }
        Ok(())
    }
}

/// The unit circle S¹ ⊂ R²: a point (cos θ, sin θ), a tangent coordinate t
/// along (−sin θ, cos θ); Exp turns by t, Log is the signed angle in (−π, π),
/// transport is the identity (the circle is flat), the cut locus of x is −x.
#[derive(Debug, Serialize, Deserialize)]
struct Circle;

impl Circle {
    /// The signed angle from `x` to `y`, in [−π, π].
    fn angle(x: &[f64], y: &[f64]) -> f64 {
        let cross = x[0] * y[1] - x[1] * y[0];
        let dot = x[0] * y[0] + x[1] * y[1];
        cross.atan2(dot)
    }

    /// The angle from `x` to `y`, refused within [`tol::CUT_LOCUS`] of the antipode.
    fn angle_off_the_cut_locus(&self, x: &[f64], y: &[f64]) -> Result<f64, ManifoldError> {
        let a = Self::angle(x, y);
        if PI - a.abs() < tol::CUT_LOCUS {
            Err(ManifoldError::CutLocus {
                manifold: self.label(),
                distance: a.abs(),
                limit: PI,
                tol: tol::CUT_LOCUS,
            })
        } else {
            Ok(a)
        }
    }
}

#[typetag::serde(name = "core_test_circle")]
impl Manifold for Circle {
    fn dim(&self) -> usize {
        1
    }
    fn ambient_dim(&self) -> usize {
        2
    }
    fn label(&self) -> String {
        "circle".into()
    }
    fn origin(&self) -> Vec<f64> {
        vec![1.0, 0.0]
    }
    fn injectivity_radius(&self) -> f64 {
        PI
    }
    fn is_flat(&self) -> bool {
        true
    }
    fn check(&self, x: &[f64]) -> Result<(), ManifoldError> {
        self.point(Arg::Base, x)
    }
    fn project(&self, x: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        validate::coordinates(self, Arg::Base, x)?;
        output(self, 2, out)?;
        let n = validate::nonzero_norm(self, Arg::Base, x)?;
        out[0] = x[0] / n;
        out[1] = x[1] / n;
        Ok(())
    }
    fn exp_into(&self, x: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.inputs(x, None, Some(v))?;
        output(self, 2, out)?;
        let (s, c) = v[0].sin_cos();
        out[0] = c * x[0] - s * x[1];
        out[1] = s * x[0] + c * x[1];
        Ok(())
    }
    fn log_into(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.inputs(x, Some(y), None)?;
        output(self, 1, out)?;
        out[0] = self.angle_off_the_cut_locus(x, y)?;
        Ok(())
    }
    fn dist(&self, x: &[f64], y: &[f64]) -> Result<f64, ManifoldError> {
        self.inputs(x, Some(y), None)?;
        Ok(Self::angle(x, y).abs())
    }
    fn transport_into(
        &self,
        x: &[f64],
        y: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        self.inputs(x, Some(y), Some(v))?;
        output(self, 1, out)?;
        self.angle_off_the_cut_locus(x, y)?;
        out[0] = v[0];
        Ok(())
    }
    fn random_point(&self, rng: &mut dyn Rng, out: &mut [f64]) -> Result<(), ManifoldError> {
        output(self, 2, out)?;
        let (s, c) = rng.random_range(-PI..PI).sin_cos();
        out[0] = c;
        out[1] = s;
        Ok(())
    }
}

/// The plane R² with the tangent frame turned by the angle x₀ at x: the
/// coordinates c of a tangent at x are the vector R(x₀) c. Exp_x(c) =
/// x + R(x₀) c, Log_x(y) = R(x₀)ᵀ(y − x), and transport keeps the vector, so
/// in coordinates Γ_{x→y} = R(y₀)ᵀ R(x₀) = R(x₀ − y₀): the space is flat but
/// its transport is not the identity. `claims_flat` says otherwise.
#[derive(Debug, Serialize, Deserialize)]
struct TurningFrame {
    claims_flat: bool,
}

/// R(θ) c.
fn turn(theta: f64, c: &[f64]) -> [f64; 2] {
    let (s, k) = theta.sin_cos();
    [k * c[0] - s * c[1], s * c[0] + k * c[1]]
}

#[typetag::serde(name = "core_test_turning_frame")]
impl Manifold for TurningFrame {
    fn dim(&self) -> usize {
        2
    }
    fn ambient_dim(&self) -> usize {
        2
    }
    fn label(&self) -> String {
        "plane in a turning frame".into()
    }
    fn origin(&self) -> Vec<f64> {
        vec![0.0; 2]
    }
    fn injectivity_radius(&self) -> f64 {
        f64::INFINITY
    }
    fn is_flat(&self) -> bool {
        self.claims_flat
    }
    fn check(&self, x: &[f64]) -> Result<(), ManifoldError> {
        self.point(Arg::Base, x)
    }
    fn project(&self, x: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.check(x)?;
        output(self, 2, out)?;
        out.copy_from_slice(x);
        Ok(())
    }
    fn exp_into(&self, x: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.inputs(x, None, Some(v))?;
        output(self, 2, out)?;
        let step = turn(x[0], v);
        out[0] = x[0] + step[0];
        out[1] = x[1] + step[1];
        finite_or_overflow(self, out)
    }
    fn log_into(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.inputs(x, Some(y), None)?;
        output(self, 2, out)?;
        out.copy_from_slice(&turn(-x[0], &difference(x, y)));
        Ok(())
    }
    fn transport_into(
        &self,
        x: &[f64],
        y: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        self.inputs(x, Some(y), Some(v))?;
        output(self, 2, out)?;
        out.copy_from_slice(&turn(x[0] - y[0], v));
        Ok(())
    }
    fn random_point(&self, rng: &mut dyn Rng, out: &mut [f64]) -> Result<(), ManifoldError> {
        output(self, 2, out)?;
        for o in out.iter_mut() {
            *o = rng.sample(StandardNormal);
        }
        Ok(())
    }
}

fn pass(m: &dyn Manifold, cfg: &LawConfig) {
    let report = check_all(m, cfg).unwrap_or_else(|v| panic!("{v}"));
    assert_eq!(report.random_cases, cfg.cases);
    assert_eq!(report.edge_cases, cfg.edge_cases.len());
}

/// The violation `m` must give, with its (shrunk) case.
fn rejected(m: &dyn Manifold) -> (LawViolation, Case) {
    let e = check_all(m, &LawConfig::default()).expect_err("the flaw is found");
    let case = *e.case.clone().unwrap_or_else(|| panic!("no case: {e}"));
    (e, case)
}

#[test]
fn flat_spaces_pass_the_laws() {
    for n in [1, 3] {
        let m = Flat::new(n);
        let cfg = LawConfig::new().edge_cases(vec![Case::new(
            "far apart",
            m.origin(),
            vec![1e6; n],
            vec![-3.0; n],
        )]);
        pass(&m, &cfg);
    }
}

#[test]
fn the_circle_passes_the_laws_up_to_its_cut_locus() {
    let near_antipode = Circle.exp(&[1.0, 0.0], &[PI - 1e-7]).unwrap();
    let cfg = LawConfig::new().edge_cases(vec![
        Case::new("antipodes", vec![1.0, 0.0], vec![-1.0, 0.0], vec![0.5]),
        Case::new(
            "just inside the cut locus",
            vec![1.0, 0.0],
            near_antipode,
            vec![-(PI - 1e-7)],
        ),
    ]);
    pass(&Circle, &cfg);
}

#[test]
fn a_turning_frame_passes_the_laws_and_its_false_claim_of_flatness_is_caught() {
    pass(&TurningFrame { claims_flat: false }, &LawConfig::default());
    let (e, _) = rejected(&TurningFrame { claims_flat: true });
    assert_eq!(e.law, "flat_transport", "{e}");
}

#[test]
fn a_law_broken_beyond_a_tangent_norm_is_reported_just_past_it() {
    let (e, case) = rejected(&Flat::flawed(2, Flaw::LongExpOvershoots));
    assert_eq!(e.law, "log_exp", "{e}");
    let nv = norm(&case.v);
    // The first failure was a random ‖v‖ in (1.5, 2.85); shrinking finds the
    // threshold to the resolution of the magnitudes (2.85 × 2⁻³²).
    assert!(
        nv > EXP_THRESHOLD && nv < EXP_THRESHOLD + 1e-8,
        "|v| = {nv}: {e}"
    );
    // What the failure does not need has shrunk to its smallest value.
    let d = Flat::new(2).dist(&case.x, &case.y).unwrap();
    assert!(d <= 1.1e-12, "dist = {d:e}: {e}");
    assert_eq!(norm(&case.w), 0.0, "{e}");
    assert!(case.label.contains("1e-11 apart"), "{}", case.label);
    assert!(case.label.contains("shrunk"), "{}", case.label);
}

#[test]
fn a_law_broken_beyond_a_distance_is_reported_just_past_it() {
    let (e, case) = rejected(&Flat::flawed(2, Flaw::FarTransportShrinks));
    assert_eq!(e.law, "transport_log", "{e}");
    let d = Flat::new(2).dist(&case.x, &case.y).unwrap();
    assert!(
        d > TRANSPORT_THRESHOLD && d < TRANSPORT_THRESHOLD + 1e-8,
        "dist = {d}: {e}"
    );
    assert_eq!((norm(&case.v), norm(&case.w)), (0.0, 0.0), "{e}");
    assert!(
        case.label.contains("inside the injectivity radius"),
        "{}",
        case.label
    );
}

#[test]
fn a_law_broken_at_every_norm_is_reported_near_zero() {
    let (e, case) = rejected(&Flat::flawed(2, Flaw::LogOvershoots));
    // The relative error FLAW passes the tolerance 1e-9 once ‖v‖ is about
    // 1e-6: that is where the case ends, not at a random ‖v‖ of order 1.
    let nv = norm(&case.v);
    assert!(nv > 1e-7 && nv < 1e-5, "|v| = {nv:e}: {e}");
    let d = Flat::new(2).dist(&case.x, &case.y).unwrap();
    assert!(d < 1e-11, "dist = {d:e}: {e}");
    assert_eq!(norm(&case.w), 0.0, "{e}");
}

#[test]
fn the_same_seed_checks_and_reports_the_same_cases() {
    let m = Flat::flawed(2, Flaw::LongExpOvershoots);
    let (_, a) = rejected(&m);
    let (_, b) = rejected(&m);
    assert_eq!(a, b);
    let cfg = LawConfig::new().seed(7);
    let c = check_all(&m, &cfg).unwrap_err().case.unwrap();
    assert_ne!(c.x, a.x, "another seed, other cases");
}

#[test]
fn every_kind_of_case_lies_where_it_says() {
    let cfg = LawConfig::default();
    let mut runner = TestRunner::deterministic();
    for (m, inj) in [
        (&Circle as &dyn Manifold, PI),
        (&Flat::new(3), f64::INFINITY),
    ] {
        let reach = inj.min(cfg.max_tangent_norm);
        let far = if inj.is_finite() {
            inj
        } else {
            cfg.max_tangent_norm
        };
        for kind in CaseKind::ALL {
            let strategy = random_cases(m, &cfg, kind);
            for _ in 0..50 {
                let case = strategy.new_tree(&mut runner).unwrap().current().unwrap();
                let d = m.dist(&case.x, &case.y).unwrap();
                let (lo, hi) = match kind {
                    CaseKind::Close => (1e-12, 1e-11),
                    CaseKind::Inside => (0.0, 0.95 * reach),
                    CaseKind::NearCutLocus => (0.99 * far, 0.999 * far),
                    CaseKind::GeneralPosition => (0.0, f64::INFINITY),
                };
                let slack = 1e-12 * (1.0 + hi.min(10.0));
                assert!(
                    d >= lo - slack && d <= hi + slack,
                    "{}: {kind}: dist {d}",
                    m.label()
                );
                assert!(norm(&case.v) <= 0.95 * reach + 1e-12, "{}", case.label);
                m.check(&case.x).unwrap();
                m.check(&case.y).unwrap();
            }
        }
    }
}

#[test]
fn the_circle_says_where_its_cut_locus_is() {
    let e = Circle.log(&[1.0, 0.0], &[-1.0, 0.0]).unwrap_err();
    assert!(matches!(e, ManifoldError::CutLocus { .. }), "{e}");
    assert_eq!(Circle.dist(&[1.0, 0.0], &[-1.0, 0.0]).unwrap(), PI);
}
