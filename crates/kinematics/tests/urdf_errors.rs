//! Bad URDFs give structured errors naming the element at fault.

use riepbd_kinematics::{KinematicsError, Robot, robots};
use riepbd_manifold_core::InputError;

const GOOD: &str = r#"<?xml version="1.0"?>
<robot name="two">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0.1 0 0"/><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <joint name="j2" type="continuous">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0.2 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="5" velocity="2"/>
  </joint>
  <link name="l2"/>
</robot>
"#;

fn load(text: &str) -> Result<Robot, KinematicsError> {
    Robot::from_urdf_str(text)
}

#[test]
fn the_good_file_loads() {
    let r = load(GOOD).unwrap();
    assert_eq!(r.name(), "two");
    let c = r.chain("base", "l2").unwrap();
    assert_eq!(c.dof(), 2);
    assert_eq!(c.limits()[1].lower, f64::NEG_INFINITY);
}

#[test]
fn truncated_file() {
    // Cut inside the inertial of l1: the innermost open element is named.
    let cut = GOOD.find("<mass").unwrap() + 3;
    let err = load(&GOOD[..cut]).unwrap_err();
    assert_eq!(
        err,
        KinematicsError::Truncated {
            source_name: "<string>".into(),
            element: "inertial of link `l1`".into(),
            line: 12,
        }
    );
    assert!(err.to_string().contains("truncated"), "{err}");
    // Cut inside joint j2.
    let cut = GOOD.find(r#"<axis xyz="0 1 0"/>"#).unwrap();
    assert!(matches!(
        load(&GOOD[..cut]),
        Err(KinematicsError::Truncated { ref element, .. }) if element == "joint `j2`"
    ));
    for cut in [GOOD.len() / 2, GOOD.len() - 10, 60, 5] {
        let err = load(&GOOD[..cut]).unwrap_err();
        assert!(
            matches!(err, KinematicsError::Truncated { .. }),
            "{cut}: {err}"
        );
    }
    assert!(matches!(load(""), Err(KinematicsError::Xml { .. })));
    let mismatched = GOOD.replace("</inertial>", "</link>");
    assert!(
        matches!(load(&mismatched), Err(KinematicsError::Xml { ref message, .. }) if message.contains("inertial of link `l1`"))
    );
}

#[test]
fn number_lists_with_a_word_in_them() {
    // urdf-rs alone would skip the "x" and read (0.2, 0, 0).
    let bad = GOOD.replace(r#"<origin xyz="0.2 0 0"/>"#, r#"<origin xyz="0.2 x 0 0"/>"#);
    let err = load(&bad).unwrap_err();
    assert_eq!(
        err,
        KinematicsError::BadNumber {
            element: "joint `j2`".into(),
            attribute: "origin xyz".into(),
            text: "0.2 x 0 0".into(),
            expected: 3,
            line: 17,
        }
    );
    let bad = GOOD.replace(r#"effort="5""#, r#"effort="five""#);
    assert!(
        matches!(load(&bad), Err(KinematicsError::BadNumber { ref attribute, .. }) if attribute == "limit effort")
    );
    let bad = GOOD.replace(
        r#"<origin xyz="0 0 0.1" rpy="0 0 0"/>"#,
        r#"<origin xyz="0 0.1" rpy="0 0 0"/>"#,
    );
    assert!(
        matches!(load(&bad), Err(KinematicsError::BadNumber { ref element, expected: 3, .. }) if element == "joint `j1`")
    );
}

#[test]
fn missing_file_names_the_path() {
    let err = Robot::from_urdf_file("/nonexistent/robot.urdf").unwrap_err();
    assert!(
        matches!(err, KinematicsError::Io { ref path, .. } if path == "/nonexistent/robot.urdf")
    );
}

#[test]
fn joint_with_unknown_parent() {
    let bad = GOOD.replace(r#"<parent link="l1"/>"#, r#"<parent link="l7"/>"#);
    let err = load(&bad).unwrap_err();
    assert_eq!(
        err,
        KinematicsError::UnknownLink {
            joint: "j2".into(),
            role: "parent",
            link: "l7".into()
        }
    );
    assert!(err.to_string().contains("j2") && err.to_string().contains("l7"));
}

#[test]
fn nan_origin() {
    let bad = GOOD.replace(r#"<origin xyz="0.2 0 0"/>"#, r#"<origin xyz="0.2 nan 0"/>"#);
    let err = load(&bad).unwrap_err();
    match &err {
        KinematicsError::NonFinite {
            element,
            attribute,
            index,
            value,
        } => {
            assert_eq!(element, "joint `j2`");
            assert_eq!(*attribute, "origin xyz");
            assert_eq!(*index, 1);
            assert!(value.is_nan());
        }
        other => panic!("{other}"),
    }
    let bad = GOOD.replace(r#"<mass value="1"/>"#, r#"<mass value="inf"/>"#);
    let err = load(&bad).unwrap_err();
    assert!(err.to_string().contains("inertial of link `l1`"), "{err}");
}

#[test]
fn continuous_and_revolute_joints_without_limits() {
    let bad = GOOD.replace(r#"<limit effort="5" velocity="2"/>"#, "");
    assert_eq!(
        load(&bad).unwrap_err(),
        KinematicsError::MissingLimits {
            joint: "j2".into(),
            kind: "continuous"
        }
    );
    let bad = GOOD.replace(
        r#"<limit lower="-1" upper="1" effort="10" velocity="1"/>"#,
        "",
    );
    let err = load(&bad).unwrap_err();
    assert_eq!(
        err,
        KinematicsError::MissingLimits {
            joint: "j1".into(),
            kind: "revolute"
        }
    );
    let bad = GOOD.replace(r#"lower="-1" upper="1""#, r#"lower="1" upper="-1""#);
    assert!(
        matches!(load(&bad), Err(KinematicsError::InvalidLimits { ref joint, .. }) if joint == "j1")
    );
}

#[test]
fn unsupported_joint_type() {
    let bad = GOOD.replace(r#"type="continuous""#, r#"type="floating""#);
    assert_eq!(
        load(&bad).unwrap_err(),
        KinematicsError::UnsupportedJoint {
            joint: "j2".into(),
            kind: "floating".into()
        }
    );
}

#[test]
fn structural_errors() {
    let dup = GOOD.replace(r#"<link name="l2"/>"#, r#"<link name="l1"/>"#);
    assert!(matches!(load(&dup), Err(KinematicsError::DuplicateLink { ref link }) if link == "l1"));
    let two_parents = GOOD.replace(r#"<child link="l2"/>"#, r#"<child link="l1"/>"#);
    assert!(matches!(
        load(&two_parents),
        Err(KinematicsError::MultipleParents { ref link, .. }) if link == "l1"
    ));
    let zero_axis = GOOD.replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 0 0"/>"#);
    assert!(
        matches!(load(&zero_axis), Err(KinematicsError::ZeroAxis { ref joint }) if joint == "j2")
    );
    let negative = GOOD.replace(r#"<mass value="1"/>"#, r#"<mass value="-2"/>"#);
    assert!(
        matches!(load(&negative), Err(KinematicsError::NegativeMass { ref link, .. }) if link == "l1")
    );
    let cycle = GOOD.replace(
        "</robot>",
        r#"<joint name="back" type="fixed"><parent link="l2"/><child link="base"/></joint></robot>"#,
    );
    assert!(matches!(load(&cycle), Err(KinematicsError::Cycle { .. })));
    let island = GOOD.replace("</robot>", r#"<link name="lost"/></robot>"#);
    assert!(matches!(
        load(&island),
        Err(KinematicsError::SeveralRoots { .. })
    ));
}

#[test]
fn chain_selection_errors() {
    let r = load(GOOD).unwrap();
    assert!(
        matches!(r.chain("base", "l9"), Err(KinematicsError::LinkNotFound { ref link, .. }) if link == "l9")
    );
    assert!(matches!(
        r.chain("l2", "base"),
        Err(KinematicsError::TipNotUnderRoot { ref tip, .. }) if tip == "base"
    ));
    let baxter = robots::baxter().unwrap();
    // The right gripper is not below the left arm's mount.
    assert!(matches!(
        baxter.chain("left_arm_mount", "right_gripper"),
        Err(KinematicsError::TipNotUnderRoot { .. })
    ));
    assert!(matches!(
        robots::chain("ur5"),
        Err(KinematicsError::UnknownChain { .. })
    ));
    assert!(matches!(
        robots::chain("baxter/bimanual"),
        Err(KinematicsError::UnknownChain { .. })
    ));
}

#[test]
fn bad_configurations_are_errors_not_panics() {
    let wam = robots::chain("wam").unwrap();
    assert!(matches!(
        wam.fk(&[0.0; 6]),
        Err(KinematicsError::Input(InputError::Shape {
            expected: 7,
            got: 6,
            ..
        }))
    ));
    let mut q = [0.0; 7];
    q[3] = f64::NAN;
    assert!(matches!(
        wam.gravity_torques(&q),
        Err(KinematicsError::Input(InputError::NonFinite {
            index: 3,
            ..
        }))
    ));
    assert!(matches!(
        wam.link_fk(&[0.0; 7], "left_hand"),
        Err(KinematicsError::LinkNotOnChain { .. })
    ));
    assert!(wam.clone().with_gravity([0.0, f64::INFINITY, 0.0]).is_err());
}

#[test]
fn public_types_are_thread_safe_values() {
    fn has_autotraits<T: Send + Sync + Sized + Unpin + Clone + std::fmt::Debug>() {}
    has_autotraits::<Robot>();
    has_autotraits::<riepbd_kinematics::Chain>();
    has_autotraits::<riepbd_kinematics::MultiChain>();
    has_autotraits::<riepbd_kinematics::Jacobian<riepbd_kinematics::PoseTangent>>();
    has_autotraits::<riepbd_kinematics::Pose>();
    has_autotraits::<riepbd_kinematics::ik::IkTarget>();
    has_autotraits::<riepbd_kinematics::ik::IkSolution>();
    has_autotraits::<KinematicsError>();
}

#[test]
fn names_with_an_empty_namespace_part_are_errors_not_panics() {
    // Found by the urdf fuzz target: the XML reader panics printing an
    // attribute named `:` under a default namespace.
    let err = load(r#"<r xmlns="1":=""/>"#).unwrap_err().to_string();
    assert!(
        err.contains("line 1: `:` in <r> is not an XML name"),
        "{err}"
    );
    let bad = GOOD.replace(r#"<link name="l2"/>"#, r#"<link name="l2" :x="1"/>"#);
    let err = load(&bad).unwrap_err().to_string();
    assert!(err.contains("line 21: `:x` in link `l2`"), "{err}");
    let bad = GOOD.replace("<link name=\"l2\"/>", "<link name=\"l2\"><visual:/></link>");
    assert!(load(&bad).unwrap_err().to_string().contains("`visual:`"));
    // Prefixed names that are well formed (xacro leftovers) still pass the scan.
    let xacro = GOOD.replace(
        r#"<robot name="two">"#,
        r#"<robot name="two" xmlns:xacro="http://www.ros.org/wiki/xacro">"#,
    );
    assert_eq!(load(&xacro).unwrap().name(), "two");
}
