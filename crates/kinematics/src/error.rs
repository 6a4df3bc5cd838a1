//! The error type of every kinematics operation.
//!
//! Each variant names the URDF element (link or joint, by name) or the value
//! that went wrong, so a message tells the user which line of which file to fix.
//! Wrong lengths, non-finite inputs and options out of range are the shared
//! [`InputError`] leaves of riepbd.

use riepbd_manifold_core::InputError;

/// Everything that can go wrong in `riepbd-kinematics`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// A URDF file could not be read.
    #[error("cannot read URDF file {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The text is not well-formed URDF XML (truncated file, unclosed element,
    /// missing required attribute, unparsable number).
    #[error("malformed URDF in {source_name}: {message}")]
    Xml {
        /// The file name, or `"<string>"`.
        source_name: String,
        /// The XML parser's message.
        message: String,
    },
    /// The document ends inside an element (a truncated file).
    #[error("URDF in {source_name} ends inside {element} opened at line {line} (truncated file?)")]
    Truncated {
        /// The file name, or `"<string>"`.
        source_name: String,
        /// The innermost element left open, e.g. "joint `j2`".
        element: String,
        /// The line where it opens.
        line: usize,
    },
    /// A numeric attribute holds something that is not a list of numbers of
    /// the right length.
    #[error(
        "{element}, line {line}: `{attribute}` is \"{text}\" but {expected} number(s) are expected"
    )]
    BadNumber {
        /// The element, e.g. "joint `j2`" or "inertial of link `l1`".
        element: String,
        /// The tag and attribute, e.g. "origin xyz".
        attribute: String,
        /// The attribute's text.
        text: String,
        /// How many numbers it must hold.
        expected: usize,
        /// The line.
        line: usize,
    },
    /// The document holds no `<link>`.
    #[error("URDF robot `{robot}` has no links")]
    NoLinks {
        /// The robot's name.
        robot: String,
    },
    /// Two links have the same name.
    #[error("link `{link}` is defined twice")]
    DuplicateLink {
        /// The repeated name.
        link: String,
    },
    /// Two joints have the same name.
    #[error("joint `{joint}` is defined twice")]
    DuplicateJoint {
        /// The repeated name.
        joint: String,
    },
    /// A joint names a parent or child link that does not exist.
    #[error("joint `{joint}` has unknown {role} link `{link}`")]
    UnknownLink {
        /// The joint.
        joint: String,
        /// `"parent"` or `"child"`.
        role: &'static str,
        /// The missing link's name.
        link: String,
    },
    /// A link is the child of two joints (the URDF must be a tree).
    #[error("link `{link}` is the child of both joint `{first}` and joint `{second}`")]
    MultipleParents {
        /// The link.
        link: String,
        /// The first joint naming it as child.
        first: String,
        /// The second joint naming it as child.
        second: String,
    },
    /// The joints form a loop, so the URDF has no root.
    #[error("the joints form a loop through link `{link}`; a URDF must be a tree")]
    Cycle {
        /// A link on the loop.
        link: String,
    },
    /// The URDF has several links without a parent joint.
    #[error("URDF has several roots (`{first}` and `{second}`); a URDF must be one tree")]
    SeveralRoots {
        /// One root link.
        first: String,
        /// Another root link.
        second: String,
    },
    /// A number in the URDF is NaN or infinite.
    #[error("{element} has the non-finite value {value} in `{attribute}` (entry {index})")]
    NonFinite {
        /// The element, e.g. "joint `wam/base_yaw_joint`" or "inertial of link `x`".
        element: String,
        /// The attribute, e.g. "origin xyz".
        attribute: &'static str,
        /// Index of the entry within the attribute.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A moving joint's axis is the zero vector.
    #[error("joint `{joint}` has a zero axis")]
    ZeroAxis {
        /// The joint.
        joint: String,
    },
    /// A joint type this crate does not model.
    #[error(
        "joint `{joint}` has the unsupported type `{kind}` (supported: fixed, revolute, continuous, prismatic)"
    )]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A moving joint has no `<limit>` element (or one with every value zero).
    #[error(
        "{kind} joint `{joint}` has no <limit> (effort and velocity limits are required; lower and upper too for revolute and prismatic joints)"
    )]
    MissingLimits {
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: &'static str,
    },
    /// A joint's lower limit is above its upper limit.
    #[error("joint `{joint}` has lower limit {lower} above upper limit {upper}")]
    InvalidLimits {
        /// The joint.
        joint: String,
        /// The lower limit.
        lower: f64,
        /// The upper limit.
        upper: f64,
    },
    /// A link has a negative mass.
    #[error("link `{link}` has the negative mass {mass}")]
    NegativeMass {
        /// The link.
        link: String,
        /// The mass.
        mass: f64,
    },
    /// A link name given to select a chain or a frame is not in the robot.
    #[error("robot `{robot}` has no link `{link}`")]
    LinkNotFound {
        /// The robot.
        robot: String,
        /// The name asked for.
        link: String,
    },
    /// The tip link is not a descendant of the root link.
    #[error("link `{tip}` is not below link `{root}` in robot `{robot}`")]
    TipNotUnderRoot {
        /// The robot.
        robot: String,
        /// The root asked for.
        root: String,
        /// The tip asked for.
        tip: String,
    },
    /// A link asked for is not rigidly attached to a body of the chain.
    #[error("link `{link}` does not move rigidly with any body of the chain {root} -> {tip}")]
    LinkNotOnChain {
        /// The link.
        link: String,
        /// The chain's root.
        root: String,
        /// The chain's tip.
        tip: String,
    },
    /// No built-in chain has this name.
    #[error("no built-in chain `{name}` (known: {known})")]
    UnknownChain {
        /// The name asked for.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
    /// Chains combined into one multi-arm system share a moving joint.
    #[error("chains {first} and {second} share the moving joint `{joint}`")]
    SharedJoint {
        /// Index of the first chain.
        first: usize,
        /// Index of the second chain.
        second: usize,
        /// The shared joint.
        joint: String,
    },
    /// A value given to an operation is wrongly sized or not finite, or an
    /// option is out of its range (the shared leaves of riepbd).
    #[error(transparent)]
    Input(#[from] InputError),
    /// A quaternion given as an input is not of unit norm.
    #[error("{what} is not a unit quaternion (norm {norm})")]
    NotUnitQuaternion {
        /// Which value.
        what: &'static str,
        /// Its norm.
        norm: f64,
    },
    /// A weight (precision) matrix is not symmetric positive semi-definite.
    #[error("{what} is not symmetric positive semi-definite: {reason}")]
    InvalidWeight {
        /// Which matrix.
        what: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// Inverse kinematics stopped at its iteration cap.
    #[error(
        "inverse kinematics did not converge: weighted error {error:e} after {iterations} iterations and {restarts} restarts (tolerance {tolerance:e}); the target may be unreachable within the joint limits"
    )]
    IkNotConverged {
        /// Iterations of the best attempt.
        iterations: usize,
        /// Restarts tried.
        restarts: usize,
        /// The best weighted error reached.
        error: f64,
        /// The tolerance asked for.
        tolerance: f64,
    },
}
