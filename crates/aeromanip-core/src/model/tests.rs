//! Validation of URDF input: each malformed file gives an error naming the element.

use super::*;

const LINK_OK: &str = r#"<inertial><origin xyz="0 0 -0.05"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial>"#;

fn robot(body: &str) -> String {
    format!(r#"<?xml version="1.0"?><robot name="t">{body}</robot>"#)
}

fn link(name: &str) -> String {
    format!(r#"<link name="{name}">{LINK_OK}</link>"#)
}

fn revolute(name: &str, parent: &str, child: &str, axis: &str) -> String {
    format!(
        r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><axis xyz="{axis}"/><limit lower="-1" upper="1" effort="5" velocity="2"/></joint>"#
    )
}

fn load(text: &str) -> Result<Model, ModelError> {
    let src = UrdfSource::from_str(text, "test.urdf")?;
    Model::from_urdf(&src, BaseKind::Floating)
}

fn error_of(text: &str) -> String {
    load(text)
        .expect_err("model should be rejected")
        .to_string()
}

#[test]
fn valid_two_link_robot_loads_with_limits_and_frames() {
    let text = robot(&format!(
        r#"{}{}{}<link name="tip"/><joint name="tool" type="fixed"><parent link="l1"/><child link="tip"/><origin xyz="0 0 -0.1"/></joint>"#,
        link("base"),
        link("l1"),
        revolute("j1", "base", "l1", "1 0 0")
    ));
    let m = load(&text).unwrap();
    assert_eq!((m.nq, m.nv, m.body_count()), (8, 7, 2));
    assert_eq!(m.joints[1].limits.upper, 1.0);
    assert!(m.frame_index("tip").is_some());
}

#[test]
fn missing_inertial_on_moving_link_is_named() {
    let text = robot(&format!(
        r#"{}<link name="arm"/>{}"#,
        link("base"),
        revolute("j1", "base", "arm", "1 0 0")
    ));
    let e = error_of(&text);
    assert!(e.contains("'arm'") && e.contains("no <inertial>"), "{e}");
}

/// A floating root without mass says that it is the floating base's, and how to fix it
/// to the world instead (the shipped arms' roots are massless mounts); fixed, it loads.
#[test]
fn a_massless_floating_root_says_how_to_fix_it_to_the_world() {
    let text = robot(&format!(
        r#"<link name="mount"/>{}{}"#,
        link("l1"),
        revolute("j1", "mount", "l1", "1 0 0")
    ));
    let e = error_of(&text);
    assert!(
        e.contains("link 'mount' is the root of a floating base but has no <inertial>")
            && e.contains("fixed base"),
        "{e}"
    );
    let src = UrdfSource::from_str(&text, "test.urdf").unwrap();
    assert_eq!(Model::from_urdf(&src, BaseKind::Fixed).unwrap().nv, 1);
}

/// A link named `world`, or an arm whose root repeats the airframe's link name, made two
/// frames of one name in the log's transform tree (a cycle through `world`, or the
/// mount vanishing into the airframe); both are refused, naming the link.
#[test]
fn link_names_that_would_clash_in_the_transform_tree_are_refused() {
    let world = robot(&format!(
        "{}{}{}",
        link("base"),
        link("world"),
        revolute("j1", "base", "world", "1 0 0")
    ));
    let e = error_of(&world);
    assert!(
        e.contains("link name 'world' is taken: 'world' names the world frame"),
        "{e}"
    );
    let airframe = UrdfSource::from_str(&robot(&link("base_link")), "body.urdf").unwrap();
    // The error of attaching an arm of one moving link (root `root`, joint `joint`).
    let attached = |root: &str, joint: &str| {
        let arm = robot(&format!(
            r#"<link name="{root}"/>{}{}"#,
            link("l1"),
            revolute(joint, root, "l1", "1 0 0")
        ));
        let arm = UrdfSource::from_str(&arm, "arm.urdf").unwrap();
        let mut b = ModelBuilder::from_urdf(&airframe, BaseKind::Floating).unwrap();
        let attached = b.attach_urdf(&arm, 0, Transform::identity());
        attached.unwrap_err().to_string()
    };
    let e = attached("base_link", "j1");
    assert!(
        e.contains("link name 'base_link' is taken: the model it is attached to already has a link of that name"),
        "{e}"
    );
    // A joint named as the airframe's free joint: said whose it is (the file has one).
    assert_eq!(
        attached("mount", "base_link_free"),
        "duplicate joint name 'base_link_free' (the floating base's free joint, named after \
         its root link 'base_link')"
    );
    // An arm rooted at `world`, as ROS arms are, mounts: that root is the mount.
    let ros = robot(&format!(
        r#"<link name="world"/>{}{}"#,
        link("l1"),
        revolute("j1", "world", "l1", "1 0 0")
    ));
    let ros = UrdfSource::from_str(&ros, "ros.urdf").unwrap();
    let mut b = ModelBuilder::from_urdf(&airframe, BaseKind::Floating).unwrap();
    b.attach_urdf(&ros, 0, Transform::identity()).unwrap();
    let m = b.build().unwrap();
    assert_eq!(m.nv, 7);
    assert!(m.frame_index("world").is_none());
}

/// A revolute or prismatic joint without `<limit>` (the URDF specification requires one)
/// used to load as unlimited; it is refused, naming the joint, and for a revolute one the
/// continuous type (a prismatic joint has no such type). A `<limit>` in a comment is
/// none; a continuous joint needs none.
#[test]
fn a_joint_without_its_required_limit_is_refused() {
    let joint = |kind: &str, inner: &str| {
        robot(&format!(
            r#"{}{}<joint name="j1" type="{kind}"><parent link="base"/><child link="l1"/><axis xyz="1 0 0"/>{inner}</joint>"#,
            link("base"),
            link("l1")
        ))
    };
    for kind in ["revolute", "prismatic"] {
        let e = error_of(&joint(kind, ""));
        assert!(
            e.contains(&format!("joint 'j1' is {kind} but has no <limit>"))
                && e.contains("type=\"continuous\"") == (kind == "revolute"),
            "{e}"
        );
        let commented = joint(kind, r#"<!-- <limit effort="1" velocity="1"/> -->"#);
        assert!(error_of(&commented).contains("has no <limit>"));
        let limited = joint(
            kind,
            r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#,
        );
        assert!(load(&limited).is_ok());
    }
    let m = load(&joint("continuous", "")).unwrap();
    assert_eq!(m.joints[1].limits.upper, f64::INFINITY);
}

/// Which links have an `<inertial>` is read as the XML parser reads the file: a comment
/// that mentions a link, or an entity in a link's name, changes nothing.
#[test]
fn comments_and_entities_do_not_hide_or_invent_an_inertial() {
    let fixed_tip = |name: &str| {
        format!(
            r#"<link name="{name}">{LINK_OK}</link><joint name="tool" type="fixed"><parent link="l1"/><child link="{name}"/></joint>"#
        )
    };
    let arm = |extra: &str, tip: &str| {
        robot(&format!(
            "{}{}{}{}{extra}",
            link("base"),
            link("l1"),
            revolute("j1", "base", "l1", "1 0 0"),
            fixed_tip(tip)
        ))
    };
    let mass = |text: &str| load(text).unwrap().total_mass();
    assert_eq!(mass(&arm("", "tip")), 3.0);
    // A commented-out, inertia-less copy of a link after the real one.
    assert_eq!(
        mass(&arm(r#"<!-- old: <link name="tip"/> -->"#, "tip")),
        3.0
    );
    assert_eq!(mass(&arm(r#"<!-- <link name="l1"/> -->"#, "tip")), 3.0);
    // An entity in the name: the link is `tip&x`, with its inertial.
    assert_eq!(mass(&arm("", "tip&amp;x")), 3.0);
    // Read as UTF-8 whatever the declaration says (as urdf-rs reads it), and to the end
    // of the robot only.
    let declared = |encoding: &str, tip: &str| {
        let declaration = format!(r#"<?xml version="1.0" encoding="{encoding}"?>"#);
        arm("", tip).replacen(r#"<?xml version="1.0"?>"#, &declaration, 1)
    };
    assert_eq!(mass(&declared("ISO-8859-1", "tipé")), 3.0);
    assert_eq!(mass(&declared("windows-1252", "tip")), 3.0);
    let second_root = r#"<robot name="second"><link name="tip"/></robot>"#;
    assert_eq!(mass(&format!("{}{second_root}", arm("", "tip"))), 3.0);
    // An <inertial> inside a comment is none.
    let commented = robot(&format!(
        r#"{}<link name="arm"><!-- {LINK_OK} --></link>{}"#,
        link("base"),
        revolute("j1", "base", "arm", "1 0 0")
    ));
    assert!(error_of(&commented).contains("no <inertial>"));
}

/// A number that does not read names its link or joint, element, attribute and word
/// (urdf-rs alone says "invalid float literal").
#[test]
fn a_number_that_does_not_read_is_located() {
    let bad_inertia = robot(&format!(
        r#"{}<link name="arm"><inertial><mass value="1"/><inertia ixx="abc" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>{}"#,
        link("base"),
        revolute("j1", "base", "arm", "1 0 0")
    ));
    let e = error_of(&bad_inertia);
    assert!(
        e.contains("link 'arm' <inertia ixx=\"abc\">: 'abc' is not a number"),
        "{e}"
    );
    let bad_axis = robot(&format!(
        "{}{}{}",
        link("base"),
        link("arm"),
        revolute("j1", "base", "arm", "1 0 x")
    ));
    let e = error_of(&bad_axis);
    assert!(
        e.contains("joint 'j1' <axis xyz=\"1 0 x\">: 'x' is not a number"),
        "{e}"
    );
    // Another error keeps urdf-rs's message: no number is blamed for it (a bad number in
    // a <gazebo> element, which urdf-rs does not read, is not one).
    let no_child = robot(&format!(
        r#"{}<joint name="j1" type="fixed"><parent link="base"/></joint><gazebo><origin xyz="0 0 x"/></gazebo>"#,
        link("base")
    ));
    let e = error_of(&no_child);
    assert!(!e.contains("is not a number"), "{e}");
}

/// urdf-rs's other messages name no place ("missing field `izz`"): the link or joint that
/// it refuses on its own is named, with its line, and malformed XML gets the XML parser's
/// line and column. A message no single element gives stays as it is.
#[test]
fn a_urdf_error_without_a_place_is_located() {
    let no_izz = LINK_OK.replace(r#" izz="0.001""#, "");
    let lines = [
        r#"<?xml version="1.0"?>"#.to_string(),
        r#"<robot name="t">"#.into(),
        link("base"),
        format!(r#"<link name="arm">{no_izz}</link>"#),
        revolute("j1", "base", "arm", "1 0 0"),
        "</robot>".into(),
    ];
    let e = error_of(&lines.join("\n"));
    assert!(
        e.ends_with(
            "line 4: link 'arm': <inertia> has no `izz` (an <inertia> needs ixx, ixy, ixz, \
             iyy, iyz, izz)"
        ),
        "{e}"
    );
    assert!(!e.contains("custom:"), "{e}");
    let no_mass = LINK_OK.replace(r#"<mass value="1"/>"#, "");
    let text = robot(&format!(
        r#"{}<link name="arm">{no_mass}</link>"#,
        link("base")
    ));
    assert!(error_of(&text).ends_with("line 1: link 'arm': missing field `mass`"));
    let short_axis = robot(&format!(
        "{}{}{}",
        link("base"),
        link("arm"),
        revolute("j1", "base", "arm", "1 0")
    ));
    let e = error_of(&short_axis);
    assert!(
        e.contains("line 1: joint 'j1' <axis xyz=\"1 0\">: 2 numbers, where it takes 3"),
        "{e}"
    );
    // Cut short: the XML parser says where.
    let mut whole = lines.clone();
    whole[3] = link("arm");
    let e = error_of(&whole[..4].join("\n"));
    assert!(e.contains("malformed XML at 4:"), "{e}");
    // A robot without links says so (it said "no root link").
    assert!(error_of(&robot("")).contains("the robot has no <link>"));
    // No robot element at all: urdf-rs's own words.
    let e = error_of(r#"<?xml version="1.0"?><notarobot/>"#);
    assert!(!e.contains("line "), "{e}");
}

/// A misspelt attribute, which urdf-rs skips (a limit, a rotation, then read as 0), and
/// a missing one, which it reports at the enclosing link's line, are refused at the
/// element's own line, with the link or joint and what the element takes.
#[test]
fn misspelt_and_missing_attributes_are_refused_at_their_element() {
    let on_lines = |joint: &str, arm: &str| {
        [
            r#"<?xml version="1.0"?>"#.to_string(),
            r#"<robot name="t">"#.into(),
            link("base"),
            r#"<link name="arm">"#.to_string(),
            arm.to_string(),
            "</link>".into(),
            joint.to_string(),
            "</robot>".into(),
        ]
        .join("\n")
    };
    let joint = revolute("j1", "base", "arm", "1 0 0");
    let cases = [
        (
            joint.replace(r#"lower="-1""#, r#"lowr="-1""#),
            LINK_OK.to_string(),
            "line 7: joint 'j1': <limit lowr=\"-1\">: `lowr` is not an attribute of <limit>: \
             `lower` misspelt? (a <limit> takes lower, upper, effort, velocity",
        ),
        (
            joint.replace("<axis", r#"<origin xyz="0 0 1" rpi="0 0 0"/><axis"#),
            LINK_OK.to_string(),
            "line 7: joint 'j1': <origin rpi=\"0 0 0\">: `rpi` is not an attribute of <origin>: \
             `rpy` misspelt?",
        ),
        (
            joint.replace(r#"<axis xyz="#, r#"<axis xzy="#),
            LINK_OK.to_string(),
            "line 7: joint 'j1': <axis xzy=\"1 0 0\">: `xzy` is not an attribute of <axis>: \
             `xyz` misspelt?",
        ),
        (
            joint.clone(),
            LINK_OK.replace(r#"<mass value="#, r#"<mass valeu="#),
            "line 5: link 'arm': <mass valeu=\"1\">: `valeu` is not an attribute of <mass>: \
             `value` misspelt? (a <mass> takes value; the parser would skip it)",
        ),
        (
            joint.clone(),
            LINK_OK.replace(r#"ixx="#, r#"ixxx="#),
            "line 5: link 'arm': <inertia ixxx=\"0.01\">: `ixxx` is not an attribute of \
             <inertia>: `ixx` misspelt?",
        ),
        (
            joint.replace(r#" velocity="2""#, ""),
            LINK_OK.to_string(),
            "line 7: joint 'j1': <limit> has no `velocity` (a <limit> needs velocity)",
        ),
        (
            joint.replace(r#"<child link="arm"/>"#, "<child/>"),
            LINK_OK.to_string(),
            "line 7: joint 'j1': <child> has no `link` (a <child> needs link)",
        ),
    ];
    for (joint, arm, expected) in cases {
        let e = error_of(&on_lines(&joint, &arm));
        assert!(e.contains(expected), "{e}\nexpected: {expected}");
    }
    // A collision's material, which urdf-rs does not read, is not held to a material's
    // attributes (a visual's is).
    let collision = r#"<collision><geometry><box size="1 1 1"/></geometry><material><color/><texture/></material></collision>"#;
    let with_collision = LINK_OK.to_string() + collision;
    load(&on_lines(&joint, &with_collision)).unwrap();
    let visual = collision.replace("collision", "visual");
    let e = error_of(&on_lines(&joint, &(LINK_OK.to_string() + &visual)));
    assert!(e.contains("<material> has no `name`"), "{e}");
    // Unknown attributes that are no misspelling, and namespaced ones, still load.
    let extended = joint.replace(
        "<limit",
        r#"<limit xmlns:x="urn:x" x:lowr="0" hardware_id="7""#,
    );
    load(&on_lines(&extended, LINK_OK)).unwrap();
}

/// What urdf-rs skips in silence is refused with the line and the link or joint: a
/// misspelt element (a fixed joint's `<orgin>` put its child at the parent's origin), an
/// element outside the one that takes it, nesting deep enough to overflow urdf-rs's
/// parser. Unknown elements that are no such mistake (extensions) still load.
#[test]
fn misspelt_misplaced_and_deeply_nested_elements_are_refused() {
    let two = |joint: &str| {
        let lines = [
            r#"<?xml version="1.0"?>"#.to_string(),
            r#"<robot name="t">"#.into(),
            link("base"),
            link("arm"),
            joint.to_string(),
            "</robot>".into(),
        ];
        lines.join("\n")
    };
    let fixed = |inner: &str| {
        two(&format!(
            r#"<joint name="tool" type="fixed"><parent link="base"/><child link="arm"/>{inner}</joint>"#
        ))
    };
    let e = error_of(&fixed(r#"<orgin xyz="0 0 -0.2"/>"#));
    assert!(
        e.contains(
            "invalid URDF 'test.urdf': line 5: joint 'tool': <orgin> in <joint> is not a URDF \
             element: <origin> misspelt? (a <joint> takes <origin>, <parent>, <child>"
        ),
        "{e}"
    );
    assert!(load(&fixed(r#"<origin xyz="0 0 -0.2"/>"#)).is_ok());
    // Two letters apart in a long name, one in a short one; case counts, as in XML.
    for (inner, meant) in [
        (r#"<saftey_controler/>"#, "<safety_controller>"),
        (r#"<Origin xyz="0 0 1"/>"#, "<origin>"),
        (
            r#"<limits lower="0" upper="1" effort="1" velocity="1"/>"#,
            "<limit>",
        ),
    ] {
        let e = error_of(&fixed(inner));
        assert!(e.contains(&format!("{meant} misspelt?")), "{inner}: {e}");
    }
    let in_link = |inner: &str| {
        robot(&format!(
            r#"{}<link name="arm">{inner}</link>{}"#,
            link("base"),
            revolute("j1", "base", "arm", "1 0 0")
        ))
    };
    let e = error_of(&in_link(r#"<inertail><mass value="1"/></inertail>"#));
    assert!(
        e.contains("link 'arm': <inertail> in <link> is not a URDF element: <inertial> misspelt?"),
        "{e}"
    );
    let e = error_of(&in_link(r#"<mass value="1"/>"#));
    assert!(
        e.contains("link 'arm': <mass> belongs in <inertial>, not directly in <link>"),
        "{e}"
    );
    // Misplaced before misspelt: <inertia> is one letter from <inertial>, and misplaced.
    let e = error_of(&in_link(
        r#"<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>"#,
    ));
    assert!(
        e.contains("<inertia> belongs in <inertial>, not directly in <link>"),
        "{e}"
    );
    // A collision's material, which some exporters write, loads.
    let painted = in_link(&format!(
        r#"{LINK_OK}<collision><geometry><box size="1 1 1"/></geometry><material name="red"/></collision>"#
    ));
    assert!(load(&painted).is_ok(), "{:?}", load(&painted).err());
    let e = error_of(&in_link(
        r#"<visual><geometry><box size="1 1 1"/></geometry><color rgba="1 0 0 1"/></visual>"#,
    ));
    assert!(
        e.contains("<color> belongs in <material>, not directly in <visual>"),
        "{e}"
    );
    let e = error_of(&in_link(
        r#"<visual><geometry><sphre radius="1"/></geometry></visual>"#,
    ));
    assert!(
        e.contains("<sphre> in <geometry> is not a URDF element: <sphere> misspelt?"),
        "{e}"
    );
    // Extensions load: unknown elements in a link, a joint, the robot, and anything in
    // <gazebo>.
    let extended = robot(&format!(
        r#"{}<link name="arm">{LINK_OK}<contact><lateral_friction value="1"/></contact></link>{}<gazebo reference="arm"><mu1>0.2</mu1><orgin/></gazebo><my_tool/>"#,
        link("base"),
        revolute("j1", "base", "arm", "1 0 0").replace("</joint>", "<my_extension/></joint>")
    ));
    assert!(load(&extended).is_ok(), "{:?}", load(&extended).err());
    // Deep nesting: refused at the limit, with the line (it aborted near 30 000 levels).
    let deep = |levels: usize| {
        let open: String = (0..levels).map(|_| "<x>").collect();
        let close: String = (0..levels).map(|_| "</x>").collect();
        robot(&format!("{}<gazebo>{open}{close}</gazebo>", link("base")))
    };
    assert!(load(&deep(90)).is_ok());
    let e = error_of(&deep(30_000));
    assert!(
        e.contains("line 1: <x> is nested 101 elements deep, past the 100 a URDF can take"),
        "{e}"
    );
}

#[test]
fn non_positive_mass_is_named() {
    let bad = LINK_OK.replace(r#"<mass value="1"/>"#, r#"<mass value="-2"/>"#);
    let text = robot(&format!(
        r#"{}<link name="arm">{bad}</link>{}"#,
        link("base"),
        revolute("j1", "base", "arm", "1 0 0")
    ));
    let e = error_of(&text);
    assert!(e.contains("'arm'") && e.contains("-2"), "{e}");
}

#[test]
fn inertia_not_positive_definite_is_named() {
    let bad = LINK_OK.replace(r#"ixx="0.01""#, r#"ixx="-0.01""#);
    let text = robot(&format!(
        r#"{}<link name="arm">{bad}</link>{}"#,
        link("base"),
        revolute("j1", "base", "arm", "1 0 0")
    ));
    let e = error_of(&text);
    assert!(
        e.contains("'arm'") && e.contains("positive definite"),
        "{e}"
    );
}

#[test]
fn inertia_breaking_triangle_inequality_is_named() {
    let bad = LINK_OK.replace(r#"izz="0.001""#, r#"izz="0.05""#);
    let text = robot(&format!(
        r#"{}<link name="arm">{bad}</link>{}"#,
        link("base"),
        revolute("j1", "base", "arm", "1 0 0")
    ));
    let e = error_of(&text);
    assert!(
        e.contains("'arm'") && e.contains("triangle inequality"),
        "{e}"
    );
}

#[test]
fn unknown_parent_is_named() {
    let text = robot(&format!(
        "{}{}{}",
        link("base"),
        link("arm"),
        revolute("j1", "ghost", "arm", "1 0 0")
    ));
    let e = error_of(&text);
    assert!(e.contains("'j1'") && e.contains("'ghost'"), "{e}");
}

#[test]
fn cycle_is_reported() {
    let text = robot(&format!(
        "{}{}{}{}{}",
        link("base"),
        link("a"),
        link("b"),
        revolute("j1", "a", "b", "1 0 0"),
        revolute("j2", "b", "a", "1 0 0")
    ));
    let e = error_of(&text);
    assert!(
        e.contains("cycle") && (e.contains("'a'") || e.contains("'b'")),
        "{e}"
    );
}

#[test]
fn several_roots_are_listed() {
    let text = robot(&format!("{}{}", link("base"), link("stray")));
    let e = error_of(&text);
    assert!(e.contains("base") && e.contains("stray"), "{e}");
}

#[test]
fn zero_axis_is_named() {
    let text = robot(&format!(
        "{}{}{}",
        link("base"),
        link("arm"),
        revolute("j1", "base", "arm", "0 0 0")
    ));
    let e = error_of(&text);
    assert!(e.contains("'j1'") && e.contains("zero axis"), "{e}");
}

#[test]
fn non_finite_number_is_named() {
    let text = robot(&format!(
        "{}{}{}",
        link("base"),
        link("arm"),
        revolute("j1", "base", "arm", "1 0 0").replace("<axis", r#"<origin xyz="0 NaN 0"/><axis"#)
    ));
    let e = error_of(&text);
    assert!(e.contains("'j1'") && e.contains("origin.xyz"), "{e}");
}

#[test]
fn limits_with_lower_above_upper_are_named() {
    let j = revolute("j1", "base", "arm", "1 0 0")
        .replace(r#"lower="-1" upper="1""#, r#"lower="2" upper="1""#);
    let text = robot(&format!("{}{}{}", link("base"), link("arm"), j));
    let e = error_of(&text);
    assert!(e.contains("'j1'") && e.contains("lower limit 2"), "{e}");
}

/// A negative or NaN effort or speed limit is named (both became "no limit" unsaid); 0,
/// which URDF files write for none, is none.
#[test]
fn effort_and_velocity_limits_that_are_negative_or_nan_are_named() {
    let with = |limits: &str| {
        let j =
            revolute("j1", "base", "arm", "1 0 0").replace(r#"effort="5" velocity="2""#, limits);
        robot(&format!("{}{}{}", link("base"), link("arm"), j))
    };
    for (limits, needle) in [
        (
            r#"effort="-1" velocity="2""#,
            "joint 'j1' has effort limit -1",
        ),
        (
            r#"effort="5" velocity="-2""#,
            "joint 'j1' has velocity limit -2",
        ),
        (
            r#"effort="5" velocity="nan""#,
            "field 'velocity' is not finite",
        ),
        (
            r#"effort="NaN" velocity="2""#,
            "field 'effort' is not finite",
        ),
    ] {
        let e = error_of(&with(limits));
        assert!(e.contains(needle), "{limits}: {e}");
    }
    let none = load(&with(r#"effort="0" velocity="0""#)).unwrap();
    let l = &none.joints[1].limits;
    assert_eq!((l.effort, l.velocity), (f64::INFINITY, f64::INFINITY));
    let given = load(&with(r#"effort="5" velocity="2""#)).unwrap();
    assert_eq!(
        (
            given.joints[1].limits.effort,
            given.joints[1].limits.velocity
        ),
        (5.0, 2.0)
    );
}

#[test]
fn a_mimic_joint_is_refused_with_the_joint_it_mimics() {
    let follower = revolute("k", "arm", "tip", "1 0 0")
        .replace("</joint>", r#"<mimic joint="j1" multiplier="2"/></joint>"#);
    let text = robot(&format!(
        "{}{}{}{}{}",
        link("base"),
        link("arm"),
        link("tip"),
        revolute("j1", "base", "arm", "1 0 0"),
        follower
    ));
    let e = error_of(&text);
    assert!(
        e.contains("joint 'k' mimics joint 'j1' (<mimic>), which is not supported"),
        "{e}"
    );
}

#[test]
fn unsupported_joint_type_is_named() {
    let j = revolute("j1", "base", "arm", "1 0 0").replace("revolute", "planar");
    let text = robot(&format!("{}{}{}", link("base"), link("arm"), j));
    let e = error_of(&text);
    assert!(e.contains("'j1'") && e.contains("planar"), "{e}");
}

#[test]
fn malformed_xml_and_missing_file_name_the_file() {
    let e = UrdfSource::from_str("<robot name='x'><link name=", "broken.urdf")
        .unwrap_err()
        .to_string();
    assert!(e.contains("broken.urdf"), "{e}");
    let e = Model::from_urdf_file("/nonexistent/arm.urdf", BaseKind::Fixed)
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/arm.urdf"), "{e}");
}

#[test]
fn errors_in_a_file_name_the_file_and_the_link() {
    let dir = std::env::temp_dir().join(format!("aeromanip-urdf-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("massless.urdf");
    std::fs::write(
        &path,
        robot(&format!(
            r#"{}<link name="arm"/>{}"#,
            link("base"),
            revolute("j1", "base", "arm", "1 0 0")
        )),
    )
    .unwrap();
    let e = Model::from_urdf_file(&path, BaseKind::Floating)
        .unwrap_err()
        .to_string();
    std::fs::remove_dir_all(&dir).ok();
    assert!(e.contains("massless.urdf") && e.contains("'arm'"), "{e}");
}

#[test]
fn shipped_assets_load() {
    for (file, nv, mass) in [
        ("s1000_body.urdf", 6, 9.0),
        ("arm_1dof.urdf", 7, 1.0),
        ("arm_3dof.urdf", 9, 1.315),
    ] {
        let path = format!("{}/../../assets/urdf/{file}", env!("CARGO_MANIFEST_DIR"));
        let m = Model::from_urdf_file(&path, BaseKind::Floating);
        if file == "s1000_body.urdf" {
            let m = m.unwrap();
            assert_eq!(m.nv, nv);
            assert!((m.total_mass() - mass).abs() < 1e-12);
        } else {
            // Arm roots are massless mounting frames (1-DOF) or a servo (3-DOF): attach them
            // to a body rather than fly them; as fixed-base models they load.
            let fixed = Model::from_urdf_file(&path, BaseKind::Fixed).unwrap();
            assert_eq!(fixed.nv, nv - 6);
            let _ = m;
        }
    }
}

#[test]
fn a_bad_link_merged_by_a_fixed_joint_is_refused_by_name() {
    // Merged into the base, a negative mass used to zero the sum and pass as massless.
    let mount = |mass: &str| {
        format!(
            r#"<link name="mount"><inertial><mass value="{mass}"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"#
        )
    };
    let fixed =
        r#"<joint name="m" type="fixed"><parent link="base"/><child link="mount"/></joint>"#;
    for mass in ["-20", "-1"] {
        let text = robot(&format!("{}{}{fixed}", link("base"), mount(mass)));
        let e = load(&text).unwrap_err().to_string();
        assert!(e.contains("'mount'") && e.contains(mass), "{mass}: {e}");
    }
    let text = robot(&format!("{}{}{fixed}", link("base"), mount("0.5")));
    assert!(load(&text).is_ok());
}
