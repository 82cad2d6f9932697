//! URDF XML → plain link and joint records (no tree logic yet). Everything the
//! dynamics needs is read strictly: a number that should be there and is not is an
//! error, never a default. Only the URDF specification's own defaults apply (an absent
//! `<origin>` is the identity, an absent `<axis>` is (1, 0, 0)).

use roxmltree::Node;

use super::error::UrdfError;
use crate::rbd::spatial::{Mat3, Se3, Vec3};
use crate::rbd::Shape;

pub(crate) struct RawInertial {
    pub origin: Se3,
    pub mass: f64,
    /// Rotational inertia about the CoM, in the inertial frame.
    pub inertia: Mat3,
}

pub(crate) struct RawLink {
    pub name: String,
    pub element: String,
    pub inertial: Option<RawInertial>,
    pub visuals: Vec<(Se3, Shape)>,
}

#[derive(Default)]
pub(crate) struct RawLimit {
    pub lower: Option<f64>,
    pub upper: Option<f64>,
    pub effort: Option<f64>,
    pub velocity: Option<f64>,
}

pub(crate) struct RawJoint {
    pub name: String,
    pub element: String,
    pub kind: String,
    pub origin: Se3,
    pub parent: String,
    pub child: String,
    pub axis: Vec3,
    pub limit: Option<RawLimit>,
    pub mimic: bool,
}

pub(crate) struct RawRobot {
    pub name: String,
    pub links: Vec<RawLink>,
    pub joints: Vec<RawJoint>,
}

/// Parses the text of a URDF; `file` names it in errors.
pub(crate) fn parse(file: &str, text: &str) -> Result<RawRobot, UrdfError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| UrdfError::Xml {
        file: file.to_string(),
        reason: e.to_string(),
    })?;
    let p = Parser { file, doc: &doc };
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(p.invalid(root, "the root element must be <robot>".into()));
    }
    let name = root.attribute("name").unwrap_or("").to_string();
    let mut links = Vec::new();
    let mut joints = Vec::new();
    for node in root.children().filter(Node::is_element) {
        match node.tag_name().name() {
            "link" => links.push(p.link(node)?),
            "joint" => joints.push(p.joint(node)?),
            _ => {} // materials, transmissions, gazebo: not ours
        }
    }
    Ok(RawRobot {
        name,
        links,
        joints,
    })
}

struct Parser<'a, 'input> {
    file: &'a str,
    doc: &'a roxmltree::Document<'input>,
}

impl Parser<'_, '_> {
    fn line(&self, node: Node) -> u32 {
        self.doc.text_pos_at(node.range().start).row
    }

    /// ``link `name` (line N)`` for named elements, `<tag> (line N)` otherwise.
    fn describe(&self, node: Node) -> String {
        let tag = node.tag_name().name();
        match node.attribute("name") {
            Some(n) if tag == "link" || tag == "joint" => {
                format!("{tag} `{n}` (line {})", self.line(node))
            }
            _ => format!("<{tag}> (line {})", self.line(node)),
        }
    }

    /// The element path from the enclosing link/joint, e.g.
    /// ``link `a` (line 3) <inertial> <mass> (line 5)``.
    fn path(&self, node: Node) -> String {
        let mut parts = Vec::new();
        let mut cur = Some(node);
        while let Some(n) = cur {
            if !n.is_element() || n.tag_name().name() == "robot" {
                break;
            }
            let tag = n.tag_name().name();
            if tag == "link" || tag == "joint" {
                parts.push(self.describe(n));
                break;
            }
            parts.push(if parts.is_empty() {
                self.describe(n)
            } else {
                format!("<{tag}>")
            });
            cur = n.parent();
        }
        parts.reverse();
        parts.join(" ")
    }

    fn invalid(&self, node: Node, reason: String) -> UrdfError {
        UrdfError::Invalid {
            file: self.file.to_string(),
            element: self.path(node),
            reason,
        }
    }

    fn child<'a, 'i>(&self, node: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
        node.children()
            .find(|c| c.is_element() && c.tag_name().name() == tag)
    }

    fn required_child<'a, 'i>(
        &self,
        node: Node<'a, 'i>,
        tag: &str,
    ) -> Result<Node<'a, 'i>, UrdfError> {
        self.child(node, tag)
            .ok_or_else(|| self.invalid(node, format!("missing <{tag}>")))
    }

    fn number(&self, node: Node, attr: &str, text: &str) -> Result<f64, UrdfError> {
        let x: f64 = text.trim().parse().map_err(|_| {
            self.invalid(
                node,
                format!("attribute `{attr}`: `{text}` is not a number"),
            )
        })?;
        if !x.is_finite() {
            return Err(self.invalid(node, format!("attribute `{attr}`: `{text}` is not finite")));
        }
        Ok(x)
    }

    fn optional_f64(&self, node: Node, attr: &str) -> Result<Option<f64>, UrdfError> {
        node.attribute(attr)
            .map(|t| self.number(node, attr, t))
            .transpose()
    }

    fn required_f64(&self, node: Node, attr: &str) -> Result<f64, UrdfError> {
        self.optional_f64(node, attr)?
            .ok_or_else(|| self.invalid(node, format!("missing attribute `{attr}`")))
    }

    fn triple(&self, node: Node, attr: &str, text: &str) -> Result<[f64; 3], UrdfError> {
        let parts: Vec<&str> = text.split_whitespace().collect();
        if parts.len() != 3 {
            return Err(self.invalid(
                node,
                format!("attribute `{attr}`: expected 3 numbers, got `{text}`"),
            ));
        }
        let mut out = [0.0; 3];
        for (o, t) in out.iter_mut().zip(&parts) {
            *o = self.number(node, attr, t)?;
        }
        Ok(out)
    }

    /// `<origin xyz rpy>` under `node`; the identity if absent (URDF's default).
    fn origin(&self, node: Node) -> Result<Se3, UrdfError> {
        let Some(o) = self.child(node, "origin") else {
            return Ok(Se3::IDENTITY);
        };
        let xyz = match o.attribute("xyz") {
            Some(t) => self.triple(o, "xyz", t)?,
            None => [0.0; 3],
        };
        let rpy = match o.attribute("rpy") {
            Some(t) => self.triple(o, "rpy", t)?,
            None => [0.0; 3],
        };
        Ok(Se3::from_xyz_rpy(xyz, rpy))
    }

    fn link(&self, node: Node) -> Result<RawLink, UrdfError> {
        let name = node
            .attribute("name")
            .ok_or_else(|| self.invalid(node, "missing attribute `name`".into()))?
            .to_string();
        let inertial = match self.child(node, "inertial") {
            None => None,
            Some(i) => {
                let mass_node = self.required_child(i, "mass")?;
                let mass = self.required_f64(mass_node, "value")?;
                if mass < 0.0 {
                    return Err(self.invalid(mass_node, format!("negative mass {mass}")));
                }
                let t = self.required_child(i, "inertia")?;
                let mut v = [0.0; 6];
                for (slot, attr) in v.iter_mut().zip(["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]) {
                    *slot = self.required_f64(t, attr)?;
                }
                let [xx, xy, xz, yy, yz, zz] = v;
                Some(RawInertial {
                    origin: self.origin(i)?,
                    mass,
                    inertia: Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
                })
            }
        };
        let mut visuals = Vec::new();
        for vis in node
            .children()
            .filter(|c| c.is_element() && c.tag_name().name() == "visual")
        {
            let Some(geometry) = self.child(vis, "geometry") else {
                continue;
            };
            let Some(shape_node) = geometry.children().find(Node::is_element) else {
                continue;
            };
            let shape = match shape_node.tag_name().name() {
                "box" => {
                    let t = shape_node.attribute("size").ok_or_else(|| {
                        self.invalid(shape_node, "missing attribute `size`".into())
                    })?;
                    Shape::Box {
                        size: self.triple(shape_node, "size", t)?,
                    }
                }
                "cylinder" => Shape::Cylinder {
                    radius: self.required_f64(shape_node, "radius")?,
                    length: self.required_f64(shape_node, "length")?,
                },
                "sphere" => Shape::Sphere {
                    radius: self.required_f64(shape_node, "radius")?,
                },
                _ => continue, // meshes: dropped (no mesh loading here)
            };
            visuals.push((self.origin(vis)?, shape));
        }
        Ok(RawLink {
            name,
            element: self.describe(node),
            inertial,
            visuals,
        })
    }

    fn joint(&self, node: Node) -> Result<RawJoint, UrdfError> {
        let name = node
            .attribute("name")
            .ok_or_else(|| self.invalid(node, "missing attribute `name`".into()))?
            .to_string();
        let kind = node
            .attribute("type")
            .ok_or_else(|| self.invalid(node, "missing attribute `type`".into()))?
            .to_string();
        let link_of = |tag: &str| -> Result<String, UrdfError> {
            let c = self.required_child(node, tag)?;
            c.attribute("link")
                .map(str::to_string)
                .ok_or_else(|| self.invalid(c, "missing attribute `link`".into()))
        };
        let parent = link_of("parent")?;
        let child = link_of("child")?;
        let axis = match self.child(node, "axis") {
            None => Vec3::x(),
            Some(a) => {
                let t = a
                    .attribute("xyz")
                    .ok_or_else(|| self.invalid(a, "missing attribute `xyz`".into()))?;
                let v = Vec3::from(self.triple(a, "xyz", t)?);
                let norm = v.norm();
                if norm < 1e-12 {
                    return Err(self.invalid(a, format!("zero axis `{t}`")));
                }
                v / norm
            }
        };
        let limit = match self.child(node, "limit") {
            None => None,
            Some(l) => Some(RawLimit {
                lower: self.optional_f64(l, "lower")?,
                upper: self.optional_f64(l, "upper")?,
                effort: self.optional_f64(l, "effort")?,
                velocity: self.optional_f64(l, "velocity")?,
            }),
        };
        Ok(RawJoint {
            name,
            element: self.describe(node),
            kind,
            origin: self.origin(node)?,
            parent,
            child,
            axis,
            limit,
            mimic: self.child(node, "mimic").is_some(),
        })
    }
}
