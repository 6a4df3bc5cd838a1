//! A manifold defined outside the workspace: the hyperbolic plane H².
//!
//! This is the whole plugin story in one file. It implements [`Manifold`] for a
//! new space, registers it under a wire name with typetag and under the spec
//! token `H2`, runs the complete law suite on it in one call, saves a model
//! that holds it (inside a product with time) to JSON and loads it back, and
//! runs the `riepbd` command line on demonstrations in R¹ × H², naming the
//! new manifold in `--manifold R1*H2`. `docs/adding-a-manifold.md` is the
//! checklist this example follows.
//!
//! Run with `cargo run --example custom_manifold`; `cargo test --example
//! custom_manifold` runs its tests.

use std::sync::Arc;

use riepbd::manifold::format::{FormatVersion, Versioned};
use riepbd::manifold::laws::{LawConfig, check_all};
use riepbd::manifold::rand::{Rng, RngExt};
use riepbd::manifold::spec::SpecToken;
use riepbd::manifold::{
    Arg, Constraint, Manifold, ManifoldError, ManifoldExt, Product, SharedManifold, tol, validate,
};
use riepbd::prelude::Euclidean;
use serde::{Deserialize, Serialize};

/// The hyperbolic plane (constant curvature −1) in the hyperboloid model:
/// points x ∈ R³ with ⟨x, x⟩_L = −1 and x₀ > 0, for the Lorentz product
/// ⟨a, b⟩_L = −a₀b₀ + a₁b₁ + a₂b₂.
///
/// - origin e = (1, 0, 0); injectivity radius ∞ (no cut locus).
/// - Tangent basis at x: the basis (0, 1, 0), (0, 0, 1) of T_eH² parallel-
///   transported to x, P_{e→x}(w) = w + ⟨x, w⟩_L/(1 + x₀) (e + x).
/// - Exp_x(u) = cosh‖u‖ x + sinh‖u‖ u/‖u‖.
/// - Log_x(y) = θ/sinh θ (y − α x), α = −⟨x, y⟩_L = cosh θ.
/// - Transport x → y: u ↦ u + ⟨y, u⟩_L/(1 + α) (x + y).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct HyperbolicPlane;

fn lorentz(a: &[f64], b: &[f64]) -> f64 {
    -a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl HyperbolicPlane {
    fn point(&self, arg: Arg, x: &[f64]) -> Result<[f64; 3], ManifoldError> {
        validate::coordinates(self, arg, x)?;
        let residual = (lorentz(x, x) + 1.0).abs() / (1.0 + x[0].abs());
        if residual > tol::POINT || x[0] <= 0.0 {
            return Err(ManifoldError::NotOnManifold {
                manifold: self.label(),
                arg,
                constraint: Constraint::Other("|<x, x>_L + 1| / (1 + |x0|), on the sheet x0 > 0"),
                residual: if x[0] <= 0.0 { f64::INFINITY } else { residual },
                tol: tol::POINT,
            });
        }
        Ok([x[0], x[1], x[2]])
    }

    /// Ambient vector of the tangent coordinates c at x.
    fn ambient(x: &[f64; 3], c: &[f64]) -> [f64; 3] {
        let k = (x[1] * c[0] + x[2] * c[1]) / (1.0 + x[0]);
        [k * (1.0 + x[0]), c[0] + k * x[1], c[1] + k * x[2]]
    }

    /// Tangent coordinates at x of an ambient tangent vector u.
    fn coordinates(x: &[f64; 3], u: &[f64; 3]) -> [f64; 2] {
        let k = u[0] / (1.0 + x[0]);
        [u[1] - k * x[1], u[2] - k * x[2]]
    }
}

#[typetag::serde(name = "hyperbolic_plane")]
impl Manifold for HyperbolicPlane {
    fn dim(&self) -> usize {
        2
    }
    fn ambient_dim(&self) -> usize {
        3
    }
    fn label(&self) -> String {
        "H^2".into()
    }
    fn origin(&self) -> Vec<f64> {
        vec![1.0, 0.0, 0.0]
    }
    fn injectivity_radius(&self) -> f64 {
        f64::INFINITY
    }
    fn check(&self, x: &[f64]) -> Result<(), ManifoldError> {
        self.point(Arg::Point, x).map(|_| ())
    }
    /// Lift (x₁, x₂) onto the upper sheet.
    fn project(&self, x: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        validate::coordinates(self, Arg::Point, x)?;
        validate::length(self, Arg::Output, 3, out.len())?;
        out.copy_from_slice(&[(1.0 + x[1] * x[1] + x[2] * x[2]).sqrt(), x[1], x[2]]);
        Ok(())
    }
    fn exp_into(&self, x: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        let x = self.point(Arg::Base, x)?;
        validate::tangent(self, v)?;
        validate::length(self, Arg::Output, 3, out.len())?;
        let u = Self::ambient(&x, v);
        let theta = (v[0] * v[0] + v[1] * v[1]).sqrt();
        let s = if theta < 1e-8 {
            1.0 + theta * theta / 6.0
        } else {
            theta.sinh() / theta
        };
        for i in 0..3 {
            out[i] = theta.cosh() * x[i] + s * u[i];
        }
        // Re-lift onto the sheet to keep rounding from accumulating.
        out[0] = (1.0 + out[1] * out[1] + out[2] * out[2]).sqrt();
        validate::finite(Arg::Output, out).map_err(|_| ManifoldError::Overflow {
            manifold: self.label(),
            operation: "exp",
        })
    }
    fn log_into(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        let (x, y) = (self.point(Arg::Base, x)?, self.point(Arg::Target, y)?);
        validate::length(self, Arg::Output, 2, out.len())?;
        let alpha = (-lorentz(&x, &y)).max(1.0);
        let u = [
            y[0] - alpha * x[0],
            y[1] - alpha * x[1],
            y[2] - alpha * x[2],
        ];
        // |u|_L = sinh θ, computed from u itself to stay accurate for small θ.
        let sinh = lorentz(&u, &u).max(0.0).sqrt();
        let theta = sinh.asinh();
        let f = if sinh < 1e-8 { 1.0 } else { theta / sinh };
        let c = Self::coordinates(&x, &u.map(|ui| f * ui));
        out.copy_from_slice(&c);
        Ok(())
    }
    fn transport_into(
        &self,
        x: &[f64],
        y: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let (x, y) = (self.point(Arg::Base, x)?, self.point(Arg::Target, y)?);
        validate::tangent(self, v)?;
        validate::length(self, Arg::Output, 2, out.len())?;
        let u = Self::ambient(&x, v);
        let alpha = -lorentz(&x, &y);
        let k = lorentz(&y, &u) / (1.0 + alpha);
        let moved = [
            u[0] + k * (x[0] + y[0]),
            u[1] + k * (x[1] + y[1]),
            u[2] + k * (x[2] + y[2]),
        ];
        out.copy_from_slice(&Self::coordinates(&y, &moved));
        Ok(())
    }
    /// Exp at the origin of a standard normal tangent vector.
    fn random_point(&self, rng: &mut dyn Rng, out: &mut [f64]) -> Result<(), ManifoldError> {
        let v: [f64; 2] = [rng.random_range(-1.5..1.5), rng.random_range(-1.5..1.5)];
        self.exp_into(&[1.0, 0.0, 0.0], &v, out)
    }
}

/// H² for the spec token `H2`: with this line, `R1*H2` is a manifold on the
/// command line and in every other place that parses a specification.
fn spec_hyperbolic_plane() -> SharedManifold {
    HyperbolicPlane.shared()
}
riepbd::manifold::register_spec_token!(SpecToken::fixed(
    "H2",
    "the hyperbolic plane, hyperboloid model (3 numbers)",
    spec_hyperbolic_plane
));

/// A minimal model holding a manifold: a timed path of waypoints, saved with a
/// format version like every riepbd model.
#[derive(Debug, Serialize, Deserialize)]
struct TimedPath {
    format_version: FormatVersion<TimedPath>,
    manifold: SharedManifold,
    waypoints: Vec<Vec<f64>>,
}

impl Versioned for TimedPath {
    const FORMAT_VERSION: u32 = 1;
    const FORMAT_NAME: &'static str = "timed path";
}

type Error = Box<dyn std::error::Error>;

/// Three demonstrations of a motion in R¹ × H² (time, then a point of the
/// hyperboloid) as the CSV the command line reads, and the query times.
fn demonstrations(space: &dyn Manifold) -> Result<(String, String), Error> {
    let mut csv = String::from("demo,t,h0,h1,h2\n");
    let start = [0.0, 1.0, 0.0, 0.0];
    for demo in 0..3 {
        for i in 0..40 {
            let t = f64::from(i) / 39.0;
            let wobble = 0.03 * (7.0 * t + f64::from(demo)).sin();
            let p = space.exp(
                &start,
                &[t, 1.5 * t + wobble, (3.0 * t).sin() * 0.5 - wobble],
            )?;
            csv.push_str(&format!("{demo},{},{},{},{}\n", p[0], p[1], p[2], p[3]));
        }
    }
    let queries = "t\n0.1\n0.5\n0.9\n".to_string();
    Ok((csv, queries))
}

/// `riepbd fit --manifold R1*H2` and `riepbd regress` on the demonstrations,
/// in `dir`; returns the regressed means, one H² point per query.
fn command_line_on_h2(dir: &std::path::Path) -> Result<Vec<[f64; 3]>, Error> {
    let space = riepbd::manifold::spec::parse("R1*H2")?;
    let (csv, queries) = demonstrations(&*space)?;
    std::fs::create_dir_all(dir)?;
    let (data, query, model, out) = (
        dir.join("demos.csv"),
        dir.join("queries.csv"),
        dir.join("model.json"),
        dir.join("regressed.csv"),
    );
    std::fs::write(&data, csv)?;
    std::fs::write(&query, queries)?;
    let (data, query, model, out) = (
        data.as_os_str(),
        query.as_os_str(),
        model.as_os_str(),
        out.as_os_str(),
    );
    let fit: [&std::ffi::OsStr; 10] = [
        "riepbd".as_ref(),
        "fit".as_ref(),
        "--data".as_ref(),
        data,
        "--manifold".as_ref(),
        "R1*H2".as_ref(),
        "--components".as_ref(),
        "3".as_ref(),
        "--out".as_ref(),
        model,
    ];
    if riepbd_cli::run(fit) != std::process::ExitCode::SUCCESS {
        return Err("riepbd fit failed".into());
    }
    let regress = [
        "riepbd".as_ref(),
        "regress".as_ref(),
        "--model".as_ref(),
        model,
        "--in".as_ref(),
        "0".as_ref(),
        "--data".as_ref(),
        query,
        "--out".as_ref(),
        out,
    ];
    if riepbd_cli::run(regress) != std::process::ExitCode::SUCCESS {
        return Err("riepbd regress failed".into());
    }
    let text = std::fs::read_to_string(out)?;
    let header: Vec<&str> = text.lines().next().unwrap_or_default().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or(format!("no {name}"))
    };
    let (c0, c1, c2) = (col("mean_0")?, col("mean_1")?, col("mean_2")?);
    text.lines()
        .skip(1)
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(str::parse).collect::<Result<_, _>>()?;
            Ok([v[c0], v[c1], v[c2]])
        })
        .collect()
}

fn main() -> Result<(), Error> {
    let h2 = HyperbolicPlane;

    // 1. The whole law suite, in one call.
    let report = check_all(&h2, &LawConfig::default())?;
    println!(
        "{}: all laws hold on {} random cases",
        report.manifold, report.random_cases
    );

    // 2. A model that holds the new manifold, inside a product with time.
    let space: SharedManifold = Arc::new(Product::new(vec![
        Euclidean::new(1)?.shared(),
        h2.shared(),
    ])?);
    let start = [0.0, 1.0, 0.0, 0.0];
    let waypoints = (0..5)
        .map(|i| {
            let t = f64::from(i) / 4.0;
            space.exp(&start, &[t, 2.0 * t, -t])
        })
        .collect::<Result<Vec<_>, _>>()?;
    let model = TimedPath {
        format_version: FormatVersion::new(),
        manifold: space,
        waypoints,
    };
    let json = serde_json::to_string_pretty(&model)?;
    println!("saved:\n{json}");

    // 3. Load it back and use it.
    let loaded: TimedPath = serde_json::from_str(&json)?;
    assert_eq!(loaded.manifold.label(), "R^1 × H^2");
    let d = loaded
        .manifold
        .dist(&loaded.waypoints[0], &loaded.waypoints[4])?;
    println!(
        "loaded {} with {} waypoints; first to last: {d:.6}",
        loaded.manifold.label(),
        loaded.waypoints.len()
    );
    assert!(
        (d - (1.0f64 + 4.0 + 1.0).sqrt()).abs() < 1e-12,
        "a geodesic from the start has length |v|"
    );

    // 4. The command line, with the new manifold named in the spec.
    let dir = std::env::temp_dir().join(format!("riepbd-custom-manifold-{}", std::process::id()));
    let means = command_line_on_h2(&dir)?;
    for m in &means {
        h2.check(m)?;
    }
    println!(
        "riepbd fit/regress on R1*H2: {} regressed points of H^2",
        means.len()
    );
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_laws_hold() {
        check_all(&HyperbolicPlane, &LawConfig::default()).unwrap();
    }

    /// The command line fits a GMM on R¹ × H² by the token `H2` and its
    /// regression follows the demonstrated motion: at t = 0.5 the mean is
    /// within the demonstrations' spread of Exp(0.5 · (1.5, sin 1.5 / 2))
    /// from the origin of H².
    #[test]
    fn the_command_line_names_the_plugin_in_a_spec() {
        let dir = std::env::temp_dir().join(format!(
            "riepbd-custom-manifold-test-{}",
            std::process::id()
        ));
        let means = command_line_on_h2(&dir).unwrap();
        assert_eq!(means.len(), 3);
        let h2 = HyperbolicPlane;
        for m in &means {
            h2.check(m).unwrap();
        }
        let want = h2
            .exp(&[1.0, 0.0, 0.0], &[0.75, 1.5_f64.sin() * 0.5])
            .unwrap();
        let d = h2.dist(&means[1], &want).unwrap();
        assert!(
            d < 0.05,
            "regressed mean {:?} is {d} from {want:?}",
            means[1]
        );
        // A spec with an unknown token is refused with the registered ones.
        let err = riepbd::manifold::spec::parse("R1*H3")
            .unwrap_err()
            .to_string();
        assert!(err.contains("H2") && err.contains("Quat"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
