//! Models from URDF (urdf-rs), with the validation urdf-rs leaves to its users.
//!
//! urdf-rs gives a link without `<inertial>` mass 0 and accepts joints whose parent does
//! not exist; this loader tells those apart and names the link or joint at fault. Fixed
//! joints are merged into their parent body and kept as operational frames.

use super::{JointKind, JointLimits, Model, ModelBuilder, ModelError};
use crate::spatial::{Inertia, Transform};
use nalgebra::{Matrix3, Vector3};
use std::collections::{HashMap, HashSet};
use std::path::Path;
use xml::attribute::OwnedAttribute;

/// How the URDF's root link is attached to the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BaseKind {
    /// The root link is a free-flying body (6 DOF).
    Floating,
    /// The root link is the world: its inertia is ignored and its children's joints
    /// connect to the world.
    Fixed,
}

/// A parsed and structurally checked URDF: the robot plus which links carry an
/// `<inertial>` element (urdf-rs alone cannot say).
#[derive(Clone, Debug)]
pub struct UrdfSource {
    /// The parsed robot.
    pub robot: urdf_rs::Robot,
    /// Name of the file or string it came from, for error messages.
    pub source_name: String,
    has_inertial: HashMap<String, bool>,
    /// The joints that have a `<limit>` element (urdf-rs fills in zeros without one).
    with_limit: HashSet<String>,
}

impl UrdfSource {
    /// Reads and checks a URDF file, or the shipped URDF a `shipped:` path names
    /// (`shipped:urdf/arm_3dof.urdf`, [`crate::assets::SHIPPED_PREFIX`]).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let io = |message: String| ModelError::Io {
            path: name.clone(),
            message,
        };
        let text = match crate::assets::shipped(&name) {
            Some(shipped) => shipped.map_err(io)?.to_string(),
            None => std::fs::read_to_string(path).map_err(|e| io(e.to_string()))?,
        };
        Self::from_str(&text, &name).map_err(|e| e.in_file(name))
    }

    /// The links attached to their parent by a fixed joint, in file order: the frames an
    /// arm offers besides its root (a tool, a gripper tip).
    pub fn fixed_links(&self) -> impl Iterator<Item = &str> {
        (self.robot.joints.iter())
            .filter(|j| matches!(j.joint_type, urdf_rs::JointType::Fixed))
            .map(|j| j.child.link.as_str())
    }

    /// The first joint that is not fixed, if any: a robot without one is one rigid body.
    pub fn first_moving_joint(&self) -> Option<&urdf_rs::Joint> {
        self.robot
            .joints
            .iter()
            .find(|j| !matches!(j.joint_type, urdf_rs::JointType::Fixed))
    }

    /// Parses and checks URDF text; `source_name` names it in errors.
    pub fn from_str(text: &str, source_name: &str) -> Result<Self, ModelError> {
        check_structure(text).map_err(|message| ModelError::Parse {
            source_name: source_name.into(),
            message,
        })?;
        let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::Parse {
            source_name: source_name.into(),
            // urdf-rs says "invalid float literal" or "missing field `izz`" without
            // where: find it.
            message: {
                let m = urdf_rs_message(&e);
                let number = m.contains("float") || m.contains("vector element");
                (number.then(|| misread_number(text)).flatten())
                    .or_else(|| locate_refused_element(text, &m))
                    .unwrap_or(m)
            },
        })?;
        let (has_inertial, with_limit) = scan_elements(text, source_name)?;
        let src = UrdfSource {
            robot,
            source_name: source_name.into(),
            has_inertial,
            with_limit,
        };
        src.check_numbers()?;
        src.check_inertias()?;
        Ok(src)
    }

    /// Every link's own `<inertial>` is physical: a link with mass has a positive-definite
    /// rotational inertia within the triangle inequality, and no mass is negative. (Links
    /// are also checked after fixed joints merge them into bodies, but a sum can hide a
    /// bad term: a negative mass merged into the airframe once zeroed it silently.)
    fn check_inertias(&self) -> Result<(), ModelError> {
        for link in &self.robot.links {
            if !self.link_has_inertial(&link.name) {
                continue;
            }
            let inertia = self.link_inertia(&link.name);
            if inertia.mass != 0.0 {
                super::builder::validate_inertia(&link.name, &inertia)?;
            }
        }
        Ok(())
    }

    /// Whether joint `name` has a `<limit>` element.
    pub fn joint_has_limit(&self, name: &str) -> bool {
        self.with_limit.contains(name)
    }

    /// The sum of its links' masses (kg): a link without an `<inertial>` weighs nothing.
    pub fn total_mass(&self) -> f64 {
        self.robot.links.iter().map(|l| l.inertial.mass.value).sum()
    }

    /// Scales every link's mass and rotational inertia by `factor` (> 0, finite): the
    /// same shapes of a denser material; centres of mass stay where they are.
    pub fn scale_masses(&mut self, factor: f64) {
        for link in &mut self.robot.links {
            let inertial = &mut link.inertial;
            inertial.mass.value *= factor;
            let i = &mut inertial.inertia;
            for x in [
                &mut i.ixx, &mut i.ixy, &mut i.ixz, &mut i.iyy, &mut i.iyz, &mut i.izz,
            ] {
                *x *= factor;
            }
        }
    }

    /// Whether link `name` has an `<inertial>` element.
    pub fn link_has_inertial(&self, name: &str) -> bool {
        self.has_inertial.get(name).copied().unwrap_or(false)
    }

    fn check_numbers(&self) -> Result<(), ModelError> {
        for link in &self.robot.links {
            let el = format!("link '{}'", link.name);
            let i = &link.inertial;
            check_finite(&el, "inertial.mass", &[i.mass.value])?;
            check_finite(&el, "inertial.origin.xyz", &i.origin.xyz.0)?;
            check_finite(&el, "inertial.origin.rpy", &i.origin.rpy.0)?;
            let m = &i.inertia;
            check_finite(
                &el,
                "inertial.inertia",
                &[m.ixx, m.ixy, m.ixz, m.iyy, m.iyz, m.izz],
            )?;
        }
        for joint in &self.robot.joints {
            let el = format!("joint '{}'", joint.name);
            check_finite(&el, "origin.xyz", &joint.origin.xyz.0)?;
            check_finite(&el, "origin.rpy", &joint.origin.rpy.0)?;
            check_finite(&el, "axis.xyz", &joint.axis.xyz.0)?;
        }
        Ok(())
    }

    /// The root link, after checking the tree: every joint's links exist, each link has
    /// at most one parent, exactly one root, no cycle.
    pub fn root_link(&self) -> Result<String, ModelError> {
        let links: HashMap<&str, ()> = self
            .robot
            .links
            .iter()
            .map(|l| (l.name.as_str(), ()))
            .collect();
        if links.len() != self.robot.links.len() {
            let dup = duplicate(self.robot.links.iter().map(|l| l.name.as_str()));
            return Err(ModelError::DuplicateName {
                kind: "link",
                name: dup,
                note: String::new(),
            });
        }
        let mut parent_joint: HashMap<&str, &str> = HashMap::new();
        for j in &self.robot.joints {
            if !links.contains_key(j.parent.link.as_str()) {
                return Err(ModelError::UnknownParent {
                    joint: j.name.clone(),
                    parent: j.parent.link.clone(),
                });
            }
            if !links.contains_key(j.child.link.as_str()) {
                return Err(ModelError::UnknownChild {
                    joint: j.name.clone(),
                    child: j.child.link.clone(),
                });
            }
            if let Some(first) = parent_joint.insert(&j.child.link, &j.name) {
                return Err(ModelError::MultipleParents {
                    link: j.child.link.clone(),
                    first: first.into(),
                    second: j.name.clone(),
                });
            }
        }
        let roots: Vec<String> = self
            .robot
            .links
            .iter()
            .filter(|l| !parent_joint.contains_key(l.name.as_str()))
            .map(|l| l.name.clone())
            .collect();
        match roots.len() {
            0 => Err(match self.robot.links.first() {
                Some(l) => ModelError::Cycle {
                    link: l.name.clone(),
                },
                None => ModelError::NoRoot,
            }),
            1 => {
                let root = roots[0].clone();
                self.check_reaches_all(&root)?;
                Ok(root)
            }
            _ => Err(ModelError::MultipleRoots { roots }),
        }
    }

    /// With one root and one parent per link, a link the root cannot reach sits on a cycle.
    fn check_reaches_all(&self, root: &str) -> Result<(), ModelError> {
        let mut reached = vec![root.to_string()];
        let mut k = 0;
        while k < reached.len() {
            let here = reached[k].clone();
            reached.extend(
                self.robot
                    .joints
                    .iter()
                    .filter(|j| j.parent.link == here)
                    .map(|j| j.child.link.clone()),
            );
            k += 1;
        }
        match self.robot.links.iter().find(|l| !reached.contains(&l.name)) {
            Some(l) => Err(ModelError::Cycle {
                link: l.name.clone(),
            }),
            None => Ok(()),
        }
    }

    /// Inertia of link `name` about its link frame, or zero for a link without `<inertial>`.
    fn link_inertia(&self, name: &str) -> Inertia {
        let Some(link) = self.robot.links.iter().find(|l| l.name == name) else {
            return Inertia::zero();
        };
        if !self.link_has_inertial(name) {
            return Inertia::zero();
        }
        let i = &link.inertial;
        let m = &i.inertia;
        let I = Matrix3::new(
            m.ixx, m.ixy, m.ixz, m.ixy, m.iyy, m.iyz, m.ixz, m.iyz, m.izz,
        );
        // urdf gives the inertia about the CoM in the inertial-origin frame: rotate it.
        let X = Transform::from_rpy_xyz(i.origin.rpy.0, i.origin.xyz.0);
        Inertia::new(
            i.mass.value,
            X.translation,
            X.rotation * I * X.rotation.transpose(),
        )
    }
}

fn duplicate<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let mut seen = std::collections::HashSet::new();
    for n in names {
        if !seen.insert(n) {
            return n.to_string();
        }
    }
    String::new()
}

fn check_finite(element: &str, field: &str, values: &[f64]) -> Result<(), ModelError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(ModelError::NonFinite {
            element: element.into(),
            field: field.into(),
            value,
        }),
        None => Ok(()),
    }
}

/// Which links have an `<inertial>` child (`urdf-rs` gives a link without one a zero
/// inertia, which cannot be told from a massless link), and which joints a `<limit>`
/// (without one it gives zeros): the robot's `<link>` and `<joint>` children and theirs,
/// read by an XML parser, so that comments, CDATA and entities in names are read as
/// `urdf-rs` reads them.
fn scan_elements(
    text: &str,
    source_name: &str,
) -> Result<(HashMap<String, bool>, HashSet<String>), ModelError> {
    use xml::reader::XmlEvent;
    let mut out = HashMap::new();
    let mut with_limit = HashSet::new();
    let (mut depth, mut link, mut joint) = (0usize, None::<String>, None::<String>);
    let name_of = |attributes: Vec<xml::attribute::OwnedAttribute>| {
        (attributes.into_iter())
            .find(|a| a.name.local_name == "name")
            .map(|a| a.value)
            .unwrap_or_default()
    };
    for event in xml_events(text) {
        let event = event.map_err(|e| ModelError::Parse {
            source_name: source_name.into(),
            message: e.to_string(),
        })?;
        match event {
            XmlEvent::StartElement {
                name, attributes, ..
            } => {
                depth += 1;
                match (depth, name.local_name.as_str()) {
                    (2, "link") => {
                        let link_name = name_of(attributes);
                        out.entry(link_name.clone()).or_insert(false);
                        link = Some(link_name);
                    }
                    (2, "joint") => joint = Some(name_of(attributes)),
                    (3, "inertial") => {
                        if let Some(l) = &link {
                            out.insert(l.clone(), true);
                        }
                    }
                    (3, "limit") => {
                        if let Some(j) = &joint {
                            with_limit.insert(j.clone());
                        }
                    }
                    _ => {}
                }
            }
            XmlEvent::EndElement { .. } => {
                if depth == 2 {
                    (link, joint) = (None, None);
                }
                depth -= 1;
                if depth == 0 {
                    break; // urdf-rs reads the first root element alone
                }
            }
            _ => {}
        }
    }
    Ok((out, with_limit))
}

/// Deepest nesting of elements read: a URDF's own nest five deep (`robot`, `link`,
/// `visual`, `geometry`, `mesh`), extensions a few more. urdf-rs's parser recurses per
/// level and overflowed the stack (an abort) near 30 000.
const MAX_URDF_DEPTH: usize = 100;

/// The children that URDF elements take (the URDF specification's), for the elements
/// urdf-rs reads: the robot's and its links' and joints' subtrees.
const URDF_CHILDREN: &[(&str, &[&str])] = &[
    (
        "robot",
        &["link", "joint", "material", "transmission", "gazebo"],
    ),
    ("link", &["inertial", "visual", "collision"]),
    (
        "joint",
        &[
            "origin",
            "parent",
            "child",
            "axis",
            "calibration",
            "dynamics",
            "limit",
            "mimic",
            "safety_controller",
        ],
    ),
    ("inertial", &["origin", "mass", "inertia"]),
    ("visual", &["origin", "geometry", "material"]),
    // Not the specification's, but some exporters write a collision's material, which
    // urdf-rs skips harmlessly (`SKIPPED_CHILDREN`).
    ("collision", &["origin", "geometry", "material"]),
    (
        "geometry",
        &["box", "cylinder", "sphere", "mesh", "capsule"],
    ),
    ("material", &["color", "texture"]),
];

/// The attributes of the URDF elements urdf-rs reads (the specification's, with URDF
/// 1.1's limits), and those of them it cannot do without.
const URDF_ATTRIBUTES: &[(&str, &[&str], &[&str])] = &[
    ("link", &["name"], &["name"]),
    ("joint", &["name", "type"], &["name", "type"]),
    ("origin", &["xyz", "rpy"], &[]),
    ("parent", &["link"], &["link"]),
    ("child", &["link"], &["link"]),
    ("axis", &["xyz"], &["xyz"]),
    (
        "calibration",
        &["rising", "falling", "reference_position"],
        &[],
    ),
    ("dynamics", &["damping", "friction"], &[]),
    (
        "limit",
        &[
            "lower",
            "upper",
            "effort",
            "velocity",
            "acceleration",
            "deceleration",
            "jerk",
        ],
        &["velocity"],
    ),
    ("mimic", &["joint", "multiplier", "offset"], &["joint"]),
    (
        "safety_controller",
        &[
            "soft_lower_limit",
            "soft_upper_limit",
            "k_position",
            "k_velocity",
        ],
        &["k_velocity"],
    ),
    ("mass", &["value"], &["value"]),
    ("inertia", INERTIA_ENTRIES, INERTIA_ENTRIES),
    ("visual", &["name"], &[]),
    ("collision", &["name"], &[]),
    ("box", &["size"], &["size"]),
    ("cylinder", &["radius", "length"], &["radius", "length"]),
    ("capsule", &["radius", "length"], &["radius", "length"]),
    ("sphere", &["radius"], &["radius"]),
    ("mesh", &["filename", "scale"], &["filename"]),
    ("material", &["name"], &["name"]),
    ("color", &["rgba"], &["rgba"]),
    ("texture", &["filename"], &["filename"]),
];

const INERTIA_ENTRIES: &[&str] = &["ixx", "ixy", "ixz", "iyy", "iyz", "izz"];

/// Why the attributes of `element` are a mistake: one is a misspelling of an attribute
/// the element takes (`<limit lowr="-2">`: urdf-rs then reads the lower limit as 0), or
/// one it needs is missing (urdf-rs says "missing field `value`" at the enclosing link's
/// line). Unknown attributes that are no misspelling (extensions, namespaced ones) pass.
fn attribute_mistake(element: &str, attributes: &[OwnedAttribute]) -> Result<(), String> {
    let Some((_, takes, needs)) = URDF_ATTRIBUTES.iter().find(|(e, ..)| *e == element) else {
        return Ok(());
    };
    let an = if element.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    let plain = attributes.iter().filter(|a| a.name.prefix.is_none());
    for attribute in plain {
        let key = attribute.name.local_name.as_str();
        if takes.contains(&key) {
            continue;
        }
        if let Some(meant) = takes.iter().find(|t| is_misspelling(key, t)) {
            return Err(format!(
                "<{element} {key}=\"{}\">: `{key}` is not an attribute of <{element}>: \
                 `{meant}` misspelt? ({an} <{element}> takes {}; the parser would skip it)",
                attribute.value,
                takes.join(", ")
            ));
        }
    }
    let has = |key: &&str| attributes.iter().any(|a| a.name.local_name == *key);
    match needs.iter().find(|key| !has(key)) {
        Some(missing) => Err(format!(
            "<{element}> has no `{missing}` ({an} <{element}> needs {})",
            needs.join(", ")
        )),
        None => Ok(()),
    }
}

/// The structural mistakes urdf-rs passes over in silence, as an error with the line and
/// the link or joint: an element nested past [`MAX_URDF_DEPTH`], and, in the elements it
/// reads, a child that is a misspelling of one it takes (`<orgin>` in a joint: the joint
/// then sat at its parent's origin) or an element it takes elsewhere (`<mass>` directly
/// in a `<link>`), and an attribute misspelt or missing ([`attribute_mistake`]). Other
/// unknown elements (extensions: `<contact>`, `<gazebo>`'s) pass. Malformed XML passes
/// too: urdf-rs's error, located after it, says so.
fn check_structure(text: &str) -> Result<(), String> {
    use xml::common::Position;
    use xml::reader::XmlEvent;
    let mut reader = xml_events(text);
    // The open elements' names, and the link or joint they are in.
    let (mut open, mut owner) = (Vec::<String>::new(), String::new());
    loop {
        let Ok(event) = reader.next() else {
            return Ok(());
        };
        match event {
            XmlEvent::StartElement {
                name, attributes, ..
            } => {
                let line = reader.position().row + 1;
                let element = name.local_name;
                if open.len() >= MAX_URDF_DEPTH {
                    return Err(format!(
                        "line {line}: <{element}> is nested {} elements deep, past the {} \
                         a URDF can take",
                        open.len() + 1,
                        MAX_URDF_DEPTH
                    ));
                }
                if open.len() == 1 {
                    let named = attributes.iter().find(|a| a.name.local_name == "name");
                    let name = named.map_or("", |a| a.value.as_str());
                    owner = format!("{element} '{name}': ");
                }
                if let Some(parent) = open.last() {
                    if open.len() == 1 || urdf_rs_reads(&open) {
                        misplaced_child(parent, &element)
                            .map_err(|why| format!("line {line}: {owner}{why}"))?;
                    }
                }
                open.push(element);
                if urdf_rs_reads(&open) {
                    attribute_mistake(&open[open.len() - 1], &attributes)
                        .map_err(|why| format!("line {line}: {owner}{why}"))?;
                }
            }
            XmlEvent::EndElement { .. } => {
                open.pop();
                if open.is_empty() {
                    return Ok(()); // urdf-rs reads the first root element alone
                }
            }
            XmlEvent::EndDocument => return Ok(()),
            _ => {}
        }
    }
}

/// Children that URDF elements may hold but urdf-rs passes over: a collision's material
/// (some exporters write one; urdf-rs's `Collision` has none).
const SKIPPED_CHILDREN: &[(&str, &str)] = &[("collision", "material")];

/// Whether urdf-rs reads the element at the end of `path` (the open elements, root
/// first): one in a link, joint or material of the robot, below elements of the URDF
/// specification only, none of them a child it passes over ([`SKIPPED_CHILDREN`]).
fn urdf_rs_reads(path: &[String]) -> bool {
    let known = |e: &String| URDF_CHILDREN.iter().any(|(p, _)| p == e);
    let skipped = |w: &[String]| SKIPPED_CHILDREN.contains(&(w[0].as_str(), w[1].as_str()));
    path.len() >= 2
        && matches!(path[1].as_str(), "link" | "joint" | "material")
        && path[..path.len() - 1].iter().all(known)
        && !path.windows(2).any(skipped)
}

/// Why `child` in `parent` is a mistake: a misspelling of a child `parent` takes, or a
/// child of another element; `Ok` for one `parent` takes or an unknown one.
fn misplaced_child(parent: &str, child: &str) -> Result<(), String> {
    let Some((_, takes)) = URDF_CHILDREN.iter().find(|(p, _)| *p == parent) else {
        return Ok(());
    };
    if takes.contains(&child) {
        return Ok(());
    }
    let list = takes.iter().map(|t| format!("<{t}>")).collect::<Vec<_>>();
    let takes_text = format!("a <{parent}> takes {}", list.join(", "));
    // An element of another parent first: `<inertia>` in a `<link>` is misplaced, not a
    // misspelt `<inertial>`.
    let elsewhere = URDF_CHILDREN
        .iter()
        .filter(|(p, c)| *p != "robot" && c.contains(&child));
    let parents: Vec<String> = elsewhere.map(|(p, _)| format!("<{p}>")).collect();
    if !parents.is_empty() && parent != "robot" {
        return Err(format!(
            "<{child}> belongs in {}, not directly in <{parent}> ({takes_text}; the parser \
             would skip it)",
            parents.join(" or ")
        ));
    }
    match takes.iter().find(|t| is_misspelling(child, t)) {
        Some(meant) => Err(format!(
            "<{child}> in <{parent}> is not a URDF element: <{meant}> misspelt? ({takes_text}; \
             the parser would skip it)"
        )),
        None => Ok(()),
    }
}

/// Whether `name` is a misspelling of `word`: one or two letters apart (inserted,
/// dropped, changed or swapped), for a word long enough that such a name is not a word
/// of its own (`box`, `mesh`: one letter apart only).
fn is_misspelling(name: &str, word: &str) -> bool {
    let allowed = if word.len() >= 5 { 2 } else { 1 };
    name != word && edit_distance(name, word) <= allowed
}

/// The optimal-string-alignment distance between `a` and `b`: insertions, deletions,
/// substitutions and swaps of neighbours, each 1.
fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let mut d = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut best = (d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1)
                .min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = best;
        }
    }
    d[a.len()][b.len()]
}

/// The XML events of a URDF read as urdf-rs reads it: UTF-8 whatever the declaration
/// says (its parser ignores `encoding="…"`).
fn xml_events(text: &str) -> xml::reader::EventReader<&[u8]> {
    let config = xml::reader::ParserConfig2::new()
        .override_encoding(Some(xml::Encoding::Utf8))
        .ignore_invalid_encoding_declarations(true);
    xml::reader::EventReader::new_with_config(text.as_bytes(), config)
}

/// urdf-rs's message without serde's "custom: " prefix.
fn urdf_rs_message(e: &urdf_rs::UrdfError) -> String {
    let m = e.to_string();
    m.strip_prefix("custom: ").map_or(m.clone(), str::to_string)
}

/// Where urdf-rs's `message` comes from, for a message that names no place: the XML
/// parser's own error, with its line and column, when the XML is malformed (urdf-rs says
/// "No elements found"); else the first `<link>` or `<joint>` that urdf-rs refuses with
/// the same message on its own, as "line 12: link 'arm': missing field `izz`". `None`
/// when neither is found.
fn locate_refused_element(text: &str, message: &str) -> Option<String> {
    use xml::common::Position;
    use xml::reader::XmlEvent;
    use xml::writer::{EmitterConfig, EventWriter, XmlEvent as Out};
    let mut reader = xml_events(text);
    let mut depth = 0usize;
    // The element being copied: a writer holding it inside a root, its name, its line.
    let mut probe: Option<(EventWriter<Vec<u8>>, String, u64)> = None;
    loop {
        let event = match reader.next() {
            Ok(event) => event,
            Err(e) => return Some(format!("malformed XML at {e}")),
        };
        if let XmlEvent::StartElement {
            name, attributes, ..
        } = &event
        {
            depth += 1;
            let kind = name.local_name.as_str();
            if depth == 2 && matches!(kind, "link" | "joint") {
                let named = attributes.iter().find(|a| a.name.local_name == "name");
                let id = format!("{kind} '{}'", named.map_or("", |a| a.value.as_str()));
                let config = EmitterConfig::new().write_document_declaration(false);
                let mut w = config.create_writer(Vec::new());
                w.write(Out::start_element("robot").attr("name", "probe"))
                    .ok()?;
                probe = Some((w, id, reader.position().row + 1));
            }
        }
        if let (Some((w, ..)), Some(out)) = (&mut probe, event.as_writer_event()) {
            w.write(out).ok()?;
        }
        match event {
            XmlEvent::EndElement { .. } => {
                depth -= 1;
                let ended = if depth == 1 { probe.take() } else { None };
                if let Some((mut w, id, line)) = ended {
                    w.write(Out::end_element()).ok()?;
                    let alone = String::from_utf8(w.into_inner()).ok()?;
                    if let Err(e) = urdf_rs::read_from_string(&alone) {
                        if urdf_rs_message(&e) == message {
                            return Some(format!("line {line}: {id}: {message}"));
                        }
                    }
                }
                if depth == 0 {
                    return None;
                }
            }
            XmlEvent::EndDocument => return None,
            _ => {}
        }
    }
}

/// The first numeric attribute of the URDF that does not read as numbers, or a vector of
/// another length than its three (`rgba`: four), as "line 9: link 'l' <inertia
/// ixx=\"abc\">: 'abc' is not a number"; `None` if every one reads (or the XML itself is
/// malformed, which the parser's own message says better).
fn misread_number(text: &str) -> Option<String> {
    use xml::common::Position;
    use xml::reader::XmlEvent;
    const VECTORS: &[(&str, usize)] = &[
        ("xyz", 3),
        ("rpy", 3),
        ("size", 3),
        ("scale", 3),
        ("rgba", 4),
    ];
    const NUMERIC: &[(&str, &[&str])] = &[
        ("mass", &["value"]),
        ("inertia", &["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]),
        ("origin", &["xyz", "rpy"]),
        ("axis", &["xyz"]),
        ("limit", &["lower", "upper", "effort", "velocity"]),
        ("dynamics", &["damping", "friction"]),
        ("mimic", &["multiplier", "offset"]),
        ("box", &["size"]),
        ("cylinder", &["radius", "length"]),
        ("sphere", &["radius"]),
        ("mesh", &["scale"]),
        ("color", &["rgba"]),
    ];
    // Only the subtrees urdf-rs reads (not <gazebo>, <transmission>, …).
    let (mut depth, mut owner) = (0usize, None::<String>);
    let mut reader = xml_events(text);
    loop {
        match reader.next().ok()? {
            XmlEvent::StartElement {
                name, attributes, ..
            } => {
                depth += 1;
                let line = reader.position().row + 1;
                let element = name.local_name.as_str();
                let attribute = |key: &str| {
                    let a = attributes.iter().find(|a| a.name.local_name == key);
                    a.map(|a| a.value.as_str())
                };
                if depth == 2 {
                    let read = matches!(element, "link" | "joint" | "material");
                    let name = attribute("name").unwrap_or("");
                    owner = read.then(|| format!("{element} '{name}'"));
                }
                let Some(owner) = owner.as_ref().filter(|_| depth > 1) else {
                    continue;
                };
                let keys = NUMERIC.iter().find(|(e, _)| *e == element).map(|(_, k)| *k);
                for &key in keys.unwrap_or_default() {
                    let Some(value) = attribute(key) else {
                        continue;
                    };
                    let bad = value.split_whitespace().find(|x| x.parse::<f64>().is_err());
                    if let Some(word) = bad {
                        return Some(format!(
                            "line {line}: {owner} <{element} {key}=\"{value}\">: '{word}' is \
                             not a number"
                        ));
                    }
                    let wanted = VECTORS.iter().find(|(k, _)| *k == key).map(|(_, n)| *n);
                    let count = value.split_whitespace().count();
                    if let Some(n) = wanted.filter(|n| *n != count) {
                        return Some(format!(
                            "line {line}: {owner} <{element} {key}=\"{value}\">: {count} \
                             numbers, where it takes {n}"
                        ));
                    }
                }
            }
            XmlEvent::EndElement { .. } => {
                depth -= 1;
                if depth == 0 {
                    return None;
                }
            }
            XmlEvent::EndDocument => return None,
            _ => {}
        }
    }
}

impl Model {
    /// Loads a URDF file; the root link becomes a floating base or the fixed world.
    pub fn from_urdf_file(path: impl AsRef<Path>, base: BaseKind) -> Result<Model, ModelError> {
        let path = path.as_ref();
        let src = UrdfSource::from_file(path)?;
        Model::from_urdf(&src, base).map_err(|e| e.in_file(path.display().to_string()))
    }

    /// Builds a model from a checked URDF.
    pub fn from_urdf(src: &UrdfSource, base: BaseKind) -> Result<Model, ModelError> {
        ModelBuilder::from_urdf(src, base)?.build()
    }
}

impl ModelBuilder {
    /// A builder holding the bodies of a checked URDF, to which more (an arm) can be
    /// attached before `build`.
    pub fn from_urdf(src: &UrdfSource, base: BaseKind) -> Result<ModelBuilder, ModelError> {
        let root = src.root_link()?;
        let mut b = ModelBuilder::new(src.robot.name.clone());
        let root_body = match base {
            BaseKind::Floating => {
                if !src.link_has_inertial(&root) {
                    let link = root.clone();
                    return Err(ModelError::FloatingRootWithoutInertial { link });
                }
                let inertia = src.link_inertia(&root);
                let joint_name = format!("{root}_free");
                let free = JointKind::Free;
                Some(b.add_body(
                    &root,
                    None,
                    &joint_name,
                    free,
                    Transform::identity(),
                    inertia,
                    JointLimits::unlimited(),
                )?)
            }
            BaseKind::Fixed => None,
        };
        add_subtree(&mut b, src, &root, root_body, Transform::identity())?;
        Ok(b)
    }

    /// Attaches the links of a URDF below `parent`: the URDF's root link is fixed to
    /// `parent` at pose `X_PM` (the mount) and merged into it.
    pub fn attach_urdf(
        &mut self,
        src: &UrdfSource,
        parent: usize,
        X_PM: Transform,
    ) -> Result<(), ModelError> {
        let root = src.root_link()?;
        let inertia = src.link_inertia(&root);
        self.merge_inertia(parent, &X_PM, &inertia);
        // A root named `world` (ROS arms fix theirs to one) is the mount itself: no frame
        // of that name, which is the world's.
        if root != super::WORLD_FRAME {
            self.add_frame(&root, parent, X_PM)?;
        }
        add_subtree(self, src, &root, Some(parent), X_PM)
    }
}

fn check_moving_link(src: &UrdfSource, link: &str) -> Result<(), ModelError> {
    if !src.link_has_inertial(link) {
        return Err(ModelError::MissingInertial { link: link.into() });
    }
    Ok(())
}

/// Adds the children of `link`, which lives in body `body` at pose `X_BL` (`None`: world).
fn add_subtree(
    b: &mut ModelBuilder,
    src: &UrdfSource,
    link: &str,
    body: Option<usize>,
    X_BL: Transform,
) -> Result<(), ModelError> {
    for joint in src.robot.joints.iter().filter(|j| j.parent.link == link) {
        if let Some(mimic) = &joint.mimic {
            // A mimic joint is a constraint between two joints; simulated as a free joint
            // it moved on its own, unsaid.
            return Err(ModelError::MimicJoint {
                joint: joint.name.clone(),
                leader: mimic.joint.clone(),
            });
        }
        let child = joint.child.link.as_str();
        let X_LJ = Transform::from_rpy_xyz(joint.origin.rpy.0, joint.origin.xyz.0);
        let X_BJ = X_BL.compose(&X_LJ);
        let axis = Vector3::from(joint.axis.xyz.0);
        let kind = match joint.joint_type {
            urdf_rs::JointType::Fixed => None,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                Some(JointKind::Revolute { axis })
            }
            urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic { axis }),
            ref other => {
                return Err(ModelError::UnsupportedJoint {
                    joint: joint.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                })
            }
        };
        match kind {
            None => {
                // Fixed joint: merge the child into this body (the world ignores mass).
                if let Some(body) = body {
                    b.merge_inertia(body, &X_BJ, &src.link_inertia(child));
                    b.add_frame(child, body, X_BJ)?;
                }
                add_subtree(b, src, child, body, X_BJ)?;
            }
            Some(kind) => {
                check_moving_link(src, child)?;
                check_limit_given(src, joint)?;
                let limits = joint_limits(joint);
                let new = b.add_body(
                    child,
                    body,
                    &joint.name,
                    kind,
                    X_BJ,
                    src.link_inertia(child),
                    limits,
                )?;
                add_subtree(b, src, child, Some(new), Transform::identity())?;
            }
        }
    }
    Ok(())
}

/// A revolute or prismatic joint has a `<limit>`, as the URDF specification (and ROS's
/// parser) requires: urdf-rs reads a missing one as zeros, which made the joint
/// unlimited without a word.
fn check_limit_given(src: &UrdfSource, joint: &urdf_rs::Joint) -> Result<(), ModelError> {
    let kind = match joint.joint_type {
        urdf_rs::JointType::Revolute => "revolute",
        urdf_rs::JointType::Prismatic => "prismatic",
        _ => return Ok(()),
    };
    match src.joint_has_limit(&joint.name) {
        true => Ok(()),
        false => Err(ModelError::MissingLimit {
            joint: joint.name.clone(),
            kind,
        }),
    }
}

fn joint_limits(joint: &urdf_rs::Joint) -> JointLimits {
    let l = &joint.limit;
    let unlimited_position = matches!(joint.joint_type, urdf_rs::JointType::Continuous)
        || (l.lower == 0.0 && l.upper == 0.0);
    // URDF files write 0 (or leave out, which urdf-rs reads as 0) for no limit; anything
    // else, negative or NaN, goes to the builder's checks, which name it.
    let positive_or_inf = |x: f64| if x == 0.0 { f64::INFINITY } else { x };
    JointLimits {
        lower: if unlimited_position {
            f64::NEG_INFINITY
        } else {
            l.lower
        },
        upper: if unlimited_position {
            f64::INFINITY
        } else {
            l.upper
        },
        effort: positive_or_inf(l.effort),
        velocity: positive_or_inf(l.velocity),
    }
}
