//! Replays every committed fuzz input under `cargo test`: the seeds each
//! target starts from (`fuzz/seeds/<target>/`) and every input a fuzzer
//! found to crash, hang or abort (`fuzz/regressions/<target>/`, committed
//! with the fix). Each must now run to its end: an error from riepbd is a
//! correct answer, a panic fails this test.

use std::path::{Path, PathBuf};

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz")
}

/// The files of `dir`, sorted; none when it does not exist.
fn inputs(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .map(|e| e.expect("a readable folder").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

#[test]
fn every_seed_and_regression_input_runs_to_its_end() {
    for target in riepbd_fuzzing::TARGETS {
        let seeds = inputs(&fuzz_dir().join("seeds").join(target));
        assert!(
            !seeds.is_empty(),
            "fuzz/seeds/{target}/ holds no seed (they are committed with the targets)"
        );
        let found = inputs(&fuzz_dir().join("regressions").join(target));
        for file in seeds.iter().chain(&found) {
            let data = std::fs::read(file).unwrap();
            let run = std::panic::catch_unwind(|| riepbd_fuzzing::run(target, &data));
            assert!(run.is_ok(), "{target} panics on {}", file.display());
        }
        eprintln!(
            "{target}: {} seeds, {} regressions",
            seeds.len(),
            found.len()
        );
    }
}
