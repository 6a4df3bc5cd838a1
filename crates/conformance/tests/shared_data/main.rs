//! The tests on the shared real data (`../shared` beside the workspace, or
//! `RIEPBD_SHARED`), in one binary. A test that needs a data set is ignored
//! when the build script did not find it (`#[cfg_attr(not(shared_…), ignore)]`),
//! so a machine without the data reports it as ignored, not as passed; with
//! `RIEPBD_REQUIRE_SHARED=1` the missing data fail the build instead.

// The TP-GMM test helpers (planar task, letter files, rigid errors), shared
// with riepbd-tpgmm's own tests and benchmarks.
#[path = "../../../tpgmm/tests/integration/common/mod.rs"]
mod common;

mod letters;
mod letters_demo;
mod reference_robots;

use std::path::PathBuf;

use riepbd_testkit::shared_data::Missing;

/// The folder of a data set, or a panic naming where it was looked for (a
/// test run with `--ignored` on a machine without the data).
fn data_dir(found: Result<PathBuf, Missing>) -> PathBuf {
    found.unwrap_or_else(|missing| panic!("{missing}"))
}
