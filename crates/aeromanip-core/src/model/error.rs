//! Structured errors of model construction and validation.

use thiserror::Error;

/// Why a model could not be built, or a state was rejected. Every variant names the
/// file, link, joint or field at fault and the offending value.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// The file could not be read.
    #[error("cannot read '{path}': {message}")]
    Io { path: String, message: String },
    /// The URDF is not well-formed or misses a required attribute.
    #[error("invalid URDF '{source_name}': {message}")]
    Parse {
        source_name: String,
        message: String,
    },
    /// An error found in a named file: wraps the error with the file name.
    #[error("{path}: {error}")]
    InFile {
        path: String,
        error: Box<ModelError>,
    },
    /// A link moved by a joint has no `<inertial>` element.
    #[error(
        "link '{link}' is moved by a joint but has no <inertial> (urdf would treat it as massless)"
    )]
    MissingInertial { link: String },
    /// The root link of a floating base has no `<inertial>` element.
    #[error(
        "link '{link}' is the root of a floating base but has no <inertial>: a free body needs \
         a mass (give the link an <inertial>; a robot fixed to the world is loaded with a \
         fixed base instead, as an arm is)"
    )]
    FloatingRootWithoutInertial { link: String },
    /// A revolute or prismatic joint has no `<limit>` element.
    #[error(
        "joint '{joint}' is {kind} but has no <limit> (the URDF specification requires one, \
         with effort and velocity{})",
        match *kind {
            "revolute" => "; a revolute joint without position limits is type=\"continuous\"",
            _ => "",
        }
    )]
    MissingLimit { joint: String, kind: &'static str },
    /// A link's mass is zero, negative or not finite.
    #[error("link '{link}' has mass {mass} kg: the mass of a moving link must be positive")]
    NonPositiveMass { link: String, mass: f64 },
    /// A link's rotational inertia is not physical.
    #[error("link '{link}' has an invalid inertia: {reason}")]
    InvalidInertia { link: String, reason: String },
    /// A joint names a parent link that does not exist.
    #[error("joint '{joint}' names parent link '{parent}', which does not exist")]
    UnknownParent { joint: String, parent: String },
    /// A joint names a child link that does not exist.
    #[error("joint '{joint}' names child link '{child}', which does not exist")]
    UnknownChild { joint: String, child: String },
    /// A link is the child of two joints.
    #[error("link '{link}' is the child of two joints, '{first}' and '{second}'")]
    MultipleParents {
        link: String,
        first: String,
        second: String,
    },
    /// The joints form a cycle.
    #[error("the joints form a cycle through link '{link}'")]
    Cycle { link: String },
    /// Several links have no parent.
    #[error("the tree has several root links: {roots:?}; it needs exactly one")]
    MultipleRoots { roots: Vec<String> },
    /// The robot has no link at all (a link with a parent everywhere is a `Cycle`).
    #[error("the robot has no <link>: a model needs at least one")]
    NoRoot,
    /// A joint axis has zero length.
    #[error("joint '{joint}' has a zero axis {axis:?}")]
    ZeroAxis { joint: String, axis: [f64; 3] },
    /// A number is NaN or infinite.
    #[error("{element}: field '{field}' is not finite ({value})")]
    NonFinite {
        element: String,
        field: String,
        value: f64,
    },
    /// A joint type the simulator does not support.
    #[error("joint '{joint}' has type '{kind}', which is not supported (use revolute, continuous, prismatic or fixed)")]
    UnsupportedJoint { joint: String, kind: String },
    /// A joint that follows another (`<mimic>`): a constraint the simulator does not model.
    #[error("joint '{joint}' mimics joint '{leader}' (<mimic>), which is not supported: a constraint between joints (remove the <mimic>, and the joint moves on its own, or make the joint fixed)")]
    MimicJoint { joint: String, leader: String },
    /// A joint's effort or velocity limit is negative.
    #[error("joint '{joint}' has {field} limit {value}: it must be positive, or 0 for none (as in a URDF)")]
    NegativeLimit {
        joint: String,
        field: &'static str,
        value: f64,
    },
    /// A joint's lower limit exceeds its upper limit.
    #[error("joint '{joint}' has lower limit {lower} above its upper limit {upper}")]
    InvalidLimits {
        joint: String,
        lower: f64,
        upper: f64,
    },
    /// Two links, joints or frames share a name; `note` says whose the first is, when
    /// not the file's own (`""` otherwise).
    #[error("duplicate {kind} name '{name}'{note}")]
    DuplicateName {
        kind: &'static str,
        name: String,
        note: String,
    },
    /// A link is named `world`, or as a link of the model it is attached to (an arm's
    /// root named as the airframe's); `why` says which.
    #[error("link name '{name}' is taken: {why}")]
    ReservedName { name: String, why: &'static str },
    /// A body or frame named in a call does not exist.
    #[error("no {kind} named '{name}' in the model")]
    NotFound { kind: &'static str, name: String },
    /// A free joint somewhere other than at the root of the tree.
    #[error("joint '{joint}': a free joint must connect a root body to the world")]
    FreeJointNotAtRoot { joint: String },
    /// A state vector of the wrong size or with non-finite entries.
    #[error("invalid {field}: {reason}")]
    InvalidState { field: String, reason: String },
}

impl ModelError {
    /// Wraps the error with the file it was found in.
    pub fn in_file(self, path: impl Into<String>) -> ModelError {
        match self {
            // I/O and parse errors already name the file.
            e @ (ModelError::Io { .. } | ModelError::Parse { .. } | ModelError::InFile { .. }) => e,
            e => ModelError::InFile {
                path: path.into(),
                error: Box::new(e),
            },
        }
    }
}
