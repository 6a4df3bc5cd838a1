//! What the torque demos share: splitting a tangent-space command on
//! (R³ × Quat)^k into per-hand forces for eq. (3.10), and the use of the
//! URDF effort limits.

use riepbd_kinematics::TangentForce;

/// The tangent force of hand `h` in a command of 6 numbers per hand
/// (position part, then the part dual to β = ω_body / 2).
pub(crate) fn hand_force(u: &[f64], h: usize) -> TangentForce {
    let f = &u[6 * h..6 * h + 6];
    TangentForce::new([f[0], f[1], f[2]], [f[3], f[4], f[5]])
}

/// The largest |τ_j| / effort_j over the joints with a positive limit.
pub(crate) fn effort_ratio(tau: &[f64], efforts: &[f64]) -> f64 {
    tau.iter()
        .zip(efforts)
        .filter(|(_, e)| **e > 0.0)
        .map(|(t, e)| t.abs() / e)
        .fold(0.0, f64::max)
}
