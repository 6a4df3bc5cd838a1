//! Looks for the shared data the tests of this crate need, by the lookup of
//! `riepbd-testkit` (`../shared` beside the workspace, or `RIEPBD_SHARED`;
//! `RIEPBD_LETTERS` for the letters), and sets a cfg per data set found
//! (`shared_letters`, `shared_reference_robots`). libtest cannot ignore a
//! test at run time, so a test needing a data set is marked
//! `#[cfg_attr(not(<cfg>), ignore = "…")]`: without the data it is reported
//! as ignored, not as passed.
//!
//! With `RIEPBD_REQUIRE_SHARED=1` (CI) a missing data set is a build error
//! naming the folders looked at. Cargo reruns this script when a variable
//! changes or a watched folder does, so data that appear later are noticed.

use std::path::Path;
use std::process::ExitCode;

#[path = "../testkit/src/shared_data.rs"]
#[allow(dead_code, unreachable_pub)]
mod shared_data;

use shared_data::{DataSet, ENV_VARS, REQUIRE_ENV};

fn main() -> ExitCode {
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-changed=../testkit/src/shared_data.rs");
    for name in ENV_VARS {
        println!("cargo::rerun-if-env-changed={name}");
    }
    let require = match std::env::var(REQUIRE_ENV).as_deref() {
        Err(_) | Ok("" | "0") => false,
        Ok("1") => true,
        Ok(other) => {
            eprintln!("error: {REQUIRE_ENV} must be 0 or 1, not `{other}`");
            return ExitCode::FAILURE;
        }
    };
    let Some(manifest) = std::env::var_os("CARGO_MANIFEST_DIR") else {
        eprintln!("error: CARGO_MANIFEST_DIR is not set: run this build script through cargo");
        return ExitCode::FAILURE;
    };
    // This crate is `crates/conformance`.
    let here = Path::new(&manifest);
    let root = here.ancestors().nth(2).unwrap_or(here);
    let mut missing = Vec::new();
    for data in DataSet::ALL {
        println!("cargo::rustc-check-cfg=cfg({})", data.cfg());
        match data.locate(root, |name| std::env::var_os(name)) {
            Ok(dir) => {
                println!("cargo::rustc-cfg={}", data.cfg());
                println!("cargo::rerun-if-changed={}", dir.display());
            }
            Err(m) => {
                for path in m.watch() {
                    println!("cargo::rerun-if-changed={}", path.display());
                }
                missing.push(m);
            }
        }
    }
    if require && !missing.is_empty() {
        for m in &missing {
            eprintln!("error: {REQUIRE_ENV}=1 and {m}");
        }
        return ExitCode::FAILURE;
    }
    for m in &missing {
        println!("cargo::warning=the tests that need it are ignored: {m}");
    }
    ExitCode::SUCCESS
}
