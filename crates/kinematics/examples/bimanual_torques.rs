//! Baxter's two arms, as in the bimanual skills of thesis §3.4: reach a pair
//! of hand poses by covariance-weighted IK, then turn a tangent-space control
//! command u ∈ R¹² on (R³ × Quat)² into the 14 joint torques of eq. (3.10).
//!
//! Run with `cargo run -p riepbd-kinematics --example bimanual_torques`.

use riepbd_kinematics::ik::{self, IkOptions, IkTarget};
use riepbd_kinematics::{KinematicsError, TangentForce, robots};

fn main() -> Result<(), KinematicsError> {
    let arms = robots::multi_chain("baxter/bimanual")?;
    // Targets: the hands of a reference posture, held 10 cm apart in y.
    let reference = [
        -0.3, -0.5, 0.2, 1.2, -0.1, 0.9, 0.0, 0.3, -0.5, -0.2, 1.2, 0.1, 0.9, 0.0,
    ];
    let targets = arms.poses(&reference)?;
    // A covariance that keeps both hands' heights tight (σ = 5 mm) and lets
    // the orientation about the vertical drift (σ = 0.3 half-radians).
    let mut sigma = vec![0.0; 144];
    for arm in 0..2 {
        let o = 6 * arm;
        for (k, s) in [0.02, 0.02, 0.005, 0.05, 0.05, 0.3].iter().enumerate() {
            sigma[(o + k) * 12 + o + k] = s * s;
        }
    }
    let target = IkTarget::multi_with_covariance(targets.clone(), &sigma)?;
    let solution = ik::solve_multi(&arms, &target, &[0.0; 14], &IkOptions::default())?;
    println!(
        "IK: {} iterations, {} restarts, weighted error {:.1e}",
        solution.iterations, solution.restarts, solution.weighted_error
    );

    // The controller's output: lift both hands with 5 N and turn the left
    // one gently about its own z axis (u_β is dual to β = ω_body / 2).
    let u = [
        TangentForce::new([0.0, 0.0, 5.0], [0.0, 0.0, 0.4]),
        TangentForce::new([0.0, 0.0, 5.0], [0.0; 3]),
    ];
    let tau = arms.task_space_torques(&solution.q, &u)?;
    let gravity = arms.gravity_torques(&solution.q)?;
    for (i, chain) in arms.chains().iter().enumerate() {
        for (k, name) in chain.joint_names().iter().enumerate() {
            let j = 7 * i + k;
            println!(
                "{name:>8}: q = {:+.3} rad, τ_g = {:+8.3} N·m, τ = {:+8.3} N·m",
                solution.q[j],
                gravity.as_slice()[j],
                tau.as_slice()[j]
            );
        }
    }
    Ok(())
}
