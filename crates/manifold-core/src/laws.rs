//! The laws every [`Manifold`] must satisfy, as a reusable property-test suite
//! (feature `laws`).
//!
//! A plugin author runs the whole suite on a new manifold in one call. Here
//! `Line` is R¹ written as a plugin (its impl is hidden; `docs/adding-a-manifold.md`
//! walks through one):
//!
//! ```
//! use riepbd_manifold_core::laws::{LawConfig, check_all};
//! # use riepbd_manifold_core::rand::{Rng, RngExt};
//! # use riepbd_manifold_core::{Arg, Manifold, ManifoldError, validate};
//! # #[derive(Debug, serde::Serialize, serde::Deserialize)]
//! # struct Line;
//! # #[typetag::serde(name = "doc_law_line")]
//! # impl Manifold for Line {
//! #     fn dim(&self) -> usize { 1 }
//! #     fn ambient_dim(&self) -> usize { 1 }
//! #     fn label(&self) -> String { "line".into() }
//! #     fn origin(&self) -> Vec<f64> { vec![0.0] }
//! #     fn injectivity_radius(&self) -> f64 { f64::INFINITY }
//! #     fn is_flat(&self) -> bool { true }
//! #     fn check(&self, x: &[f64]) -> Result<(), ManifoldError> {
//! #         validate::coordinates(self, Arg::Base, x)
//! #     }
//! #     fn project(&self, x: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
//! #         self.check(x)?;
//! #         validate::length(self, Arg::Output, 1, out.len())?;
//! #         out.copy_from_slice(x);
//! #         Ok(())
//! #     }
//! #     fn exp_into(&self, x: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
//! #         self.check(x)?;
//! #         validate::tangent(self, v)?;
//! #         validate::length(self, Arg::Output, 1, out.len())?;
//! #         out[0] = x[0] + v[0];
//! #         if !out[0].is_finite() {
//! #             return Err(ManifoldError::Overflow { manifold: self.label(), operation: "exp" });
//! #         }
//! #         Ok(())
//! #     }
//! #     fn log_into(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
//! #         self.check(x)?;
//! #         validate::coordinates(self, Arg::Target, y)?;
//! #         validate::length(self, Arg::Output, 1, out.len())?;
//! #         out[0] = y[0] - x[0];
//! #         Ok(())
//! #     }
//! #     fn transport_into(
//! #         &self, x: &[f64], y: &[f64], v: &[f64], out: &mut [f64],
//! #     ) -> Result<(), ManifoldError> {
//! #         self.check(x)?;
//! #         validate::coordinates(self, Arg::Target, y)?;
//! #         validate::tangent(self, v)?;
//! #         validate::length(self, Arg::Output, 1, out.len())?;
//! #         out.copy_from_slice(v);
//! #         Ok(())
//! #     }
//! #     fn random_point(&self, rng: &mut dyn Rng, out: &mut [f64]) -> Result<(), ManifoldError> {
//! #         validate::length(self, Arg::Output, 1, out.len())?;
//! #         out[0] = rng.random_range(-5.0..5.0);
//! #         Ok(())
//! #     }
//! # }
//! # fn main() {
//! let report = check_all(&Line, &LawConfig::default()).unwrap();
//! assert!(report.random_cases >= 256);
//! # }
//! ```
//!
//! # The laws
//!
//! For points x, y and tangent vectors v, w at x (Γ is parallel transport):
//!
//! | law | statement |
//! |---|---|
//! | `points_valid` | random points, Exp results and projections pass `check` |
//! | `exp_zero` | Exp_x(0) = x |
//! | `log_self` | Log_x(x) = 0 |
//! | `exp_log` | Exp_x(Log_x y) = y when dist(x, y) is inside the injectivity radius |
//! | `log_exp` | Log_x(Exp_x v) = v when ‖v‖ is inside the injectivity radius |
//! | `dist` | dist(x, y) = dist(y, x) = ‖Log_x y‖ |
//! | `transport_isometry` | ⟨Γv, Γw⟩ = ⟨v, w⟩ |
//! | `transport_log` | Γ_{x→y} Log_x y = −Log_y x |
//! | `transport_round_trip` | Γ_{y→x} Γ_{x→y} v = v, and Γ_{x→x} = id |
//! | `transport_matrix` | transport_matrix(x, y) v = Γ_{x→y} v |
//! | `flat_transport` | on a manifold that says it [is flat](crate::Manifold::is_flat), transport_matrix(x, y) = I |
//! | `ladder` | Γ_{x→y} v equals a pole ladder (or Schild's ladder) built from Exp and Log alone |
//! | `project` | projecting a point of the manifold leaves it in place |
//! | `bad_input` | NaN and wrongly sized inputs give structured errors, not panics |
//! | `batch` | the batched forms equal the per-point forms, broadcast base included, and name the failing row |
//! | `serde` | `Box<dyn Manifold>` round-trips through JSON unchanged and equal to the original |
//! | `kind` | a claimed [`Kind`](crate::Kind) has its dimensions and origin; a Euclidean one is flat with Exp_x(v) = x + v |
//!
//! The ladder law is the one that pins down the Levi-Civita connection: on a Lie
//! group in body coordinates, the identity map (the left-invariant connection)
//! satisfies every other transport law but is the wrong transport for S³ and
//! SO(3). The pole ladder is exact in one rung on symmetric spaces (R^n, S^n,
//! SO(3), the unit quaternions, SPD with the affine-invariant metric, and their
//! products; Pennec 2018), so it is compared at the identity tolerance; for other
//! manifolds choose [`Ladder::Schild`], which converges like 1/n in n rungs.
//!
//! Random cases are proptest strategies ([`random_cases`]) run by a runner
//! with a fixed seed, so every run checks the same cases: a quarter each of
//! pairs 1e-11 apart, pairs at a random distance inside the injectivity radius,
//! pairs close to the cut locus and points in general position
//! ([`CaseKind`]). The strategies generate the case itself (a point, tangent
//! norms, the offset of the second point), so a failure is shrunk to a small
//! case: the smallest tangent norm or distance that still breaks the law.
//! Curated edge cases (identity, near-π angles, antipodes, ill-conditioned
//! matrices) are passed in [`LawConfig::edge_cases`].

use std::fmt;

use proptest::prelude::{Strategy, any};
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestError, TestRng, TestRunner};
use rand::SeedableRng;
use rand::rngs::StdRng;

use crate::numeric::{dot, norm};
use crate::{Batch, BatchMut, Manifold, ManifoldError, ManifoldExt};

/// How the `ladder` law rebuilds parallel transport from Exp and Log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ladder {
    /// One rung of the pole ladder, exact on symmetric spaces; compared at
    /// [`LawConfig::tol`].
    Pole,
    /// Schild's ladder with `rungs` rungs along the geodesic, for manifolds that
    /// are not symmetric spaces; compared at `tol`, which must allow for its
    /// first-order error.
    Schild {
        /// Number of rungs.
        rungs: usize,
        /// Tolerance of the comparison.
        tol: f64,
    },
}

/// One test case: two points and two tangent vectors at the first.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Where the case comes from (a seed or the name of a curated case).
    pub label: String,
    /// The base point.
    pub x: Vec<f64>,
    /// The second point.
    pub y: Vec<f64>,
    /// A tangent vector at `x`.
    pub v: Vec<f64>,
    /// A second tangent vector at `x`.
    pub w: Vec<f64>,
}

impl Case {
    /// A curated case: `v` doubles as the second tangent vector.
    #[must_use]
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, v: Vec<f64>) -> Self {
        Self {
            label: label.into(),
            w: v.iter().rev().copied().collect(),
            x,
            y,
            v,
        }
    }
}

/// Settings of [`check_all`].
///
/// ```
/// use riepbd_manifold_core::laws::{LawConfig, Ladder};
///
/// let cfg = LawConfig::new().cases(32).ladder(Ladder::Schild { rungs: 200, tol: 5e-2 });
/// assert_eq!((cfg.cases, cfg.tol), (32, 1e-9));
/// ```
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct LawConfig {
    /// Random cases (default 256, or `PROPTEST_CASES` if that is larger).
    pub cases: u32,
    /// Tolerance of the identities, relative to 1 + the size of the compared
    /// quantities (default 1e-9).
    pub tol: f64,
    /// Largest tangent norm drawn on manifolds with an infinite injectivity
    /// radius (default 3).
    pub max_tangent_norm: f64,
    /// How the ladder law rebuilds transport (default [`Ladder::Pole`]).
    pub ladder: Ladder,
    /// Curated cases checked before the random ones.
    pub edge_cases: Vec<Case>,
    /// Seed of the case generator.
    pub seed: u64,
}

impl Default for LawConfig {
    fn default() -> Self {
        let env_cases = std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(0);
        Self {
            cases: 256u32.max(env_cases),
            tol: 1e-9,
            max_tangent_norm: 3.0,
            ladder: Ladder::Pole,
            edge_cases: Vec::new(),
            seed: 0x5eed_1a75,
        }
    }
}

crate::option_setters!(LawConfig {
    cases: u32,
    tol: f64,
    max_tangent_norm: f64,
    ladder: Ladder,
    edge_cases: Vec<Case>,
    seed: u64,
});

/// A broken law, with the case that breaks it.
#[derive(Debug, Clone)]
pub struct LawViolation {
    /// The law's name (see the module table).
    pub law: &'static str,
    /// Label of the manifold.
    pub manifold: String,
    /// What was observed.
    pub detail: String,
    /// The failing case, when there is one.
    pub case: Option<Box<Case>>,
}

impl fmt::Display for LawViolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} breaks the law `{}`: {}",
            self.manifold, self.law, self.detail
        )?;
        if let Some(c) = &self.case {
            write!(
                f,
                "\n  case {}:\n    x = {:?}\n    y = {:?}\n    v = {:?}\n    w = {:?}",
                c.label, c.x, c.y, c.v, c.w
            )?;
        }
        Ok(())
    }
}

impl std::error::Error for LawViolation {}

/// What [`check_all`] verified.
#[derive(Debug, Clone, PartialEq)]
pub struct LawReport {
    /// Label of the manifold.
    pub manifold: String,
    /// Random cases checked.
    pub random_cases: u32,
    /// Curated cases checked.
    pub edge_cases: usize,
}

/// Runs every law on `m`: serde, kind, bad input, the curated cases,
/// `cfg.cases` random cases (a quarter of each [`CaseKind`]), and the batch
/// laws.
///
/// The random cases come from [`random_cases`] under a proptest runner seeded
/// by [`LawConfig::seed`], so every run checks the same cases. A failing case
/// is shrunk before it is reported: its tangent norms and the offset of its
/// second point move towards their smallest values while the law still fails,
/// so the violation names a case at the edge of the failure (just past a
/// threshold norm, or near zero), not the random one that first broke it.
///
/// # Errors
/// The first [`LawViolation`] found.
pub fn check_all(m: &dyn Manifold, cfg: &LawConfig) -> Result<LawReport, LawViolation> {
    check_serde(m)?;
    check_kind(m)?;
    // Fixed cases for the laws that take a given case: drawn from the same
    // strategies by a runner of their own, so they do not depend on `cases`.
    let mut fixed = runner(cfg.seed, 0, 0);
    let first = draw(m, cfg, CaseKind::Inside, &mut fixed)?;
    check_bad_input(m, &first)?;
    for case in &cfg.edge_cases {
        check_case(m, case, cfg)?;
    }
    for (stream, kind) in (1..).zip(CaseKind::ALL) {
        let cases = kind.share(cfg.cases);
        if cases == 0 {
            continue;
        }
        let outcome = runner(cfg.seed, stream, cases).run(&random_cases(m, cfg, kind), |case| {
            let case = case.map_err(|e| TestCaseError::fail(setup_failure(m, &e).to_string()))?;
            check_case(m, &case, cfg).map_err(|v| TestCaseError::fail(v.to_string()))
        });
        match outcome {
            Ok(()) => {}
            // The value is the smallest failing case: check it again for the
            // structured violation.
            Err(TestError::Fail(reason, Ok(mut case))) => {
                case.label = format!("{} (shrunk by proptest)", case.label);
                return Err(check_case(m, &case, cfg)
                    .err()
                    .unwrap_or_else(|| violation(m, "proptest", reason.to_string(), Some(&case))));
            }
            Err(TestError::Fail(_, Err(e))) => return Err(setup_failure(m, &e)),
            Err(TestError::Abort(reason)) => {
                return Err(violation(m, "proptest", reason.to_string(), None));
            }
        }
    }
    // Two cases of each kind for the batch law.
    let batch = CaseKind::ALL
        .iter()
        .flat_map(|&kind| [kind, kind])
        .map(|kind| draw(m, cfg, kind, &mut fixed))
        .collect::<Result<Vec<Case>, _>>()?;
    check_batch(m, &batch, cfg)?;
    Ok(LawReport {
        manifold: m.label(),
        random_cases: cfg.cases,
        edge_cases: cfg.edge_cases.len(),
    })
}

/// Shrink steps allowed per failure: enough for a binary search over each
/// of the three 32-bit magnitudes of a case, with room to spare. Shrinking
/// only runs after a failure, so it costs nothing while the laws hold.
const MAX_SHRINK_ITERS: u32 = 1024;

/// A deterministic runner of `cases` cases: `stream` separates the runners of
/// one [`check_all`] (the fixed cases, then one per [`CaseKind`]).
fn runner(seed: u64, stream: u64, cases: u32) -> TestRunner {
    let mut key = [0u8; 32];
    for (i, word) in [seed, stream, 0x9e37_79b9_7f4a_7c15, 0x5851_f42d_4c95_7f2d]
        .into_iter()
        .enumerate()
    {
        key[8 * i..8 * (i + 1)].copy_from_slice(&word.to_le_bytes());
    }
    TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            max_shrink_iters: MAX_SHRINK_ITERS,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &key),
    )
}

/// One case of `kind`, drawn (not shrunk) by `runner`.
fn draw(
    m: &dyn Manifold,
    cfg: &LawConfig,
    kind: CaseKind,
    runner: &mut TestRunner,
) -> Result<Case, LawViolation> {
    let tree = random_cases(m, cfg, kind)
        .new_tree(runner)
        .map_err(|reason| violation(m, "proptest", reason.to_string(), None))?;
    tree.current().map_err(|e| setup_failure(m, &e))
}

fn violation(
    m: &dyn Manifold,
    law: &'static str,
    detail: String,
    case: Option<&Case>,
) -> LawViolation {
    LawViolation {
        law,
        manifold: m.label(),
        detail,
        case: case.map(|c| Box::new(c.clone())),
    }
}

fn setup_failure(m: &dyn Manifold, e: &ManifoldError) -> LawViolation {
    violation(
        m,
        "points_valid",
        format!("building a random case failed: {e}"),
        None,
    )
}

fn scaled(v: &[f64], length: f64) -> Vec<f64> {
    let n = norm(v);
    if n == 0.0 {
        v.to_vec()
    } else {
        v.iter().map(|c| c * length / n).collect()
    }
}

/// Where the second point `y` of a random case lies relative to `x`; the
/// random cases of [`check_all`] are a quarter of each, in this order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CaseKind {
    /// 1e-12 to 1e-11 apart: the small-angle branches of Exp, Log and transport.
    Close,
    /// At a distance from 0 to 0.95 × the reach (the injectivity radius capped
    /// at [`LawConfig::max_tangent_norm`]).
    Inside,
    /// At 0.99 to 0.999 × the injectivity radius, or as far as
    /// [`LawConfig::max_tangent_norm`] when it is infinite.
    NearCutLocus,
    /// An independent random point: anywhere, the cut locus included.
    GeneralPosition,
}

impl CaseKind {
    /// Every kind, in the order [`check_all`] runs them: the small offsets
    /// first, so that a law broken by any offset fails, and is shrunk, where
    /// the offset can shrink.
    pub const ALL: [CaseKind; 4] = [
        CaseKind::Close,
        CaseKind::Inside,
        CaseKind::NearCutLocus,
        CaseKind::GeneralPosition,
    ];

    /// This kind's share of `cases` random cases: a quarter, the remainder
    /// going to the first kinds.
    fn share(self, cases: u32) -> u32 {
        let index = CaseKind::ALL.iter().position(|&k| k == self).unwrap_or(0) as u32;
        cases / 4 + u32::from(index < cases % 4)
    }

    /// The length of the offset Log_x y at `fraction` ∈ [0, 1] of its range,
    /// or `None` for an independent point.
    fn offset(self, reach: Reach, fraction: f64) -> Option<f64> {
        match self {
            CaseKind::Close => Some(1e-11 * (0.1 + 0.9 * fraction)),
            CaseKind::Inside => Some(0.95 * reach.tangent * fraction),
            CaseKind::NearCutLocus => Some(reach.far * (0.99 + 0.009 * fraction)),
            CaseKind::GeneralPosition => None,
        }
    }
}

/// The lengths the random cases of a manifold scale to.
#[derive(Debug, Clone, Copy)]
struct Reach {
    /// The injectivity radius capped at [`LawConfig::max_tangent_norm`].
    tangent: f64,
    /// The injectivity radius, or [`LawConfig::max_tangent_norm`] when it is
    /// infinite.
    far: f64,
}

impl Reach {
    fn of(m: &dyn Manifold, cfg: &LawConfig) -> Self {
        let inj = m.injectivity_radius();
        Reach {
            tangent: inj.min(cfg.max_tangent_norm),
            far: if inj.is_finite() {
                inj
            } else {
                cfg.max_tangent_norm
            },
        }
    }
}

impl fmt::Display for CaseKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            CaseKind::Close => "1e-11 apart",
            CaseKind::Inside => "inside the injectivity radius",
            CaseKind::NearCutLocus => "near the cut locus",
            CaseKind::GeneralPosition => "in general position",
        })
    }
}

/// A magnitude as a shrinkable integer: proptest shrinks integers by binary
/// search towards 0, so a failure that needs a large enough norm shrinks to
/// the smallest failing one (to 2⁻³² of its range). Its float ranges only
/// try their lower end once, which would leave a threshold unfound.
fn magnitude() -> impl Strategy<Value = u32> {
    any::<u32>()
}

fn fraction(steps: u32) -> f64 {
    f64::from(steps) / f64::from(u32::MAX)
}

/// The random cases of `kind` on `m`, as a proptest strategy.
///
/// A case is built from a seed, which does not shrink, and three magnitudes,
/// which do: the seed draws `x` ([`Manifold::random_point`]) and the
/// directions of `v`, `w` and of the offset of `y` (isotropic,
/// [`Manifold::random_tangent`]); then `y` = Exp_x(offset) at the kind's
/// distance (an independent random point in general position),
/// ‖v‖ ∈ [0, 0.95 × reach] and `w` the standard normal direction times a
/// factor in [0, 1]. Shrinking moves the offset to the low end of its range
/// and the tangent norms to 0.
///
/// The value is an error when `m` fails on its own random points or tangents.
pub fn random_cases<'a>(
    m: &'a dyn Manifold,
    cfg: &LawConfig,
    kind: CaseKind,
) -> impl Strategy<Value = Result<Case, ManifoldError>> + 'a {
    let reach = Reach::of(m, cfg);
    (
        any::<u64>().no_shrink(),
        magnitude(),
        magnitude(),
        magnitude(),
    )
        .prop_map(move |(seed, offset, v, w)| {
            build_case(
                m,
                reach,
                kind,
                seed,
                [fraction(offset), fraction(v), fraction(w)],
            )
        })
}

/// The case of `seed` with the magnitudes `[offset, v, w]` as fractions of
/// their ranges (see [`random_cases`]).
fn build_case(
    m: &dyn Manifold,
    reach: Reach,
    kind: CaseKind,
    seed: u64,
    [offset, v_norm, w_scale]: [f64; 3],
) -> Result<Case, ManifoldError> {
    let mut rng = StdRng::seed_from_u64(seed);
    // Every draw is made whatever the kind, so that the seed gives the same
    // x and directions to every kind.
    let x = m.sample_point(&mut rng)?;
    let towards_y = m.sample_tangent(&x, &mut rng)?;
    let independent = m.sample_point(&mut rng)?;
    let v = m.sample_tangent(&x, &mut rng)?;
    let w = m.sample_tangent(&x, &mut rng)?;
    let (y, apart) = match kind.offset(reach, offset) {
        Some(length) => (
            m.exp(&x, &scaled(&towards_y, length))?,
            format!("|Log_x y| = {length:.6e}"),
        ),
        None => (independent, "y independent".to_string()),
    };
    let v = scaled(&v, 0.95 * reach.tangent * v_norm);
    let w: Vec<f64> = w.iter().map(|c| c * w_scale).collect();
    Ok(Case {
        label: format!(
            "random, {kind}, seed {seed:#018x}: {apart}, |v| = {:.6e}, |w| = {:.6e}",
            norm(&v),
            norm(&w)
        ),
        x,
        y,
        v,
        w,
    })
}

/// Pairs closer than this to the injectivity radius skip the laws that need a
/// unique geodesic: ten times [`tol::CUT_LOCUS`](crate::tol::CUT_LOCUS), inside
/// which `log` is allowed to refuse.
const INSIDE_MARGIN: f64 = 10.0 * crate::tol::CUT_LOCUS;

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    let diff: f64 = a
        .iter()
        .zip(b)
        .map(|(p, q)| (p - q) * (p - q))
        .sum::<f64>()
        .sqrt();
    a.len() == b.len() && diff <= tol * (1.0 + norm(a).max(norm(b)))
}

/// Runs the pointwise laws on one case.
///
/// # Errors
/// The first [`LawViolation`].
pub fn check_case(m: &dyn Manifold, case: &Case, cfg: &LawConfig) -> Result<(), LawViolation> {
    let tol = cfg.tol;
    let fail = |law: &'static str, detail: String| violation(m, law, detail, Some(case));
    let op = |law: &'static str| {
        move |e: ManifoldError| violation(m, law, format!("unexpected error: {e}"), Some(case))
    };
    let (x, y, v, w) = (&case.x, &case.y, &case.v, &case.w);
    let inj = m.injectivity_radius();
    let zero = vec![0.0; m.dim()];

    // points_valid
    m.check(x).map_err(op("points_valid"))?;
    m.check(y).map_err(op("points_valid"))?;
    let exp_v = m.exp(x, v).map_err(op("points_valid"))?;
    m.check(&exp_v).map_err(op("points_valid"))?;

    // exp_zero, log_self
    let e0 = m.exp(x, &zero).map_err(op("exp_zero"))?;
    let d0 = m.dist(&e0, x).map_err(op("exp_zero"))?;
    if d0 > tol {
        return Err(fail("exp_zero", format!("dist(Exp_x(0), x) = {d0:e}")));
    }
    let l0 = m.log(x, x).map_err(op("log_self"))?;
    if norm(&l0) > tol {
        return Err(fail("log_self", format!("|Log_x(x)| = {:e}", norm(&l0))));
    }

    // project
    let px = m.projected(x).map_err(op("project"))?;
    m.check(&px).map_err(op("project"))?;
    let dp = m.dist(&px, x).map_err(op("project"))?;
    if dp > tol {
        return Err(fail("project", format!("dist(project(x), x) = {dp:e}")));
    }

    // dist
    let d = m.dist(x, y).map_err(op("dist"))?;
    let inside = d < inj - INSIDE_MARGIN;
    if inside {
        let log_xy = m.log(x, y).map_err(op("exp_log"))?;
        let log_yx = m.log(y, x).map_err(op("dist"))?;
        let d_back = m.dist(y, x).map_err(op("dist"))?;
        if (d - d_back).abs() > tol * (1.0 + d) {
            return Err(fail(
                "dist",
                format!("dist(x, y) = {d} but dist(y, x) = {d_back}"),
            ));
        }
        if (d - norm(&log_xy)).abs() > tol * (1.0 + d) {
            return Err(fail(
                "dist",
                format!("dist(x, y) = {d} but |Log_x y| = {}", norm(&log_xy)),
            ));
        }

        // exp_log
        let back = m.exp(x, &log_xy).map_err(op("exp_log"))?;
        let err = m.dist(&back, y).map_err(op("exp_log"))?;
        if err > tol * (1.0 + d) {
            return Err(fail(
                "exp_log",
                format!("dist(Exp_x(Log_x y), y) = {err:e}"),
            ));
        }

        // transport_log
        let moved = m.transport(x, y, &log_xy).map_err(op("transport_log"))?;
        let minus: Vec<f64> = log_yx.iter().map(|c| -c).collect();
        if !close(&moved, &minus, tol) {
            return Err(fail(
                "transport_log",
                format!("Γ Log_x y = {moved:?} but −Log_y x = {minus:?}"),
            ));
        }

        // transport_isometry
        let tv = m.transport(x, y, v).map_err(op("transport_isometry"))?;
        let tw = m.transport(x, y, w).map_err(op("transport_isometry"))?;
        let (before, after) = (dot(v, w), dot(&tv, &tw));
        if (before - after).abs() > tol * (1.0 + norm(v) * norm(w)) {
            return Err(fail(
                "transport_isometry",
                format!("<v, w> = {before} but <Γv, Γw> = {after}"),
            ));
        }
        if (norm(v) - norm(&tv)).abs() > tol * (1.0 + norm(v)) {
            return Err(fail(
                "transport_isometry",
                format!("|v| = {} but |Γv| = {}", norm(v), norm(&tv)),
            ));
        }

        // transport_round_trip
        let round = m.transport(y, x, &tv).map_err(op("transport_round_trip"))?;
        if !close(&round, v, tol) {
            return Err(fail(
                "transport_round_trip",
                format!("Γ_(y→x) Γ_(x→y) v = {round:?}"),
            ));
        }

        // transport_matrix
        let g = m.transport_matrix(x, y).map_err(op("transport_matrix"))?;
        let dim = m.dim();
        let gv: Vec<f64> = (0..dim)
            .map(|i| dot(&g[i * dim..(i + 1) * dim], v))
            .collect();
        if !close(&gv, &tv, tol) {
            return Err(fail(
                "transport_matrix",
                format!("Γ v = {gv:?} but transport gives {tv:?}"),
            ));
        }
        if m.is_flat() {
            let identity: Vec<f64> = (0..dim * dim)
                .map(|k| f64::from(u8::from(k % (dim + 1) == 0)))
                .collect();
            if g != identity {
                return Err(fail(
                    "flat_transport",
                    format!("the manifold says it is flat, but Γ = {g:?}"),
                ));
            }
        }

        // ladder
        let (ladder, ladder_tol) = match cfg.ladder {
            Ladder::Pole => (pole_ladder(m, x, y, v, &log_xy), tol),
            Ladder::Schild { rungs, tol } => (schild_ladder(m, x, &log_xy, v, rungs), tol),
        };
        let ladder = ladder.map_err(op("ladder"))?;
        if !close(&ladder, &tv, ladder_tol) {
            return Err(fail(
                "ladder",
                format!("transport gives {tv:?} but the ladder gives {ladder:?}"),
            ));
        }
    }

    // transport to the same point is the identity
    let same = m.transport(x, x, v).map_err(op("transport_round_trip"))?;
    if !close(&same, v, tol) {
        return Err(fail(
            "transport_round_trip",
            format!("Γ_(x→x) v = {same:?} but v = {v:?}"),
        ));
    }

    // log_exp
    let nv = norm(v);
    if nv < inj - INSIDE_MARGIN {
        let back = m.log(x, &exp_v).map_err(op("log_exp"))?;
        if !close(&back, v, tol) {
            return Err(fail(
                "log_exp",
                format!("Log_x(Exp_x v) = {back:?} but v = {v:?}"),
            ));
        }
    }
    Ok(())
}

/// Transport rebuilt by one rung of the pole ladder: with m the midpoint of
/// x and y, the geodesic symmetry at m maps a = Exp_x(εv) to
/// a' = Exp_m(−Log_m a) = Exp_y(−εΓv), so Γv = −Log_y(a') / ε. Exact on
/// symmetric spaces whenever the points stay inside the injectivity radius.
///
/// # Errors
/// An Exp or Log failing on the way.
pub fn pole_ladder(
    m: &dyn Manifold,
    x: &[f64],
    y: &[f64],
    v: &[f64],
    log_xy: &[f64],
) -> Result<Vec<f64>, ManifoldError> {
    let nv = norm(v);
    if nv == 0.0 {
        return Ok(v.to_vec());
    }
    let half: Vec<f64> = log_xy.iter().map(|c| 0.5 * c).collect();
    let mid = m.exp(x, &half)?;
    let eps = (0.25 * m.injectivity_radius()).min(1.0) / nv;
    let a = m.exp(x, &v.iter().map(|c| eps * c).collect::<Vec<_>>())?;
    let to_a = m.log(&mid, &a)?;
    let reflected = m.exp(&mid, &to_a.iter().map(|c| -c).collect::<Vec<_>>())?;
    Ok(m.log(y, &reflected)?.iter().map(|c| -c / eps).collect())
}

/// Transport rebuilt by Schild's ladder with `rungs` rungs along the geodesic
/// from `x` with initial velocity `log_xy`: at each rung the parallelogram with
/// diagonals meeting at their midpoint carries the vector one step along. Its
/// error is of first order in the step and in ‖v‖.
///
/// # Errors
/// An Exp or Log failing on the way.
pub fn schild_ladder(
    m: &dyn Manifold,
    x: &[f64],
    log_xy: &[f64],
    v: &[f64],
    rungs: usize,
) -> Result<Vec<f64>, ManifoldError> {
    let nv = norm(v);
    let rungs = rungs.max(1);
    if nv == 0.0 {
        return Ok(v.to_vec());
    }
    // A short vector keeps the parallelograms small; the step size sets the rest.
    let eps = (0.25 * m.injectivity_radius()).min(1.0) / (nv * rungs as f64);
    let along = |k: usize| -> Result<Vec<f64>, ManifoldError> {
        let t = k as f64 / rungs as f64;
        m.exp(x, &log_xy.iter().map(|c| t * c).collect::<Vec<_>>())
    };
    let mut base = x.to_vec();
    let mut tip = m.exp(x, &v.iter().map(|c| eps * c).collect::<Vec<_>>())?;
    for k in 1..=rungs {
        let next = along(k)?;
        let to_next = m.log(&tip, &next)?;
        let mid = m.exp(&tip, &to_next.iter().map(|c| 0.5 * c).collect::<Vec<_>>())?;
        let to_mid = m.log(&base, &mid)?;
        tip = m.exp(&base, &to_mid.iter().map(|c| 2.0 * c).collect::<Vec<_>>())?;
        base = next;
    }
    Ok(m.log(&base, &tip)?.iter().map(|c| c / eps).collect())
}

/// The row index named by a batch error, through product-part wrappers.
#[must_use]
pub fn batch_row(e: &ManifoldError) -> Option<usize> {
    match e {
        ManifoldError::InBatch { index, .. } => Some(*index),
        ManifoldError::InPart { source, .. } => batch_row(source),
        _ => None,
    }
}

/// The bad-input law: NaN and wrongly sized arguments give the structured
/// errors [`ManifoldError::NonFinite`] and [`ManifoldError::WrongLength`].
///
/// # Errors
/// A [`LawViolation`] naming the call that accepted bad input or failed wrongly.
pub fn check_bad_input(m: &dyn Manifold, case: &Case) -> Result<(), LawViolation> {
    let fail = |detail: String| violation(m, "bad_input", detail, Some(case));
    let (x, y, v) = (&case.x, &case.y, &case.v);
    let mut nan_x = x.clone();
    nan_x[0] = f64::NAN;
    let mut inf_v = v.clone();
    inf_v[0] = f64::INFINITY;
    let short = &x[..x.len() - 1];
    let mut out_point = vec![0.0; m.ambient_dim()];
    let mut out_tangent = vec![0.0; m.dim()];

    let expect_nonfinite = |what: &str, r: Result<(), ManifoldError>| match r {
        Err(e) if matches!(e.root(), ManifoldError::NonFinite { .. }) => Ok(()),
        other => Err(fail(format!(
            "{what} returned {other:?}, expected a NonFinite error"
        ))),
    };
    let expect_length = |what: &str, r: Result<(), ManifoldError>| match r {
        Err(e) if matches!(e.root(), ManifoldError::WrongLength { .. }) => Ok(()),
        other => Err(fail(format!(
            "{what} returned {other:?}, expected a WrongLength error"
        ))),
    };
    expect_nonfinite("check(NaN point)", m.check(&nan_x))?;
    expect_nonfinite("exp(NaN point, v)", m.exp_into(&nan_x, v, &mut out_point))?;
    expect_nonfinite("exp(x, inf tangent)", m.exp_into(x, &inf_v, &mut out_point))?;
    expect_nonfinite("log(x, NaN point)", m.log_into(x, &nan_x, &mut out_tangent))?;
    expect_nonfinite(
        "transport(x, y, inf tangent)",
        m.transport_into(x, y, &inf_v, &mut out_tangent),
    )?;
    expect_length("check(short point)", m.check(short))?;
    expect_length(
        "log(x, short point)",
        m.log_into(x, short, &mut out_tangent),
    )?;
    expect_length(
        "exp(x, v) into a short buffer",
        m.exp_into(x, v, &mut out_point[1..]),
    )?;
    expect_length(
        "exp(x, short tangent)",
        m.exp_into(x, &v[1..], &mut out_point),
    )?;
    expect_length("project(short point)", m.project(short, &mut out_point))?;
    Ok(())
}

/// The batch law: batched Exp, Log and transport equal the per-point calls on
/// contiguous and broadcast batches, and a bad row is reported by its index.
///
/// # Errors
/// A [`LawViolation`] naming the mismatch.
pub fn check_batch(m: &dyn Manifold, cases: &[Case], cfg: &LawConfig) -> Result<(), LawViolation> {
    let (n, a, d) = (cases.len(), m.ambient_dim(), m.dim());
    let fail = |detail: String| violation(m, "batch", detail, None);
    let op = |e: ManifoldError| fail(format!("unexpected error: {e}"));
    let flat = |f: fn(&Case) -> &Vec<f64>| {
        cases
            .iter()
            .flat_map(|c| f(c).iter().copied())
            .collect::<Vec<f64>>()
    };
    let (xs, vs) = (flat(|c| &c.x), flat(|c| &c.v));
    // Targets reachable from both their own base and the broadcast base.
    let x0 = &cases[0].x;
    let ys: Vec<f64> = cases
        .iter()
        .map(|c| m.exp(x0, &c.v))
        .collect::<Result<Vec<_>, _>>()
        .map_err(op)?
        .concat();
    let own_ys: Vec<f64> = cases
        .iter()
        .map(|c| m.exp(&c.x, &c.w.iter().map(|w| 0.1 * w).collect::<Vec<_>>()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(op)?
        .concat();
    fn batch(data: &[f64], width: usize) -> Result<Batch<'_>, ManifoldError> {
        Batch::new(data, width)
    }
    let bcast = Batch::broadcast(x0, n).map_err(op)?;

    let compare = |what: &str, got: &[f64], want: &[f64]| {
        if close(got, want, cfg.tol) {
            Ok(())
        } else {
            Err(fail(format!(
                "{what}: batch gives {got:?} but points give {want:?}"
            )))
        }
    };

    for (label, base, ys, base_row) in [
        ("contiguous", batch(&xs, a).map_err(op)?, &own_ys, None),
        ("broadcast", bcast, &ys, Some(x0)),
    ] {
        let x_of = |i: usize| base_row.map_or(&xs[i * a..(i + 1) * a], |r| r.as_slice());
        let mut out = vec![0.0; n * a];
        m.exp_batch(
            base,
            batch(&vs, d).map_err(op)?,
            BatchMut::new(&mut out, a).map_err(op)?,
        )
        .map_err(op)?;
        for i in 0..n {
            let want = m.exp(x_of(i), &vs[i * d..(i + 1) * d]).map_err(op)?;
            compare(
                &format!("{label} exp row {i}"),
                &out[i * a..(i + 1) * a],
                &want,
            )?;
        }
        let mut logs = vec![0.0; n * d];
        m.log_batch(
            base,
            batch(ys, a).map_err(op)?,
            BatchMut::new(&mut logs, d).map_err(op)?,
        )
        .map_err(op)?;
        for i in 0..n {
            let want = m.log(x_of(i), &ys[i * a..(i + 1) * a]).map_err(op)?;
            compare(
                &format!("{label} log row {i}"),
                &logs[i * d..(i + 1) * d],
                &want,
            )?;
        }
        let mut moved = vec![0.0; n * d];
        m.transport_batch(
            base,
            batch(ys, a).map_err(op)?,
            batch(&vs, d).map_err(op)?,
            BatchMut::new(&mut moved, d).map_err(op)?,
        )
        .map_err(op)?;
        for i in 0..n {
            let want = m
                .transport(x_of(i), &ys[i * a..(i + 1) * a], &vs[i * d..(i + 1) * d])
                .map_err(op)?;
            compare(
                &format!("{label} transport row {i}"),
                &moved[i * d..(i + 1) * d],
                &want,
            )?;
        }
    }

    // A NaN in row 3 is reported as row 3.
    let bad_row = 3.min(n - 1);
    let mut bad_ys = own_ys.clone();
    bad_ys[bad_row * a] = f64::NAN;
    let mut logs = vec![0.0; n * d];
    let r = m.log_batch(
        batch(&xs, a).map_err(op)?,
        batch(&bad_ys, a).map_err(op)?,
        BatchMut::new(&mut logs, d).map_err(op)?,
    );
    match r {
        Err(e) if batch_row(&e) == Some(bad_row) => {}
        other => return Err(fail(format!("a NaN in row {bad_row} gave {other:?}"))),
    }
    // Mismatched batch lengths are refused.
    let r = m.log_batch(
        batch(&xs[..(n - 1) * a], a).map_err(op)?,
        batch(&own_ys, a).map_err(op)?,
        BatchMut::new(&mut logs, d).map_err(op)?,
    );
    if !matches!(r, Err(ManifoldError::BatchLength { .. })) {
        return Err(fail(format!("mismatched batch lengths gave {r:?}")));
    }
    Ok(())
}

/// The serde law: `m` serialises as a tagged `Box<dyn Manifold>`, loads back to
/// the same JSON, and the loaded manifold computes the same Exp.
///
/// # Errors
/// A [`LawViolation`] naming what differs.
pub fn check_serde(m: &dyn Manifold) -> Result<(), LawViolation> {
    let fail = |detail: String| violation(m, "serde", detail, None);
    let json = serde_json::to_string(m).map_err(|e| fail(format!("serialising failed: {e}")))?;
    if !json.contains("\"manifold\"") {
        return Err(fail(format!("{json} carries no \"manifold\" tag")));
    }
    let back: Box<dyn Manifold> =
        serde_json::from_str(&json).map_err(|e| fail(format!("loading {json} failed: {e}")))?;
    let again = serde_json::to_string(&*back).map_err(|e| fail(format!("{e}")))?;
    if again != json {
        return Err(fail(format!("{json} came back as {again}")));
    }
    if back.dim() != m.dim() || back.ambient_dim() != m.ambient_dim() || back.label() != m.label() {
        return Err(fail(format!("{} came back as {}", m.label(), back.label())));
    }
    if *back != *m {
        return Err(fail(format!(
            "{json} came back as a manifold that is not equal to it"
        )));
    }
    let mut rng = StdRng::seed_from_u64(17);
    let x = m.sample_point(&mut rng).map_err(|e| fail(e.to_string()))?;
    let v = m
        .sample_tangent(&x, &mut rng)
        .map_err(|e| fail(e.to_string()))?;
    let (a, b) = (m.exp(&x, &v), back.exp(&x, &v));
    if a != b {
        return Err(fail(format!(
            "Exp differs after the round trip: {a:?} vs {b:?}"
        )));
    }
    Ok(())
}

/// The `kind` law: a manifold that claims a [`Kind`](crate::Kind) has that
/// kind's dimensions and origin, and a Euclidean one is flat with
/// Exp_x(v) = x + v.
///
/// # Errors
/// A [`LawViolation`] naming the claim that does not hold.
pub fn check_kind(m: &dyn Manifold) -> Result<(), LawViolation> {
    let Some(kind) = m.kind() else {
        return Ok(());
    };
    let fail = |detail: String| violation(m, "kind", detail, None);
    if kind.dims() != (m.dim(), m.ambient_dim()) {
        return Err(fail(format!(
            "{kind:?} has (dim, ambient_dim) = {:?}, the manifold {:?}",
            kind.dims(),
            (m.dim(), m.ambient_dim())
        )));
    }
    if m.origin() != kind.origin() {
        return Err(fail(format!(
            "{kind:?} has the origin {:?}, the manifold {:?}",
            kind.origin(),
            m.origin()
        )));
    }
    if let crate::Kind::Euclidean(_) = kind {
        if !m.is_flat() {
            return Err(fail("a Euclidean space must say it is flat".into()));
        }
        let mut rng = StdRng::seed_from_u64(23);
        let x = m.sample_point(&mut rng).map_err(|e| fail(e.to_string()))?;
        let v = m
            .sample_tangent(&x, &mut rng)
            .map_err(|e| fail(e.to_string()))?;
        let y = m.exp(&x, &v).map_err(|e| fail(e.to_string()))?;
        let sum: Vec<f64> = x.iter().zip(&v).map(|(a, b)| a + b).collect();
        if y != sum {
            return Err(fail(format!("Exp_x(v) = {y:?} is not x + v = {sum:?}")));
        }
    }
    Ok(())
}
