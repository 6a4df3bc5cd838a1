//! The robots of the thesis (Appendix B) with their named chains, from the
//! project's URDF models in `robots/`, embedded in the library.
//!
//! | name | robot | root → tip | joints |
//! |---|---|---|---|
//! | `baxter/left` | Baxter | `base` → `left_gripper` | 7 |
//! | `baxter/right` | Baxter | `base` → `right_gripper` | 7 |
//! | `baxter/bimanual` | Baxter | both arms, left then right | 14 |
//! | `wam` | Barrett WAM | `wam/base_link` → `wam/wrist_palm_stump_link` | 7 |
//! | `lwa4p` | Schunk LWA4P | `arm_base_link` → `arm_6_link` | 6 |
//!
//! The models are the project's own files in `robots/`, written from the
//! published figures; each file's header names its source and licence.
//! The LWA4P model carries the manufacturer package's placeholder inertials
//! (0.01 kg per link), so its gravity torques are those of the file, not of
//! the real arm.

use std::sync::OnceLock;

use crate::{Chain, KinematicsError, MultiChain, Robot};

/// `robots/baxter.urdf`.
pub const BAXTER_URDF: &str = include_str!("../robots/baxter.urdf");
/// `robots/wam7.urdf`.
pub const WAM7_URDF: &str = include_str!("../robots/wam7.urdf");
/// `robots/schunk_lwa4p.urdf`.
pub const SCHUNK_LWA4P_URDF: &str = include_str!("../robots/schunk_lwa4p.urdf");

/// The names of the built-in chains.
pub const CHAIN_NAMES: [&str; 5] = [
    "baxter/left",
    "baxter/right",
    "baxter/bimanual",
    "wam",
    "lwa4p",
];

fn cached(
    cell: &'static OnceLock<Result<Robot, KinematicsError>>,
    urdf: &str,
) -> Result<&'static Robot, KinematicsError> {
    cell.get_or_init(|| Robot::from_urdf_str(urdf))
        .as_ref()
        .map_err(Clone::clone)
}

/// The Baxter model (parsed once).
///
/// # Errors
/// Only if the embedded model were invalid (the tests check it is not).
pub fn baxter() -> Result<&'static Robot, KinematicsError> {
    static CELL: OnceLock<Result<Robot, KinematicsError>> = OnceLock::new();
    cached(&CELL, BAXTER_URDF)
}

/// The Barrett WAM model (parsed once).
///
/// # Errors
/// As [`baxter`].
pub fn wam() -> Result<&'static Robot, KinematicsError> {
    static CELL: OnceLock<Result<Robot, KinematicsError>> = OnceLock::new();
    cached(&CELL, WAM7_URDF)
}

/// The Schunk LWA4P model (parsed once).
///
/// # Errors
/// As [`baxter`].
pub fn lwa4p() -> Result<&'static Robot, KinematicsError> {
    static CELL: OnceLock<Result<Robot, KinematicsError>> = OnceLock::new();
    cached(&CELL, SCHUNK_LWA4P_URDF)
}

/// A serial built-in chain: `baxter/left`, `baxter/right`, `wam` or `lwa4p`.
///
/// # Errors
/// [`KinematicsError::UnknownChain`] for another name (`baxter/bimanual` is a
/// [`multi_chain`]).
pub fn chain(name: &str) -> Result<Chain, KinematicsError> {
    match name {
        "baxter/left" => baxter()?.chain("base", "left_gripper"),
        "baxter/right" => baxter()?.chain("base", "right_gripper"),
        "wam" => wam()?.chain("wam/base_link", "wam/wrist_palm_stump_link"),
        "lwa4p" => lwa4p()?.chain("arm_base_link", "arm_6_link"),
        _ => Err(unknown(name)),
    }
}

/// Any built-in chain as a [`MultiChain`]: `baxter/bimanual` (left arm, then
/// right arm), or one of the serial chains alone.
///
/// # Errors
/// [`KinematicsError::UnknownChain`] for an unknown name.
pub fn multi_chain(name: &str) -> Result<MultiChain, KinematicsError> {
    match name {
        "baxter/bimanual" => MultiChain::new(vec![chain("baxter/left")?, chain("baxter/right")?]),
        _ if CHAIN_NAMES.contains(&name) => MultiChain::new(vec![chain(name)?]),
        _ => Err(unknown(name)),
    }
}

fn unknown(name: &str) -> KinematicsError {
    KinematicsError::UnknownChain {
        name: name.to_string(),
        known: CHAIN_NAMES.join(", "),
    }
}
