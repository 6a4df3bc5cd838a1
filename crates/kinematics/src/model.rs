//! The immutable robot description read from a URDF: links with their
//! inertials, joints with their origins, axes and limits, and the tree.

use std::collections::HashMap;
use std::path::Path;

use crate::KinematicsError;
use crate::transform::Transform;

/// The motion a joint allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum JointKind {
    /// No motion: the child is rigidly attached to the parent.
    Fixed,
    /// Rotation about the axis within `[lower, upper]`.
    Revolute,
    /// Rotation about the axis without position limits.
    Continuous,
    /// Translation along the axis within `[lower, upper]`.
    Prismatic,
}

impl JointKind {
    /// The URDF name of the type.
    #[must_use]
    pub fn urdf_name(self) -> &'static str {
        match self {
            Self::Fixed => "fixed",
            Self::Revolute => "revolute",
            Self::Continuous => "continuous",
            Self::Prismatic => "prismatic",
        }
    }

    /// Whether the joint has a degree of freedom.
    #[must_use]
    pub fn is_moving(self) -> bool {
        !matches!(self, Self::Fixed)
    }
}

/// A joint's limits: position range (±∞ for continuous joints), effort and
/// velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lowest position (rad or m).
    pub lower: f64,
    /// Highest position (rad or m).
    pub upper: f64,
    /// Largest effort (N·m or N).
    pub effort: f64,
    /// Largest speed (rad/s or m/s).
    pub velocity: f64,
}

impl Limits {
    /// The position range to sample configurations from: the limits, or
    /// [−π, π] where a limit is infinite (continuous joints).
    #[must_use]
    pub fn sampling_range(&self) -> (f64, f64) {
        let pi = std::f64::consts::PI;
        let lo = if self.lower.is_finite() {
            self.lower
        } else {
            -pi
        };
        let hi = if self.upper.is_finite() {
            self.upper
        } else {
            pi
        };
        (lo, hi)
    }
}

/// The mass properties of a link: mass, centre of mass and rotational inertia
/// about the centre of mass, in the link frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass in the link frame, row-major
    /// (kg·m²), rotated from the URDF's inertial frame.
    pub inertia: [f64; 9],
}

/// A link of the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// The URDF name.
    pub name: String,
    /// Mass properties, if the URDF gives any.
    pub inertial: Option<Inertial>,
    /// Index of the joint whose child this link is (`None` for the root).
    pub parent_joint: Option<usize>,
    /// Indices of the joints whose parent this link is.
    pub child_joints: Vec<usize>,
}

/// A joint of the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// The URDF name.
    pub name: String,
    /// The motion it allows.
    pub kind: JointKind,
    /// Index of the parent link.
    pub parent: usize,
    /// Index of the child link.
    pub child: usize,
    /// Pose of the joint frame in the parent link frame (URDF `<origin>`).
    pub origin: Transform,
    /// Unit axis in the joint frame (URDF `<axis>`, normalised).
    pub axis: [f64; 3],
    /// Limits (`None` for fixed joints).
    pub limits: Option<Limits>,
}

/// An immutable robot description: the tree of links and joints of a URDF.
///
/// Built once by [`Robot::from_urdf_str`] or [`Robot::from_urdf_file`], which
/// validate every number and every reference; chains are then selected with
/// [`Robot::chain`].
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    name: String,
    links: Vec<Link>,
    joints: Vec<Joint>,
    root: usize,
    link_index: HashMap<String, usize>,
}

impl Robot {
    /// Reads a URDF document from a string.
    ///
    /// # Errors
    /// [`KinematicsError::Truncated`] for a document that ends inside an
    /// element, [`KinematicsError::BadNumber`] for a numeric attribute that is
    /// not a list of numbers, [`KinematicsError::Xml`] for other malformed
    /// XML, and structured errors naming the element for everything checked
    /// on the tree: duplicate or unknown links and joints, a link with two
    /// parents, loops, several roots, NaN or infinite numbers, zero axes,
    /// unsupported joint types (floating, planar, spherical), moving joints
    /// without limits or with lower > upper, negative masses.
    pub fn from_urdf_str(urdf: &str) -> Result<Self, KinematicsError> {
        Self::parse(urdf, "<string>")
    }

    /// Reads a URDF file.
    ///
    /// # Errors
    /// [`KinematicsError::Io`] when the file cannot be read, otherwise as
    /// [`Robot::from_urdf_str`].
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Self, KinematicsError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| KinematicsError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    fn parse(text: &str, source_name: &str) -> Result<Self, KinematicsError> {
        crate::scan::check(text, source_name)?;
        let parsed = urdf_rs::read_from_string(text).map_err(|e| KinematicsError::Xml {
            source_name: source_name.to_string(),
            message: e.to_string(),
        })?;
        Self::from_urdf(&parsed)
    }

    /// Builds the description from the parsed tree. Kept private so that
    /// urdf-rs types stay out of the public API (and every input passes the
    /// raw-text checks of `scan`).
    ///
    /// # Errors
    /// Structured errors naming the element: duplicate or unknown links and
    /// joints, a link with two parents, loops, several roots, NaN or infinite
    /// numbers, zero axes, unsupported joint types (floating, planar,
    /// spherical), moving joints without limits or with lower > upper, negative
    /// masses.
    fn from_urdf(urdf: &urdf_rs::Robot) -> Result<Self, KinematicsError> {
        if urdf.links.is_empty() {
            return Err(KinematicsError::NoLinks {
                robot: urdf.name.clone(),
            });
        }
        let mut link_index = HashMap::with_capacity(urdf.links.len());
        let mut links = Vec::with_capacity(urdf.links.len());
        for (i, l) in urdf.links.iter().enumerate() {
            if link_index.insert(l.name.clone(), i).is_some() {
                return Err(KinematicsError::DuplicateLink {
                    link: l.name.clone(),
                });
            }
            links.push(Link {
                name: l.name.clone(),
                inertial: inertial_of(l)?,
                parent_joint: None,
                child_joints: Vec::new(),
            });
        }
        let mut joint_names = HashMap::with_capacity(urdf.joints.len());
        let mut joints = Vec::with_capacity(urdf.joints.len());
        for (ji, j) in urdf.joints.iter().enumerate() {
            if joint_names.insert(j.name.clone(), ji).is_some() {
                return Err(KinematicsError::DuplicateJoint {
                    joint: j.name.clone(),
                });
            }
            let find = |role: &'static str, name: &str| {
                link_index
                    .get(name)
                    .copied()
                    .ok_or_else(|| KinematicsError::UnknownLink {
                        joint: j.name.clone(),
                        role,
                        link: name.to_string(),
                    })
            };
            let parent = find("parent", &j.parent.link)?;
            let child = find("child", &j.child.link)?;
            let joint = joint_of(j, parent, child)?;
            if let Some(first) = links[child].parent_joint {
                return Err(KinematicsError::MultipleParents {
                    link: links[child].name.clone(),
                    first: urdf.joints[first].name.clone(),
                    second: j.name.clone(),
                });
            }
            links[child].parent_joint = Some(ji);
            links[parent].child_joints.push(ji);
            joints.push(joint);
        }
        let roots: Vec<usize> = (0..links.len())
            .filter(|&i| links[i].parent_joint.is_none())
            .collect();
        let Some(&root) = roots.first() else {
            return Err(KinematicsError::Cycle {
                link: links[0].name.clone(),
            });
        };
        let robot = Self {
            name: urdf.name.clone(),
            links,
            joints,
            root,
            link_index,
        };
        // A link unreachable from every parentless link sits on a loop.
        robot.check_reachable()?;
        if let Some(&other) = roots.get(1) {
            return Err(KinematicsError::SeveralRoots {
                first: robot.links[root].name.clone(),
                second: robot.links[other].name.clone(),
            });
        }
        Ok(robot)
    }

    /// Every link must be reachable from the root; one that is not sits on a loop.
    fn check_reachable(&self) -> Result<(), KinematicsError> {
        let mut seen = vec![false; self.links.len()];
        let mut stack = vec![self.root];
        for (i, l) in self.links.iter().enumerate() {
            if l.parent_joint.is_none() {
                stack.push(i);
            }
        }
        while let Some(l) = stack.pop() {
            if std::mem::replace(&mut seen[l], true) {
                continue;
            }
            stack.extend(
                self.links[l]
                    .child_joints
                    .iter()
                    .map(|&j| self.joints[j].child),
            );
        }
        match seen.iter().position(|s| !s) {
            Some(l) => Err(KinematicsError::Cycle {
                link: self.links[l].name.clone(),
            }),
            None => Ok(()),
        }
    }

    /// The robot's name (URDF `<robot name>`).
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// All links, in URDF order.
    #[must_use]
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// All joints, in URDF order.
    #[must_use]
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The root link (the one without a parent joint).
    #[must_use]
    pub fn root(&self) -> &Link {
        &self.links[self.root]
    }

    /// The index of the link called `name`.
    ///
    /// # Errors
    /// [`KinematicsError::LinkNotFound`].
    pub fn link_index(&self, name: &str) -> Result<usize, KinematicsError> {
        self.link_index
            .get(name)
            .copied()
            .ok_or_else(|| KinematicsError::LinkNotFound {
                robot: self.name.clone(),
                link: name.to_string(),
            })
    }

    /// The joints on the path from link `root` down to link `tip`, in order.
    ///
    /// # Errors
    /// [`KinematicsError::LinkNotFound`] for an unknown name,
    /// [`KinematicsError::TipNotUnderRoot`] when `tip` is not a descendant of
    /// `root` (or equal to it).
    pub fn path(&self, root: &str, tip: &str) -> Result<Vec<usize>, KinematicsError> {
        let r = self.link_index(root)?;
        let mut l = self.link_index(tip)?;
        let mut path = Vec::new();
        while l != r {
            let Some(j) = self.links[l].parent_joint else {
                return Err(KinematicsError::TipNotUnderRoot {
                    robot: self.name.clone(),
                    root: root.to_string(),
                    tip: tip.to_string(),
                });
            };
            path.push(j);
            l = self.joints[j].parent;
        }
        path.reverse();
        Ok(path)
    }
}

fn finite<const N: usize>(
    element: impl FnOnce() -> String,
    attribute: &'static str,
    v: &[f64; N],
) -> Result<(), KinematicsError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(KinematicsError::NonFinite {
            element: element(),
            attribute,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

fn pose_of(
    element: impl Fn() -> String,
    pose: &urdf_rs::Pose,
) -> Result<Transform, KinematicsError> {
    finite(&element, "origin xyz", &pose.xyz.0)?;
    finite(&element, "origin rpy", &pose.rpy.0)?;
    Ok(Transform::from_xyz_rpy(pose.xyz.0, pose.rpy.0))
}

fn inertial_of(l: &urdf_rs::Link) -> Result<Option<Inertial>, KinematicsError> {
    let i = &l.inertial;
    let element = || format!("inertial of link `{}`", l.name);
    let frame = pose_of(element, &i.origin)?;
    let mass = i.mass.value;
    finite(element, "mass value", &[mass])?;
    let t = &i.inertia;
    let tensor = [
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    ];
    finite(element, "inertia", &tensor)?;
    if mass < 0.0 {
        return Err(KinematicsError::NegativeMass {
            link: l.name.clone(),
            mass,
        });
    }
    if mass == 0.0 && tensor.iter().all(|&x| x == 0.0) {
        // urdf-rs gives an absent <inertial> as all zeros.
        return Ok(None);
    }
    // I_link = R I_frame Rᵀ.
    let r = &frame.rotation;
    let ri = riepbd_manifold_core::rotation::mat3_mul(r, &tensor);
    let inertia = riepbd_manifold_core::rotation::mat3_mul(
        &ri,
        &riepbd_manifold_core::rotation::mat3_transpose(r),
    );
    Ok(Some(Inertial {
        mass,
        com: frame.translation,
        inertia,
    }))
}

fn joint_of(j: &urdf_rs::Joint, parent: usize, child: usize) -> Result<Joint, KinematicsError> {
    let element = || format!("joint `{}`", j.name);
    let origin = pose_of(element, &j.origin)?;
    let kind = match j.joint_type {
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        urdf_rs::JointType::Revolute => JointKind::Revolute,
        urdf_rs::JointType::Continuous => JointKind::Continuous,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        ref other => {
            return Err(KinematicsError::UnsupportedJoint {
                joint: j.name.clone(),
                kind: format!("{other:?}").to_lowercase(),
            });
        }
    };
    let mut axis = [0.0, 0.0, 1.0];
    let mut limits = None;
    if kind.is_moving() {
        let a = j.axis.xyz.0;
        finite(element, "axis xyz", &a)?;
        let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        if n == 0.0 {
            return Err(KinematicsError::ZeroAxis {
                joint: j.name.clone(),
            });
        }
        axis = a.map(|c| c / n);
        let l = &j.limit;
        let values = [l.lower, l.upper, l.effort, l.velocity];
        finite(element, "limit", &values)?;
        // urdf-rs gives an absent <limit> as all zeros; a joint that can
        // neither move nor exert a force is rejected as unlimited.
        let unset = match kind {
            JointKind::Continuous => l.effort == 0.0 && l.velocity == 0.0,
            _ => values.iter().all(|&v| v == 0.0),
        };
        if unset {
            return Err(KinematicsError::MissingLimits {
                joint: j.name.clone(),
                kind: kind.urdf_name(),
            });
        }
        let (lower, upper) = match kind {
            JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
            _ => (l.lower, l.upper),
        };
        if lower > upper {
            return Err(KinematicsError::InvalidLimits {
                joint: j.name.clone(),
                lower,
                upper,
            });
        }
        limits = Some(Limits {
            lower,
            upper,
            effort: l.effort,
            velocity: l.velocity,
        });
    }
    Ok(Joint {
        name: j.name.clone(),
        kind,
        parent,
        child,
        origin,
        axis,
        limits,
    })
}
