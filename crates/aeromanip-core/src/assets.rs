//! The shipped assets (vehicle, URDFs, scenarios), embedded in the library so that the
//! CLI and the Python wheel run the paper's scenarios from anywhere.
//!
//! A scenario names its vehicle and arm by path relative to itself; for an embedded
//! scenario those paths resolve here first.

/// The prefix of a path that names a shipped asset wherever the file naming it is
/// (`vehicle = "shipped:vehicles/s1000.toml"`), as `Scenario::to_toml` writes them; a
/// URDF (`UrdfSource::from_file`) and a vehicle's `body_urdf` take it too.
pub const SHIPPED_PREFIX: &str = "shipped:";

/// The embedded asset a path names with [`SHIPPED_PREFIX`]
/// (`shipped:urdf/arm_3dof.urdf`): `None` for a path without the prefix, else its text,
/// or the error that it names no asset, listing those of its kind (extension).
pub fn shipped(path: &str) -> Option<Result<&'static str, String>> {
    let asset = path.strip_prefix(SHIPPED_PREFIX)?;
    Some(embedded(asset).ok_or_else(|| {
        let kind = asset.rsplit_once('.').map_or("", |(_, e)| e);
        let same_kind: Vec<String> = (EMBEDDED.iter())
            .filter(|(p, _)| p.ends_with(&format!(".{kind}")))
            .map(|(p, _)| format!("{SHIPPED_PREFIX}{p}"))
            .collect();
        let known = match same_kind.is_empty() {
            true => EMBEDDED
                .iter()
                .map(|(p, _)| format!("{SHIPPED_PREFIX}{p}"))
                .collect(),
            false => same_kind,
        };
        format!("no shipped asset '{asset}' (shipped: {})", known.join(", "))
    }))
}

/// `(path relative to assets/, contents)` of every embedded file.
pub const EMBEDDED: &[(&str, &str)] = &[
    (
        "vehicles/s1000.toml",
        include_str!("../../../assets/vehicles/s1000.toml"),
    ),
    (
        "urdf/s1000_body.urdf",
        include_str!("../../../assets/urdf/s1000_body.urdf"),
    ),
    (
        "urdf/arm_1dof.urdf",
        include_str!("../../../assets/urdf/arm_1dof.urdf"),
    ),
    (
        "urdf/arm_3dof.urdf",
        include_str!("../../../assets/urdf/arm_3dof.urdf"),
    ),
    (
        "scenarios/swing-1dof.toml",
        include_str!("../../../assets/scenarios/swing-1dof.toml"),
    ),
    (
        "scenarios/pick-place.toml",
        include_str!("../../../assets/scenarios/pick-place.toml"),
    ),
    (
        "scenarios/hover.toml",
        include_str!("../../../assets/scenarios/hover.toml"),
    ),
    (
        "scenarios/rotor-failure.toml",
        include_str!("../../../assets/scenarios/rotor-failure.toml"),
    ),
];

/// Contents of the embedded asset at `path` (relative to `assets/`, `..` segments
/// resolved), if there is one.
pub fn embedded(path: &str) -> Option<&'static str> {
    let normal = normalize(path);
    EMBEDDED
        .iter()
        .find(|(p, _)| *p == normal)
        .map(|(_, text)| *text)
}

/// The `shipped:` name of the asset in `folder` (`vehicles`, `urdf`) with the file name
/// of `path` (`../vehicles/s1000.toml` gives `shipped:vehicles/s1000.toml`), for a path
/// that cannot be read: a file copied out of `assets/` keeps its relative paths.
pub fn shipped_name_like(path: &str, folder: &str) -> Option<String> {
    let file = path.rsplit(['/', '\\']).next()?;
    let asset = format!("{folder}/{file}");
    embedded(&asset).map(|_| format!("{SHIPPED_PREFIX}{asset}"))
}

/// Names of the shipped scenarios (file stems under `scenarios/`).
pub fn scenario_names() -> Vec<&'static str> {
    EMBEDDED
        .iter()
        .filter_map(|(p, _)| {
            p.strip_prefix("scenarios/")
                .and_then(|f| f.strip_suffix(".toml"))
        })
        .collect()
}

/// Resolves `.` and `..` in a `/`-separated relative path.
pub fn normalize(path: &str) -> String {
    let mut parts: Vec<&str> = Vec::new();
    for part in path.split('/') {
        match part {
            "" | "." => {}
            ".." => {
                parts.pop();
            }
            p => parts.push(p),
        }
    }
    parts.join("/")
}

/// Joins `relative` to the directory of `base` (both `/`-separated, relative to assets/).
pub fn join(base: &str, relative: &str) -> String {
    let dir = base.rsplit_once('/').map_or("", |(d, _)| d);
    normalize(&format!("{dir}/{relative}"))
}
