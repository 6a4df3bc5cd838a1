//! Inverse kinematics (placeholder during development).
