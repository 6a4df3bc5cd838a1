#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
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
pub use inference::{FrameUncertainty, InferenceOptions, Inferred, Starts, infer};
pub use model::{
    DemoFrames, Demonstration, FORMAT_VERSION, FitOptions, FitReport, InitMethod, Invariance,
    ModelKind, TpGmm, constant_frames,
};
pub use recognition::{ContextDistribution, Recognition, recognize};
pub use synthesis::{Constraints, OutOfRange, SynthesisOptions, Synthesizer, Trajectory};
pub use task::{Role, TaskSpace};
pub use transform::{Group, Transform};
