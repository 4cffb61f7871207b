//! What a URDF says a robot looks like (`<visual>`): shapes in their links' frames, for
//! the viewers of a log. No physics reads them.

use super::UrdfSource;
use crate::spatial::Transform;
use std::collections::HashMap;

/// A `<visual>` shape, in the URDF's units (m).
#[derive(Clone, Debug, PartialEq)]
pub enum VisualShape {
    /// A box of these side lengths, centred on its pose.
    Box([f64; 3]),
    /// A cylinder along its pose's z axis, centred on it.
    Cylinder { radius: f64, length: f64 },
    /// A sphere centred on its pose.
    Sphere { radius: f64 },
    /// A capsule along z: a cylinder of `length` with hemispherical caps.
    Capsule { radius: f64, length: f64 },
    /// A mesh file, as the URDF names it (`package://…`, a path): not read here.
    Mesh { filename: String },
}

/// One `<visual>` of a link: its shape, where it sits in the link's frame, and its colour
/// (RGBA in 0..1) when its material gives one, here or by name elsewhere in the file.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkVisual {
    /// The link it belongs to.
    pub link: String,
    /// Its pose in the link's frame (the visual's `<origin>`).
    pub pose: Transform,
    /// Its geometry.
    pub shape: VisualShape,
    /// Its colour, if the material has one.
    pub rgba: Option<[f64; 4]>,
}

impl UrdfSource {
    /// Every `<visual>` of every link, in file order. A material named without a colour
    /// takes the colour defined for that name at the top level or in an earlier visual.
    pub fn visuals(&self) -> Vec<LinkVisual> {
        let mut named: HashMap<&str, [f64; 4]> = HashMap::new();
        for m in &self.robot.materials {
            if let Some(c) = &m.color {
                named.insert(m.name.as_str(), c.rgba.0);
            }
        }
        let mut out = Vec::new();
        for link in &self.robot.links {
            for v in &link.visual {
                let rgba = v.material.as_ref().and_then(|m| match &m.color {
                    Some(c) => {
                        named.entry(m.name.as_str()).or_insert(c.rgba.0);
                        Some(c.rgba.0)
                    }
                    None => named.get(m.name.as_str()).copied(),
                });
                out.push(LinkVisual {
                    link: link.name.clone(),
                    pose: Transform::from_rpy_xyz(v.origin.rpy.0, v.origin.xyz.0),
                    shape: shape_of(&v.geometry),
                    rgba,
                });
            }
        }
        out
    }
}

fn shape_of(geometry: &urdf_rs::Geometry) -> VisualShape {
    match geometry {
        urdf_rs::Geometry::Box { size } => VisualShape::Box(size.0),
        urdf_rs::Geometry::Cylinder { radius, length } => VisualShape::Cylinder {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Sphere { radius } => VisualShape::Sphere { radius: *radius },
        urdf_rs::Geometry::Capsule { radius, length } => VisualShape::Capsule {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Mesh { filename, .. } => VisualShape::Mesh {
            filename: filename.clone(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn visuals_keep_their_pose_shape_and_named_colour() {
        let text = r#"<robot name="r">
            <material name="red"><color rgba="1 0 0 1"/></material>
            <link name="a">
              <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.2"/></geometry><material name="grey"><color rgba="0.5 0.5 0.5 1"/></material></visual>
              <visual><geometry><sphere radius="0.03"/></geometry><material name="red"/></visual>
            </link>
            <link name="b">
              <visual><geometry><box size="0.1 0.2 0.3"/></geometry><material name="grey"/></visual>
              <visual><geometry><mesh filename="package://x/y.stl"/></geometry></visual>
            </link>
            <joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint>
          </robot>"#;
        let v = UrdfSource::from_str(text, "t.urdf").unwrap().visuals();
        assert_eq!(v.len(), 4);
        assert_eq!(
            v[0].shape,
            VisualShape::Cylinder {
                radius: 0.02,
                length: 0.2
            }
        );
        assert_eq!(v[0].pose.translation.z, -0.1);
        assert_eq!(
            v[1].rgba,
            Some([1.0, 0.0, 0.0, 1.0]),
            "the top-level colour"
        );
        assert_eq!(v[2].link, "b");
        assert_eq!(v[2].rgba, Some([0.5, 0.5, 0.5, 1.0]), "named earlier");
        assert_eq!(v[2].shape, VisualShape::Box([0.1, 0.2, 0.3]));
        assert!(
            matches!(&v[3].shape, VisualShape::Mesh { filename } if filename == "package://x/y.stl")
        );
        assert_eq!(v[3].rgba, None);
    }
}
