//! Written letters, a single-frame TP-GMM (thesis §4.4.1, Figs. 4.4–4.9,
//! Table 4.4).
//!
//! **Data.** With `--data DIR`, every `*.csv` of DIR is one letter with the
//! columns `demo,t,x,y` (as in the shared handwriting set); the letters are
//! taken in file-name order, each demonstrated in the identity context.
//! Without it, embedded synthetic letters are generated: each letter is a
//! parametric planar stroke of about 10 units (arcs and polylines for C, S,
//! U, Z and W), and each demonstration deforms it smoothly (a sum of three
//! random sine modes per axis), warps its time (t ↦ t + w t (1 − t)),
//! scales and turns it a little, adds sample noise, and is then recorded in
//! a random rigid frame that is passed to the model, so that modeling sees
//! the demonstrations in their frame (eq. 4.10) as the thesis describes.
//!
//! **Modeling.** Per letter a TP-GMM with P = 1 on R × R² (K = 6, K-bins
//! initialisation, EM; Alg. 4.1), fitted to the first demonstrations; the
//! rest are held out.
//!
//! **Synthesis** (Alg. 4.2) under the contexts H1–H4 of Table 4.4, both
//! rigid (4.16) and affine (4.17). Measured: the mean distance between the
//! GMR mean and the transformed mean demonstration, relative to the size of
//! the transformed letter (its bounding-box diagonal times √|det Q|), per
//! hypothesis; and as an exact check, the distance between synthesis in T
//! and T applied to synthesis in the identity (contextualisation (4.5)–(4.6)
//! commutes with GMR for affine maps of Rⁿ).
//!
//! **Inference** (§4.3.4, (4.11)–(4.15)) of the rigid contexts H1–H4 from
//! the synthesised motions: the thesis's procedure (identity start, λ = 10
//! for three E-steps) and plain maximum likelihood from eight rotations. A
//! context counts as recovered when its angle is within 0.05 rad and its
//! translation within 2 % of the letter size.
//!
//! **Classification** (Figs. 4.8–4.9): every held-out demonstration, moved
//! by a random rigid motion (angle within ±60°, translation within ±8), is
//! assigned to the letter whose model explains it best after context
//! inference ([`riepbd_tpgmm::recognize`]).

use std::f64::consts::{PI, TAU};
use std::path::Path;

use rand::rngs::StdRng;
use riepbd_tpgmm::{
    Demonstration, FitOptions, Frame, Group, InferenceOptions, TpGmm, Transform, infer, recognize,
};
use serde::Serialize;

use crate::plot::{Chart, Figure, GREY, Heatmap, Panel, palette};
use crate::tp_common::{
    dist, draw_gmm, draw_planar_frame, grid, mean_path, normal, planar_error, planar_task, rng,
    symmetric,
};
use crate::{ExperimentError, Result, Run};

/// Gaussians per letter model.
const K: usize = 6;
/// Recovered: angle error below this (rad) …
const ANGLE_OK: f64 = 0.05;
/// … and translation error below this fraction of the letter size.
const TRANSLATION_OK: f64 = 0.02;
/// The most letters drawn in the per-letter figures.
const MAX_DRAWN: usize = 6;

/// One letter: its name and its demonstrations as rows (t, x, y), each in
/// the context it was recorded in.
struct LetterData {
    name: String,
    demos: Vec<Vec<[f64; 3]>>,
    contexts: Vec<Transform>,
}

/// A fitted letter.
struct Letter {
    name: String,
    model: TpGmm,
    /// Training demonstrations seen in the model's frame (local coordinates).
    local_train: Vec<Vec<[f64; 3]>>,
    /// Held-out demonstrations in the model's frame.
    local_held_out: Vec<Vec<[f64; 3]>>,
    /// The mean training demonstration on the shared time grid, (x, y).
    mean: Vec<[f64; 2]>,
    /// Bounding-box diagonal of the mean demonstration.
    size: f64,
}

/// Synthesis errors of one letter under one hypothesis.
#[derive(Debug, Clone, Serialize)]
struct SynthesisCase {
    letter: String,
    hypothesis: usize,
    affine: bool,
    /// Mean distance to the transformed mean demonstration / transformed size.
    error: f64,
    /// Max distance between synthesis in T and T(synthesis in I) / size.
    equivariance: f64,
}

/// Inference of one letter under one rigid hypothesis.
#[derive(Debug, Clone, Serialize)]
struct InferenceCase {
    letter: String,
    hypothesis: usize,
    procedure: &'static str,
    angle_error: f64,
    translation_error_rel: f64,
    recovered: bool,
    iterations: usize,
}

pub(crate) fn run(run: &mut Run) -> Result<()> {
    let data = match run.options().data.clone() {
        Some(dir) => read_letters(&dir, run.size(usize::MAX, 3))?,
        None => synthetic_letters(
            run.seed(),
            run.size(5, 3),
            run.size(10, 6),
            run.size(200, 100),
        )?,
    };
    let held_out = run.size(2, 1);
    let times = grid(run.size(200, 100));
    let bar = run.progress(data.len() as u64, "fitting letter models");
    let mut letters = Vec::new();
    for d in &data {
        letters.push(fit_letter(d, held_out, &times)?);
        bar.inc(1);
    }
    bar.finish_and_clear();
    run.detail(
        "letters",
        letters.iter().map(|l| l.name.clone()).collect::<Vec<_>>(),
    );
    run.figure("letters-models", &models_figure(&letters))?;

    let cases = synthesis_cases(&letters, &times)?;
    for affine in [false, true] {
        for h in 0..4 {
            let worst = cases
                .iter()
                .filter(|c| c.affine == affine && c.hypothesis == h + 1)
                .map(|c| c.error)
                .fold(0.0, f64::max);
            let kind = if affine { "affine" } else { "rigid" };
            run.metric(
                &format!("synthesis_error_{kind}_h{}", h + 1),
                worst,
                "of letter size",
                &format!(
                    "worst mean distance of the synthesis under {kind} H{} to the transformed mean demonstration (Table 4.4)",
                    h + 1
                ),
            );
        }
    }
    let equivariance = cases.iter().map(|c| c.equivariance).fold(0.0, f64::max);
    run.metric(
        "synthesis_equivariance_error",
        equivariance,
        "of letter size",
        "max distance between synthesis in T and T(synthesis in I) (exact for affine maps)",
    );
    run.detail("synthesis", &cases);
    run.figure("letters-synthesis", &synthesis_figure(&letters, &times)?)?;

    let (inference, inferred) = inference_cases(run, &letters, &times)?;
    for procedure in ["thesis", "multistart"] {
        let of: Vec<&InferenceCase> = inference
            .iter()
            .filter(|c| c.procedure == procedure)
            .collect();
        let rate = of.iter().filter(|c| c.recovered).count() as f64 / of.len().max(1) as f64;
        let how = if procedure == "thesis" {
            "identity start, λ = 10 for 3 steps (§4.4.1)"
        } else {
            "8 rotation starts, no regularisation"
        };
        run.metric(
            &format!("inference_success_{procedure}"),
            rate,
            "",
            &format!("fraction of rigid H1–H4 contexts recovered, {how}"),
        );
    }
    run.detail("inference", &inference);
    run.figure(
        "letters-inference",
        &inference_figure(&letters, &times, &inferred)?,
    )?;

    let (accuracy, confusion, margins) = classify(run, &letters)?;
    run.metric(
        "classification_accuracy",
        accuracy,
        "",
        "fraction of rigidly moved held-out demonstrations assigned to their letter (Fig. 4.8)",
    );
    run.detail("classification_confusion", &confusion);
    run.detail("classification_margins", &margins);
    let labels: Vec<String> = letters.iter().map(|l| l.name.clone()).collect();
    let heat = Heatmap::new(
        &format!(
            "classification: rows true, columns assigned ({:.0} %)",
            100.0 * accuracy
        ),
        labels,
        confusion.concat(),
    );
    run.figure("letters-classification", &Figure::single(heat))?;
    Ok(())
}

// ---------------------------------------------------------------------------
// Data

/// The letters of `dir` (at most `limit`, in file-name order).
fn read_letters(dir: &Path, limit: usize) -> Result<Vec<LetterData>> {
    let entries = std::fs::read_dir(dir).map_err(|source| riepbd_io::IoError::File {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut files: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(ExperimentError::Data(format!(
            "{}: no letter files (*.csv with columns demo,t,x,y)",
            dir.display()
        )));
    }
    files
        .iter()
        .take(limit)
        .map(|f| read_letter(f))
        .collect::<Result<Vec<_>>>()
}

/// One letter file: rows (t, x, y) split by `demo`, t increasing in each.
fn read_letter(path: &Path) -> Result<LetterData> {
    let table = riepbd_io::Table::read(path)?;
    let cols = [table.column("t")?, table.column("x")?, table.column("y")?];
    let ids = table.strings(table.column("demo")?);
    let mut names: Vec<&str> = Vec::new();
    let mut demos: Vec<Vec<[f64; 3]>> = Vec::new();
    let mut row = Vec::with_capacity(3);
    for (i, id) in ids.iter().enumerate() {
        row.clear();
        table.row_numbers(i, &cols, &mut row)?;
        let k = match names.iter().position(|n| n == id) {
            Some(k) => k,
            None => {
                names.push(id);
                demos.push(Vec::new());
                demos.len() - 1
            }
        };
        if let Some(prev) = demos[k].last()
            && row[0] <= prev[0]
        {
            return Err(ExperimentError::Data(format!(
                "{}:{}: time {} of demonstration `{id}` does not increase",
                path.display(),
                table.line(i),
                row[0]
            )));
        }
        demos[k].push([row[0], row[1], row[2]]);
    }
    if demos.len() < 2 || demos.iter().any(|d| d.len() < 2 * K) {
        return Err(ExperimentError::Data(format!(
            "{}: a letter needs at least 2 demonstrations of at least {} samples each (found {} demonstrations)",
            path.display(),
            2 * K,
            demos.len()
        )));
    }
    let name = path
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let identity = Transform::identity(Group::Rigid, 2)?;
    Ok(LetterData {
        name,
        contexts: vec![identity; demos.len()],
        demos,
    })
}

/// The template strokes: points of the letter at phase u ∈ [0, 1].
fn template(letter: usize, u: f64) -> [f64; 2] {
    let arc = |c: [f64; 2], r: f64, a0: f64, a1: f64, s: f64| {
        let a = a0 + (a1 - a0) * s;
        [c[0] + r * a.cos(), c[1] + r * a.sin()]
    };
    match letter {
        // C: an open arc.
        0 => arc([0.0, 0.0], 5.0, 0.3 * PI, 1.7 * PI, u),
        // S: two arcs meeting at the origin.
        1 => {
            if u < 0.5 {
                arc([0.0, 2.5], 2.5, 0.15 * PI, 1.5 * PI, 2.0 * u)
            } else {
                arc([0.0, -2.5], 2.5, 0.5 * PI, -0.85 * PI, 2.0 * u - 1.0)
            }
        }
        // Z and W: polylines.
        2 => polyline(&[[-4.0, 5.0], [4.0, 5.0], [-4.0, -5.0], [4.0, -5.0]], u),
        // U: down, a half circle, up.
        3 => {
            let (a, b) = (6.0, 4.0 * PI);
            let s = u * (2.0 * a + b);
            if s < a {
                [-4.0, 5.0 - s]
            } else if s < a + b {
                arc([0.0, -1.0], 4.0, PI, TAU, (s - a) / b)
            } else {
                [4.0, -1.0 + (s - a - b)]
            }
        }
        _ => polyline(
            &[
                [-5.0, 5.0],
                [-2.5, -5.0],
                [0.0, 2.0],
                [2.5, -5.0],
                [5.0, 5.0],
            ],
            u,
        ),
    }
}

/// The point at arc-length fraction u of the polyline through `pts`.
fn polyline(pts: &[[f64; 2]], u: f64) -> [f64; 2] {
    let lengths: Vec<f64> = pts.windows(2).map(|w| dist(&w[0], &w[1])).collect();
    let mut s = u.clamp(0.0, 1.0) * lengths.iter().sum::<f64>();
    let last = lengths.len() - 1;
    for (i, (w, l)) in pts.windows(2).zip(&lengths).enumerate() {
        if s <= *l || i == last {
            let f = (s / l).min(1.0);
            return [
                w[0][0] + f * (w[1][0] - w[0][0]),
                w[0][1] + f * (w[1][1] - w[0][1]),
            ];
        }
        s -= l;
    }
    pts[pts.len() - 1]
}

const NAMES: [&str; 5] = ["C", "S", "Z", "U", "W"];

/// `count` synthetic letters of `demos` demonstrations of `n` samples.
fn synthetic_letters(seed: u64, count: usize, demos: usize, n: usize) -> Result<Vec<LetterData>> {
    (0..count.min(NAMES.len()))
        .map(|l| {
            let mut g = rng(seed, 100 + l as u64);
            let mut all = Vec::new();
            let mut contexts = Vec::new();
            for _ in 0..demos {
                let place = Transform::se2(
                    PI * symmetric(&mut g),
                    [10.0 * symmetric(&mut g), 10.0 * symmetric(&mut g)],
                )?;
                let local = synthetic_demo(l, n, &mut g);
                all.push(
                    local
                        .iter()
                        .map(|r| {
                            let x = place.apply(&[r[1], r[2]]);
                            [r[0], x[0], x[1]]
                        })
                        .collect(),
                );
                contexts.push(place);
            }
            Ok(LetterData {
                name: NAMES[l].to_string(),
                demos: all,
                contexts,
            })
        })
        .collect()
}

/// One demonstration of letter `l` in its local frame: smooth deformation,
/// time warp, a small scale and turn, and sample noise.
fn synthetic_demo(l: usize, n: usize, g: &mut StdRng) -> Vec<[f64; 3]> {
    let modes: Vec<[f64; 2]> = (0..3)
        .map(|_| [0.25 * normal(g), 0.25 * normal(g)])
        .collect();
    let warp = 0.15 * symmetric(g);
    let scale = 1.0 + 0.05 * normal(g);
    let (s, c) = (0.05 * normal(g)).sin_cos();
    grid(n)
        .into_iter()
        .map(|t| {
            let u = t + warp * t * (1.0 - t);
            let p = template(l, u);
            let mut q = [p[0], p[1]];
            for (j, m) in modes.iter().enumerate() {
                let w = ((j + 1) as f64 * PI * u).sin();
                q[0] += m[0] * w;
                q[1] += m[1] * w;
            }
            let x = scale * (c * q[0] - s * q[1]) + 0.02 * normal(g);
            let y = scale * (s * q[0] + c * q[1]) + 0.02 * normal(g);
            [t, x, y]
        })
        .collect()
}

// ---------------------------------------------------------------------------
// Modeling

/// Fits a letter to all but its last `held_out` demonstrations.
fn fit_letter(d: &LetterData, held_out: usize, times: &[f64]) -> Result<Letter> {
    let task = planar_task()?;
    let train_count = d.demos.len().saturating_sub(held_out).max(1);
    let frames: Vec<Frame> = d
        .contexts
        .iter()
        .map(|t| task.frame(t))
        .collect::<riepbd_tpgmm::Result<_>>()?;
    let train: Vec<Demonstration> = d.demos[..train_count]
        .iter()
        .zip(&frames)
        .map(|(rows, f)| {
            Demonstration::new(rows.iter().flatten().copied().collect(), vec![f.clone()])
        })
        .collect();
    let (model, _) = TpGmm::fit(&task, &train, &FitOptions::new(K))?;
    let local: Vec<Vec<[f64; 3]>> = d
        .demos
        .iter()
        .zip(&frames)
        .map(|(rows, f)| to_local(rows, f))
        .collect::<Result<_>>()?;
    let mean = mean_demo(&local[..train_count], times);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &mean {
        for a in 0..2 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let mut local_train = local;
    let local_held_out = local_train.split_off(train_count);
    Ok(Letter {
        name: d.name.clone(),
        model,
        local_train,
        local_held_out,
        mean,
        size: dist(&lo, &hi),
    })
}

/// Rows (t, x, y) seen in frame `f` (Ψ⁻¹ of eq. 4.10).
fn to_local(rows: &[[f64; 3]], f: &Frame) -> Result<Vec<[f64; 3]>> {
    rows.iter()
        .map(|r| {
            let y = f.inverse_apply(r)?;
            Ok([y[0], y[1], y[2]])
        })
        .collect()
}

/// The mean of `demos` on `times`, each linearly interpolated in t.
fn mean_demo(demos: &[Vec<[f64; 3]>], times: &[f64]) -> Vec<[f64; 2]> {
    times
        .iter()
        .map(|&t| {
            let s = demos.iter().fold([0.0; 2], |acc, d| {
                let p = interpolate(d, t);
                [acc[0] + p[0], acc[1] + p[1]]
            });
            [s[0] / demos.len() as f64, s[1] / demos.len() as f64]
        })
        .collect()
}

/// The position of rows (t, x, y) (t increasing) at time t, clamped at the ends.
fn interpolate(rows: &[[f64; 3]], t: f64) -> [f64; 2] {
    let i = rows.partition_point(|r| r[0] < t);
    if i == 0 {
        return [rows[0][1], rows[0][2]];
    }
    if i >= rows.len() {
        let r = rows[rows.len() - 1];
        return [r[1], r[2]];
    }
    let (a, b) = (rows[i - 1], rows[i]);
    let f = (t - a[0]) / (b[0] - a[0]);
    [a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])]
}

/// Rows (t, x, y) of a trajectory over `times` (positions only).
fn timed(times: &[f64], path: &[(f64, f64)]) -> Vec<f64> {
    times
        .iter()
        .zip(path)
        .flat_map(|(t, p)| [*t, p.0, p.1])
        .collect()
}

fn models_figure(letters: &[Letter]) -> Figure {
    let panels: Vec<Panel> = letters
        .iter()
        .take(MAX_DRAWN)
        .map(|l| {
            let mut c = Chart::new(&format!("letter {}: demonstrations and GMM", l.name))
                .labels("x", "y")
                .equal_aspect();
            for d in &l.local_train {
                c.thin_line(d.iter().map(|r| (r[1], r[2])).collect(), GREY);
            }
            draw_gmm(&mut c, l.model.frame_model(0), (1, 2), palette(0));
            c.into()
        })
        .collect();
    let cols = panels.len().min(3);
    Figure::grid(panels, cols)
}

// ---------------------------------------------------------------------------
// Synthesis

/// The contexts H1–H4 of Table 4.4: rigid R(θ), v (4.16) or affine
/// R(θ) diag(s), v (4.17) (the time entries are 1 and 0).
fn table_4_4(affine: bool) -> Result<Vec<Transform>> {
    let rows = [
        (PI / 5.0, [-10.0, 10.0], [0.3, 0.3]),
        (-PI / 5.0, [-10.0, -10.0], [1.3, 1.3]),
        (PI / 2.0, [10.0, 10.0], [0.3, 1.3]),
        (-PI / 2.0, [10.0, -10.0], [1.3, 0.3]),
    ];
    rows.iter()
        .map(|&(theta, v, s)| {
            let rigid = Transform::se2(theta, v)?;
            if !affine {
                return Ok(rigid);
            }
            // R(θ) diag(s): column j of R scaled by s_j.
            let r = rigid.linear();
            let q = [r[0] * s[0], r[1] * s[1], r[2] * s[0], r[3] * s[1]];
            Ok(Transform::affine(&q, &v)?)
        })
        .collect()
}

/// Draws the 1σ ellipses of letter `l`'s model contextualised by `t`.
fn draw_in_context(
    c: &mut Chart,
    l: &Letter,
    t: &Transform,
    colour: crate::plot::Rgb,
) -> Result<()> {
    let frame = l.model.task().frame(t)?;
    draw_gmm(c, &frame.gmm(l.model.frame_model(0))?, (1, 2), colour);
    Ok(())
}

/// The GMR mean of `l` in context `t` over `times`.
fn synthesise(l: &Letter, t: &Transform, times: &[f64]) -> Result<Vec<(f64, f64)>> {
    let frame = l.model.task().frame(t)?;
    let traj = l
        .model
        .synthesize(&[frame], times, &riepbd_tpgmm::SynthesisOptions::default())?;
    Ok(mean_path(&traj, (0, 1)))
}

fn synthesis_cases(letters: &[Letter], times: &[f64]) -> Result<Vec<SynthesisCase>> {
    let identity = Transform::identity(Group::Rigid, 2)?;
    let mut cases = Vec::new();
    for l in letters {
        let own = synthesise(l, &identity, times)?;
        for affine in [false, true] {
            for (h, t) in table_4_4(affine)?.iter().enumerate() {
                let syn = synthesise(l, t, times)?;
                let scale = (0.5 * t.log_abs_det()).exp();
                let error = syn
                    .iter()
                    .zip(&l.mean)
                    .map(|(s, m)| dist(&[s.0, s.1], &t.apply(m)))
                    .sum::<f64>()
                    / syn.len() as f64
                    / (scale * l.size);
                let equivariance = syn
                    .iter()
                    .zip(&own)
                    .map(|(s, o)| dist(&[s.0, s.1], &t.apply(&[o.0, o.1])))
                    .fold(0.0, f64::max)
                    / (scale * l.size);
                cases.push(SynthesisCase {
                    letter: l.name.clone(),
                    hypothesis: h + 1,
                    affine,
                    error,
                    equivariance,
                });
            }
        }
    }
    Ok(cases)
}

fn synthesis_figure(letters: &[Letter], times: &[f64]) -> Result<Figure> {
    let mut panels: Vec<Panel> = Vec::new();
    let drawn = &letters[..letters.len().min(MAX_DRAWN)];
    for affine in [false, true] {
        for l in drawn {
            let kind = if affine { "affine" } else { "rigid" };
            let mut c = Chart::new(&format!("{}: {kind} H1–H4", l.name))
                .labels("x", "y")
                .equal_aspect();
            draw_gmm(&mut c, l.model.frame_model(0), (1, 2), GREY);
            for (h, t) in table_4_4(affine)?.iter().enumerate() {
                draw_in_context(&mut c, l, t, palette(h))?;
                let label = format!("H{}", h + 1);
                c.line(
                    synthesise(l, t, times)?,
                    palette(h),
                    (std::ptr::eq(l, &drawn[0])).then_some(label.as_str()),
                );
            }
            panels.push(c.into());
        }
    }
    Ok(Figure::grid(panels, drawn.len()))
}

// ---------------------------------------------------------------------------
// Inference

/// The transforms inferred by the thesis's procedure, per letter and hypothesis.
type InferredContexts = Vec<Vec<Transform>>;

fn inference_cases(
    run: &Run,
    letters: &[Letter],
    times: &[f64],
) -> Result<(Vec<InferenceCase>, InferredContexts)> {
    let truths = table_4_4(false)?;
    let procedures = [
        ("thesis", InferenceOptions::thesis(Group::Rigid, 10.0, 3)),
        ("multistart", InferenceOptions::new(Group::Rigid)),
    ];
    let mut cases = Vec::new();
    let mut inferred = Vec::new();
    let bar = run.progress(letters.len() as u64, "inferring contexts");
    for l in letters {
        let mut per_letter = Vec::new();
        for (h, truth) in truths.iter().enumerate() {
            let data = timed(times, &synthesise(l, truth, times)?);
            for (name, opts) in &procedures {
                let got = infer(&l.model, &data, opts)?;
                let t = got.transforms.into_iter().next().ok_or_else(|| {
                    ExperimentError::Data("inference returned no transform".into())
                })?;
                let (da, dv) = planar_error(truth, &t);
                cases.push(InferenceCase {
                    letter: l.name.clone(),
                    hypothesis: h + 1,
                    procedure: name,
                    angle_error: da,
                    translation_error_rel: dv / l.size,
                    recovered: da < ANGLE_OK && dv < TRANSLATION_OK * l.size,
                    iterations: got.iterations,
                });
                if *name == "thesis" {
                    per_letter.push(t);
                }
            }
        }
        inferred.push(per_letter);
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok((cases, inferred))
}

fn inference_figure(
    letters: &[Letter],
    times: &[f64],
    inferred: &InferredContexts,
) -> Result<Figure> {
    let truths = table_4_4(false)?;
    let mut panels: Vec<Panel> = Vec::new();
    for (l, got) in letters.iter().zip(inferred).take(MAX_DRAWN) {
        let mut c = Chart::new(&format!(
            "{}: inferred (opaque) vs true contexts (thesis procedure)",
            l.name
        ))
        .labels("x", "y")
        .equal_aspect();
        draw_gmm(&mut c, l.model.frame_model(0), (1, 2), GREY);
        for (h, (truth, t)) in truths.iter().zip(got).enumerate() {
            c.thin_line(synthesise(l, truth, times)?, palette(h));
            draw_in_context(&mut c, l, t, palette(h))?;
            draw_planar_frame(&mut c, truth, 0.3 * l.size, GREY);
            draw_planar_frame(&mut c, t, 0.3 * l.size, palette(h));
            let (a, b) = (truth.translation_part(), t.translation_part());
            c.segment((a[0], a[1]), (b[0], b[1]), palette(h));
        }
        panels.push(c.into());
    }
    let cols = panels.len().min(3);
    Ok(Figure::grid(panels, cols))
}

// ---------------------------------------------------------------------------
// Classification

/// Accuracy, the row-normalised confusion matrix and the log-likelihood
/// margins (best minus second best, per sample) of the correct answers.
fn classify(run: &Run, letters: &[Letter]) -> Result<(f64, Vec<Vec<f64>>, Vec<f64>)> {
    let library: Vec<&TpGmm> = letters.iter().map(|l| &l.model).collect();
    let mut g = rng(run.seed(), 7);
    let n = letters.len();
    let mut confusion = vec![vec![0.0; n]; n];
    let (mut correct, mut total) = (0usize, 0usize);
    let mut margins = Vec::new();
    let bar = run.progress(n as u64, "classifying held-out demonstrations");
    for (i, l) in letters.iter().enumerate() {
        for d in &l.local_held_out {
            let motion = Transform::se2(
                PI / 3.0 * symmetric(&mut g),
                [8.0 * symmetric(&mut g), 8.0 * symmetric(&mut g)],
            )?;
            let data: Vec<f64> = d
                .iter()
                .flat_map(|r| {
                    let x = motion.apply(&[r[1], r[2]]);
                    [r[0], x[0], x[1]]
                })
                .collect();
            let r = recognize(
                &library,
                &data,
                &InferenceOptions::new(Group::Rigid),
                f64::NEG_INFINITY,
            )?;
            confusion[i][r.best] += 1.0;
            total += 1;
            if r.best == i {
                correct += 1;
                let mut ll = r.log_likelihoods.clone();
                ll.sort_by(|a, b| b.total_cmp(a));
                margins.push(ll.get(1).map_or(f64::INFINITY, |second| ll[0] - second));
            }
        }
        let row_total: f64 = confusion[i].iter().sum();
        if row_total > 0.0 {
            confusion[i].iter_mut().for_each(|v| *v /= row_total);
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok((correct as f64 / total.max(1) as f64, confusion, margins))
}
