//! # riepbd-tpgmm
//!
//! The Riemannian task-parameterized Gaussian mixture model of thesis
//! chapter 4: a skill demonstrated in several contexts, each a set of P frames
//! attached to objects, is modelled in the frames, synthesised in a new
//! context, and the context of an observed motion is inferred.
//!
//! | thesis | here |
//! |---|---|
//! | groups of Table 4.2 | [`Group`], [`Transform`] |
//! | task parameters (4.5)–(4.10), Table 4.3 | [`Frame`], [`TaskSpace::frame`] |
//! | modeling, Alg. 4.1 | [`TpGmm::fit`], [`ModelKind`] |
//! | synthesis, Alg. 4.2 | [`TpGmm::synthesizer`], [`Synthesizer`] |
//! | context inference (4.11)–(4.15) | [`infer`], [`InferenceOptions`] |
//! | state order as an HMM (§4.6, §6.2.1) | [`StateOrder`], [`InferenceOptions::hmm`] |
//! | recognition (Table 4.1) | [`recognize`] |
//! | context likelihood (§4.4.2) | [`ContextDistribution`] |
#![warn(missing_docs)]

mod error;
pub mod frame;
pub mod hmm;
pub mod inference;
pub mod model;
pub mod recognition;
pub mod synthesis;
pub mod task;
pub mod transform;

pub use error::{Result, TpGmmError};
pub use frame::Frame;
pub use hmm::StateOrder;
pub use inference::{InferenceOptions, Inferred, Starts, infer};
pub use model::{
    DemoFrames, Demonstration, FORMAT_VERSION, FitOptions, FitReport, InitMethod, Invariance,
    ModelKind, TpGmm,
};
pub use recognition::{ContextDistribution, Recognition, recognize};
pub use synthesis::{Constraints, OutOfRange, SynthesisOptions, Synthesizer, Trajectory};
pub use task::{Role, TaskSpace};
pub use transform::{Group, Transform};
