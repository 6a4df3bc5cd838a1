//! Every thesis experiment in a quick run, checked against what it must show.
//! One test binary for all demos: each separate binary would link the whole
//! crate and its plotting stack again.

mod support;

mod baxter_torques;
mod bimanual_pouring;
mod box_taping;
mod car_door;
mod letters;
mod peg_in_hole;
mod pick_and_place;
mod shared_control;
mod sphere_basics;
mod synergy_lqr;
