//! Pick and place with orientations, and covariance shrinkage (thesis
//! §B.1.3, Figs. B.7–B.11, eq. B.1).
//!
//! **Data.** A tool pose and a gripper signal on R × R³ × S³ × R, in the
//! context of two rigid frames, the pick-up box and the place box (each a
//! yaw and a position on a table, drawn anew per demonstration from
//! `run.seed()`). The tool hovers over the pick-up box, descends, grasps
//! (gripper 0 → 1), lifts, carries the object over the place box, descends,
//! releases and lifts again; it points down throughout, keyframes are
//! expressed in the box they belong to and blended with smoothsteps
//! (positions linearly, orientations along geodesics). The round object
//! leaves the tool's yaw over the place box free: each demonstration turns
//! it by its own ψ ~ N(0, 0.25²), and a demonstrator who turns more also
//! presses lower (z −= 0.12 ψ, a negative correlation between an
//! orientation coordinate and z in the place frame, as the thesis found in
//! its data).
//!
//! **Model.** The joint TP-GMM on R × (R³ × S³)² × R with K = 6 (Alg. 4.1).
//!
//! **Synthesis** (Alg. 4.2) in unseen contexts, without and with the
//! shrinkage Σ̂ = λ diag(Σ_gmr) + (1 − λ) Σ_gmr of each frame's GMR output
//! (eq. B.1, λ = 0.2). Measured: the spurious z excursion, the largest
//! distance by which the product's z leaves the interval spanned by the two
//! frames' GMR z means during the placing phase (t ∈ [0.68, 0.85], while the object is pressed down; the dip
//! of Fig. B.10a; a product of scalars always lies inside it). At t = 0.75
//! the per-dimension errors Log_μprod(μ_gmr) of both views and their
//! correlation matrices are shown (Figs. B.10b–d, B.11b–d). The thesis
//! names ω_y; here the free coordinate is the yaw about the tool axis, and
//! the dip appears only in contexts whose relative yaw the pick-up view
//! gets wrong (the largest over the unseen contexts is reported).

use riepbd_manifold_core::ManifoldExt;
use riepbd_manifold_core::rotation::{self, Quat};
use riepbd_stats::{Gaussian, correlation};
use riepbd_tpgmm::{
    Demonstration, FitOptions, Frame, SynthesisOptions, Synthesizer, TaskSpace, TpGmm, Transform,
};
use serde::Serialize;

use crate::plot::{Bars, Chart, Figure, GREY, Heatmap, palette};
use crate::tp_common::{grid, normal, pose_task, rng, symmetric};
use crate::{Result, Run};

/// Gaussians of the model (§B.1.3).
const K: usize = 6;
/// The shrinkage of Fig. B.11.
const LAMBDA: f64 = 0.2;
/// The time of Figs. B.10b–d.
const PROBE: f64 = 0.75;
/// The placing phase checked for the z excursion.
const PLACING: [f64; 2] = [0.68, 0.85];
/// How much lower the tool presses per radian of yaw over the place box (m).
const PRESS_PER_YAW: f64 = 0.12;
/// Names of the tangent coordinates of a GMR output (R³ × S³ × R).
const DIMS: [&str; 7] = ["x", "y", "z", "ωx", "ωy", "ωz", "grip"];

/// A keyframe: time, which box (0 pick-up, 1 place), local position and
/// yaw of the tool about the box's vertical.
struct Key {
    t: f64,
    frame: usize,
    p: [f64; 3],
    yaw: f64,
}

/// The z excursion in one unseen context.
#[derive(Debug, Clone, Serialize)]
struct Excursion {
    context: usize,
    plain: f64,
    shrunk: f64,
    /// Whether the plain excursion is below both views (a dip).
    dip: bool,
}

pub(crate) fn run(run: &mut Run) -> Result<()> {
    let task = pose_task(1)?;
    let mut g = rng(run.seed(), 300);
    let n = run.size(200, 100);
    let count = run.size(9, 6);
    let mut demos = Vec::new();
    let mut paths = Vec::new();
    for _ in 0..count {
        let ctx = random_context(&mut g)?;
        let points = demonstration(&ctx, n, &mut g)?;
        paths.push(points.clone());
        demos.push(Demonstration::new(points, frames(&task, &ctx)?));
    }
    let (model, _) = TpGmm::fit(&task, &demos, &FitOptions::new(K))?;

    let times = grid(run.size(100, 60));
    let unseen: Vec<[Transform; 2]> = (0..run.size(5, 3))
        .map(|_| random_context(&mut g))
        .collect::<Result<_>>()?;
    let plain = SynthesisOptions::default();
    let shrunk = SynthesisOptions::default().shrinkage(LAMBDA);
    let mut excursions = Vec::new();
    for (i, ctx) in unseen.iter().enumerate() {
        let f = frames(&task, ctx)?;
        let (p, dip) = z_excursion(&model.synthesizer(&f, &plain)?, &times)?;
        let (s, _) = z_excursion(&model.synthesizer(&f, &shrunk)?, &times)?;
        excursions.push(Excursion {
            context: i,
            plain: p,
            shrunk: s,
            dip,
        });
    }
    let worst_plain = excursions.iter().map(|e| e.plain).fold(0.0, f64::max);
    let worst_shrunk = excursions.iter().map(|e| e.shrunk).fold(0.0, f64::max);
    run.metric(
        "z_dip_plain",
        worst_plain,
        "m",
        "largest excursion of the product's z outside both frames' GMR z means while placing, λ = 0 (Fig. B.10a)",
    );
    run.metric(
        "z_dip_shrunk",
        worst_shrunk,
        "m",
        "the same with the shrinkage (B.1), λ = 0.2 (Fig. B.11a)",
    );
    run.detail("excursions", &excursions);

    // The figures in the context of the largest plain excursion.
    let shown = excursions
        .iter()
        .max_by(|a, b| a.plain.total_cmp(&b.plain))
        .map_or(0, |e| e.context);
    let f = frames(&task, &unseen[shown])?;
    run.detail("figure_context", shown);
    run.figure(
        "pick-and-place-demonstrations",
        &demonstrations_figure(&paths, n, &model, &f, &times)?,
    )?;
    for (name, opts, label) in [
        ("pick-and-place-plain", &plain, "without shrinkage"),
        ("pick-and-place-shrunk", &shrunk, "with shrinkage λ = 0.2"),
    ] {
        let syn = model.synthesizer(&f, opts)?;
        run.figure(name, &synthesis_figure(&syn, &times, label)?)?;
    }
    Ok(())
}

/// The pick-up and place boxes: yaw within ±0.8 rad, positions on a table.
fn random_context(g: &mut rand::rngs::StdRng) -> Result<[Transform; 2]> {
    let yaw = |g: &mut rand::rngs::StdRng| 0.5 * symmetric(g);
    let pick = Transform::se3(
        &rotation::quat_exp(&[0.0, 0.0, 0.5 * yaw(g)]),
        [
            0.45 + 0.08 * normal(g),
            -0.3 + 0.08 * normal(g),
            0.01 * normal(g),
        ],
    )?;
    let place = Transform::se3(
        &rotation::quat_exp(&[0.0, 0.0, 0.5 * yaw(g)]),
        [
            0.45 + 0.08 * normal(g),
            0.3 + 0.08 * normal(g),
            0.01 * normal(g),
        ],
    )?;
    Ok([pick, place])
}

/// The task parameters of both boxes.
fn frames(task: &TaskSpace, ctx: &[Transform; 2]) -> Result<Vec<Frame>> {
    Ok(vec![task.frame(&ctx[0])?, task.frame(&ctx[1])?])
}

/// The keyframes of one demonstration whose tool is turned by `psi` over
/// the place box.
fn keyframes(psi: f64) -> [Key; 8] {
    let key = |t, frame, p, yaw| Key { t, frame, p, yaw };
    let press = 0.03 - PRESS_PER_YAW * psi;
    [
        key(0.0, 0, [0.0, 0.0, 0.15], 0.0),
        key(0.15, 0, [0.0, 0.0, 0.02], 0.0),
        key(0.3, 0, [0.0, 0.0, 0.02], 0.0),
        key(0.42, 0, [0.0, 0.0, 0.2], 0.0),
        key(0.55, 1, [0.0, 0.0, 0.2], psi),
        key(0.68, 1, [0.0, 0.0, press], psi),
        key(0.85, 1, [0.0, 0.0, press], psi),
        key(1.0, 1, [0.0, 0.0, 0.15], psi),
    ]
}

/// The global pose of a keyframe: position and the downward-pointing tool
/// orientation R_box Rz(yaw) Rx(π).
fn key_pose(k: &Key, ctx: &[Transform; 2]) -> Result<([f64; 3], Quat)> {
    let t = &ctx[k.frame];
    let p = t.apply(&k.p);
    let down = rotation::quat_mul(
        &rotation::quat_exp(&[0.0, 0.0, 0.5 * k.yaw]),
        &rotation::quat_exp(&[0.5 * std::f64::consts::PI, 0.0, 0.0]),
    );
    let q = rotation::quat_mul(&t.orientation()?, &down);
    Ok(([p[0], p[1], p[2]], q))
}

/// One demonstration of `n` samples in context `ctx`, rows
/// (t, x, y, z, qw, qx, qy, qz, grip).
fn demonstration(ctx: &[Transform; 2], n: usize, g: &mut rand::rngs::StdRng) -> Result<Vec<f64>> {
    let psi = 0.25 * normal(g);
    let keys = keyframes(psi);
    let poses: Vec<([f64; 3], Quat)> = keys
        .iter()
        .map(|k| key_pose(k, ctx))
        .collect::<Result<_>>()?;
    let mut out = Vec::with_capacity(9 * n);
    for t in grid(n) {
        let j = keys
            .iter()
            .rposition(|k| k.t <= t)
            .unwrap_or(0)
            .min(keys.len() - 2);
        let (a, b) = (&poses[j], &poses[j + 1]);
        let s = ((t - keys[j].t) / (keys[j + 1].t - keys[j].t)).clamp(0.0, 1.0);
        let w = s * s * (3.0 - 2.0 * s);
        out.push(t);
        for i in 0..3 {
            out.push((1.0 - w) * a.0[i] + w * b.0[i] + 0.002 * normal(g));
        }
        let step = rotation::quat_log(&rotation::quat_conj_mul(&a.1, &b.1));
        let jitter = [0.01 * normal(g), 0.01 * normal(g), 0.01 * normal(g)];
        let q = rotation::quat_mul(
            &a.1,
            &rotation::quat_exp(&[
                w * step[0] + jitter[0],
                w * step[1] + jitter[1],
                w * step[2] + jitter[2],
            ]),
        );
        out.extend(q);
        out.push(gripper(t));
    }
    Ok(out)
}

/// Closed (1) between the grasp at t = 0.22 and the release at t = 0.78.
fn gripper(t: f64) -> f64 {
    let step = |c: f64| {
        let s = ((t - c) / 0.04 + 0.5).clamp(0.0, 1.0);
        s * s * (3.0 - 2.0 * s)
    };
    step(0.22) - step(0.78)
}

/// The largest distance of the product's z outside the interval of the
/// views' z over the placing phase, and whether the largest is a dip.
fn z_excursion(syn: &Synthesizer, times: &[f64]) -> Result<(f64, bool)> {
    let (mut worst, mut dip) = (0.0, false);
    for &t in times
        .iter()
        .filter(|&&t| (PLACING[0]..=PLACING[1]).contains(&t))
    {
        let views = syn.views(&[t])?;
        let z = syn.predict(&[t])?.mean()[2];
        let lo = views
            .iter()
            .map(|v| v.mean()[2])
            .fold(f64::INFINITY, f64::min);
        let hi = views
            .iter()
            .map(|v| v.mean()[2])
            .fold(f64::NEG_INFINITY, f64::max);
        let (below, above) = (lo - z, z - hi);
        if below > worst {
            (worst, dip) = (below, true);
        }
        if above > worst {
            (worst, dip) = (above, false);
        }
    }
    Ok((worst, dip))
}

/// Fig. B.7–B.8: the demonstrations from above and in z, and the synthesis
/// in the shown unseen context.
fn demonstrations_figure(
    paths: &[Vec<f64>],
    n: usize,
    model: &TpGmm,
    frames: &[Frame],
    times: &[f64],
) -> Result<Figure> {
    let mut top = Chart::new("demonstrations (grey) and a synthesis, from above")
        .labels("x [m]", "y [m]")
        .equal_aspect();
    let mut side = Chart::new("height over time").labels("t", "z [m]");
    for p in paths {
        let rows: Vec<&[f64]> = p.chunks_exact(p.len() / n).collect();
        top.thin_line(rows.iter().map(|r| (r[1], r[2])).collect(), GREY);
        side.thin_line(rows.iter().map(|r| (r[0], r[3])).collect(), GREY);
    }
    let traj = model.synthesize(frames, times, &SynthesisOptions::default())?;
    top.line(
        traj.steps
            .iter()
            .map(|g| (g.mean()[0], g.mean()[1]))
            .collect(),
        palette(0),
        Some("synthesis"),
    );
    side.line(
        times
            .iter()
            .zip(&traj.steps)
            .map(|(t, g)| (*t, g.mean()[2]))
            .collect(),
        palette(0),
        Some("synthesis"),
    );
    Ok(Figure::grid(vec![top.into(), side.into()], 2))
}

/// Figs. B.10/B.11: (a) z of both views and the product over time, (b) the
/// per-dimension errors of the views at t = 0.75, (c, d) the views'
/// correlation matrices there.
fn synthesis_figure(syn: &Synthesizer, times: &[f64], label: &str) -> Result<Figure> {
    let mut z =
        Chart::new(&format!("(a) z: frame views and product, {label}")).labels("t", "z [m]");
    let mut series = vec![Vec::new(); 3];
    for &t in times {
        let views = syn.views(&[t])?;
        series[0].push((t, views[0].mean()[2]));
        series[1].push((t, views[1].mean()[2]));
        series[2].push((t, syn.predict(&[t])?.mean()[2]));
    }
    let names = ["GMR, pick-up frame", "GMR, place frame", "product"];
    for (i, s) in series.into_iter().enumerate() {
        z.line(s, palette(i), Some(names[i]));
    }
    let views = syn.views(&[PROBE])?;
    let product = syn.predict(&[PROBE])?;
    let m = product.manifold();
    let errors = |v: &Gaussian| m.log(product.mean(), v.mean());
    let bars = Bars::new(
        &format!("(b) Log_μprod(μ_gmr) at t = {PROBE}"),
        DIMS.iter().map(|s| (*s).to_string()).collect(),
    )
    .series("pick-up frame", errors(&views[0])?, palette(0))
    .series("place frame", errors(&views[1])?, palette(1));
    let heat = |v: &Gaussian, title: &str| -> Result<Heatmap> {
        Ok(Heatmap::new(
            title,
            DIMS.iter().map(|s| (*s).to_string()).collect(),
            correlation(v.cov(), v.dim())?,
        ))
    };
    Ok(Figure::grid(
        vec![
            z.into(),
            bars.into(),
            heat(
                &views[0],
                &format!("(c) correlation, pick-up view, t = {PROBE}"),
            )?
            .into(),
            heat(
                &views[1],
                &format!("(d) correlation, place view, t = {PROBE}"),
            )?
            .into(),
        ],
        2,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gripper_closes_between_grasp_and_release() {
        assert!(gripper(0.1).abs() < 1e-12);
        assert!((gripper(0.6) - 1.0).abs() < 1e-12);
        assert!(gripper(0.95).abs() < 1e-12);
    }

    #[test]
    fn keyframe_poses_point_the_tool_down() {
        let id = Transform::identity(riepbd_tpgmm::Group::Rigid, 3).unwrap();
        let ctx = [id.clone(), id];
        let (_, q) = key_pose(&keyframes(0.0)[0], &ctx).unwrap();
        let axis = rotation::quat_rotate(&q, &[0.0, 0.0, 1.0]);
        assert!((axis[2] + 1.0).abs() < 1e-12, "{axis:?}");
    }
}
