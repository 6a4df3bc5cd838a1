//! The bodies of riepbd's fuzz targets: each takes arbitrary bytes, reads
//! them the way the command line reads a file of that kind, and goes on to
//! use what was read, so that a value the reader lets through but the
//! algorithms choke on is found too. Every one returns normally on every
//! input: an `Err` from riepbd is a correct answer to a bad file, a panic,
//! an abort or a hang is a bug.
//!
//! The coverage-guided targets in `fuzz/` (cargo-fuzz, libFuzzer) call
//! these functions; `tests/replay.rs` calls them on the committed seeds and
//! on every input a fuzzer found (`fuzz/regressions/<target>/`), so a fixed
//! crash stays fixed under plain `cargo test`.

#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

use riepbd::io::{ContextFile, Demonstrations, FramesFile, Table};
use riepbd::kinematics::Robot;
use riepbd::manifold::{SharedManifold, spec};
use riepbd::tpgmm::{Role, TaskSpace};

/// The fuzz targets, by the names of their folders under `fuzz/`.
pub const TARGETS: [&str; 5] = ["spec", "csv", "frames", "model", "urdf"];

/// Runs the target `name` on `data`.
///
/// # Panics
/// For an unknown target name (a bug of the caller, not of the input).
pub fn run(name: &str, data: &[u8]) {
    match name {
        "spec" => spec(data),
        "csv" => csv(data),
        "frames" => frames(data),
        "model" => model(data),
        "urdf" => urdf(data),
        other => panic!("no fuzz target `{other}` (the targets are {TARGETS:?})"),
    }
}

/// A manifold specification (`--manifold`): parsed, then its origin built,
/// checked, serialised and read back.
pub fn spec(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(m) = spec::parse(text) else {
        return;
    };
    let origin = m.origin();
    assert_eq!(origin.len(), m.ambient_dim(), "origin of {}", m.label());
    m.check(&origin)
        .unwrap_or_else(|e| panic!("the origin of {} is not a point: {e}", m.label()));
    let json = serde_json::to_string(&*m).expect("a parsed manifold serialises");
    let back: SharedManifold = serde_json::from_str(&json).expect("and reads back");
    assert!(*back == *m, "{json} reads back as {}", back.label());
}

/// The manifolds a demonstration file is read on: flat, curved, a matrix
/// manifold and a product with time.
fn csv_manifolds() -> Vec<SharedManifold> {
    ["R1*R3*Quat", "S2", "SPD2", "R1*R2"]
        .iter()
        .map(|s| spec::parse(s).expect("a valid spec"))
        .collect()
}

/// A demonstration CSV file (`fit --data`): read into a table, then into
/// the demonstrations of a few manifolds, as a whole and in chunks.
pub fn csv(data: &[u8]) {
    let path = PathBuf::from("fuzz.csv");
    let Ok(table) = Table::from_reader(path, data) else {
        return;
    };
    for m in csv_manifolds() {
        if let Ok(demos) = Demonstrations::from_table(&table, &*m, None, "demo") {
            let points = demos.all_points();
            assert_eq!(points.len() % m.ambient_dim(), 0);
            let rows = points.len() / m.ambient_dim();
            assert_eq!(demos.lengths().iter().sum::<usize>(), rows);
            for row in points.chunks_exact(m.ambient_dim()) {
                m.check(row).expect("a point read is on the manifold");
            }
        }
    }
}

/// The task spaces frames are read on: planar and spatial poses with time.
fn task_spaces() -> Vec<TaskSpace> {
    [
        ("R1*R2", vec![Role::Time, Role::Position]),
        (
            "R1*R3*Quat",
            vec![Role::Time, Role::Position, Role::Orientation],
        ),
    ]
    .into_iter()
    .map(|(s, roles)| TaskSpace::new(spec::parse(s).expect("a valid spec"), roles).unwrap())
    .collect()
}

/// A frames file (`tp fit --frames`) and a context file (`tp synth
/// --frames`): parsed, then every frame built on each task space and used
/// on the task space's origin.
pub fn frames(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("fuzz.json");
    let mut specs = Vec::new();
    if let Ok(file) = FramesFile::from_json(text, path) {
        specs.extend(file.demos.into_iter().flat_map(|(_, f)| f));
    }
    if let Ok(file) = ContextFile::from_json(text, path) {
        specs.extend(file.frames);
    }
    for task in task_spaces() {
        let origin = task.manifold().origin();
        for s in &specs {
            if let Ok(frame) = s.frame(&task)
                && let Ok(y) = frame.inverse_apply(&origin)
            {
                assert_eq!(y.len(), origin.len());
            }
        }
    }
}

/// A model file (`regress --model`, `tp synth --model`, `inspect`): read
/// and summarised as `riepbd inspect` does.
pub fn model(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = riepbd_cli::inspect_model_text(text, Path::new("fuzz.json"));
}

/// A URDF document (`Robot::from_urdf_file`): parsed, then every chain from
/// the root to a link evaluated at the zero configuration: pose, Jacobian
/// and gravity torques.
pub fn urdf(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(robot) = Robot::from_urdf_str(text) else {
        return;
    };
    let root = robot.root().name.clone();
    for link in robot.links() {
        let Ok(chain) = robot.chain(&root, &link.name) else {
            continue;
        };
        let q = chain.clamp_to_limits(&vec![0.0; chain.dof()]);
        let _ = chain.fk(&q);
        let _ = chain.jacobian(&q);
        let _ = chain.gravity_torques(&q);
    }
}
