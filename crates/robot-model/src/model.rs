//! The kinematic tree: links, joints, attached points, and URDF loading.
//!
//! A [`Model`] is validated once when it is built (one root, no cycles, every joint's
//! links exist, finite origins, unit axes, sane limits) and stored in topological
//! order (depth-first from the root, children in file order): link 0 is the root and
//! joint `j` moves link `j + 1`, whose parent link has a smaller index. Forward kinematics is therefore one pass over the joints.
//!
//! The configuration vector `q` holds one value per *active* joint (revolute,
//! continuous or prismatic, not a mimic), in joint order; [`Model::dof_names`] lists
//! them. URDF `floating` joints become six active joints `<name>_tx, _ty, _tz, _rz,
//! _ry, _rx` (translations along the joint frame's axes, then intrinsic z-y-x
//! rotations), `planar` joints three (`_tu`, `_tv` in the plane, `_r` about its normal);
//! the intermediate links are named `<joint>::<suffix>`.
//!
//! Links named `marker_<name>` attached by a fixed joint become the attached point
//! `<name>` on their parent link (see [`Model::points`]).

use crate::error::{Error, Result};
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::path::Path;

/// Prefix of links that define attached points.
pub const MARKER_PREFIX: &str = "marker_";

/// How a joint moves its child link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, within limits.
    Revolute,
    /// Rotation about the axis without limits.
    Continuous,
    /// Translation along the axis, within limits.
    Prismatic,
    /// No motion.
    Fixed,
}

impl JointKind {
    /// `true` for the kinds that move (all but fixed).
    pub fn is_moving(self) -> bool {
        self != JointKind::Fixed
    }
}

/// Joint limits: position range (rad or m), velocity and effort as in URDF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lower position limit.
    pub lower: f64,
    /// Upper position limit.
    pub upper: f64,
    /// Maximum speed (rad/s or m/s); infinite when not given.
    pub velocity: f64,
    /// Maximum effort (N m or N); infinite when not given.
    pub effort: f64,
}

/// A joint that follows another: `value = multiplier · q_source + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mimic {
    /// Index of the followed joint (an active joint).
    pub source: usize,
    /// Gain.
    pub multiplier: f64,
    /// Offset (rad or m).
    pub offset: f64,
}

/// A joint of a validated model.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name (unique).
    pub name: String,
    /// Motion type.
    pub kind: JointKind,
    /// Parent link index.
    pub parent: usize,
    /// Child link index (always `joint index + 1`).
    pub child: usize,
    /// Pose of the joint frame in the parent link frame (URDF `<origin>`).
    pub parent_from_joint: Isometry3<f64>,
    /// Motion axis in the joint frame (unit).
    pub axis: Unit<Vector3<f64>>,
    /// Position limits, `None` when unbounded (continuous joints, or limits omitted).
    pub limits: Option<Limits>,
    /// Set for mimic joints.
    pub mimic: Option<Mimic>,
    /// Index into the configuration vector for active joints.
    pub dof: Option<usize>,
}

/// A primitive or mesh shape in a link's frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// Box with full side lengths (m).
    Box {
        /// Side lengths along x, y, z.
        size: Vector3<f64>,
    },
    /// Cylinder along the shape frame's z axis.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// Capsule along z: `length` between the centres of the two hemispherical caps.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Distance between cap centres (m).
        length: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A mesh, kept by name only (not loaded).
    Mesh {
        /// File name as in the URDF.
        filename: String,
        /// Scale per axis.
        scale: Vector3<f64>,
    },
}

/// A shape placed on a link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkShape {
    /// Pose of the shape frame in the link frame.
    pub link_from_shape: Isometry3<f64>,
    /// The shape.
    pub geometry: Geometry,
}

/// A link of a validated model.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Name (unique).
    pub name: String,
    /// The joint that moves it (`None` for the root; otherwise `index - 1`).
    pub parent_joint: Option<usize>,
    /// Collision shapes (used for vision: rendering, distances, sampling).
    pub collision: Vec<LinkShape>,
    /// Visual shapes.
    pub visual: Vec<LinkShape>,
}

/// A named point attached to a link (a marker, an end effector).
#[derive(Debug, Clone, PartialEq)]
pub struct AttachedPoint {
    /// Name (unique among points).
    pub name: String,
    /// Link it moves with.
    pub link: usize,
    /// Position in that link's frame (m).
    pub offset: Vector3<f64>,
}

/// The motion type of a joint description, before floating and planar joints are
/// expanded into one-DOF joints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// One of the one-DOF kinds (or fixed).
    Simple(JointKind),
    /// Six DOF: three translations, three rotations.
    Floating,
    /// Three DOF: two translations in the plane normal to the axis, one rotation about it.
    Planar,
}

/// A link as described in a file, before validation.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkDesc {
    /// Name.
    pub name: String,
    /// Collision shapes.
    pub collision: Vec<LinkShape>,
    /// Visual shapes.
    pub visual: Vec<LinkShape>,
}

/// A joint as described in a file, before validation.
#[derive(Debug, Clone, PartialEq)]
pub struct JointDesc {
    /// Name.
    pub name: String,
    /// Type.
    pub kind: JointType,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Joint frame in the parent link frame.
    pub origin: Isometry3<f64>,
    /// Axis in the joint frame (normalised by the builder; must be non-zero for moving joints).
    pub axis: [f64; 3],
    /// Limits; `None` means unbounded (the URDF loader requires `<limit>` for revolute
    /// and prismatic joints, as the URDF specification does). Ignored for floating and
    /// planar joints, whose expanded joints are unbounded.
    pub limits: Option<Limits>,
    /// `(followed joint, multiplier, offset)` for mimic joints.
    pub mimic: Option<(String, f64, f64)>,
}

/// A validated kinematic tree (see the module documentation for its layout).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    name: String,
    links: Vec<Link>,
    joints: Vec<Joint>,
    /// Joint index of each configuration entry.
    dof_joints: Vec<usize>,
    /// Effective limits of each configuration entry: the joint's own limits
    /// intersected with those of the mimic joints that follow it.
    dof_bounds: Vec<Option<Limits>>,
    points: Vec<AttachedPoint>,
}

fn finite_pose(element: &str, field: &'static str, iso: &Isometry3<f64>) -> Result<()> {
    let v = iso.translation.vector;
    let q = iso.rotation.coords;
    for x in v.iter().chain(q.iter()) {
        if !x.is_finite() {
            return Err(Error::InvalidValue {
                element: element.to_owned(),
                field,
                value: *x,
                reason: "must be finite",
            });
        }
    }
    Ok(())
}

fn check_geometry(link: &str, shapes: &[LinkShape]) -> Result<()> {
    let positive = |field: &'static str, value: f64| {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(Error::InvalidValue {
                element: link.to_owned(),
                field,
                value,
                reason: "shape sizes must be finite and positive",
            })
        }
    };
    for s in shapes {
        finite_pose(link, "shape origin", &s.link_from_shape)?;
        match &s.geometry {
            Geometry::Box { size } => {
                for &x in size.iter() {
                    positive("box size", x)?;
                }
            }
            Geometry::Cylinder { radius, length } => {
                positive("cylinder radius", *radius)?;
                positive("cylinder length", *length)?;
            }
            Geometry::Capsule { radius, length } => {
                positive("capsule radius", *radius)?;
                if !(length.is_finite() && *length >= 0.0) {
                    return Err(Error::InvalidValue {
                        element: link.to_owned(),
                        field: "capsule length",
                        value: *length,
                        reason: "must be finite and non-negative",
                    });
                }
            }
            Geometry::Sphere { radius } => positive("sphere radius", *radius)?,
            Geometry::Mesh { scale, .. } => {
                for &x in scale.iter() {
                    if !x.is_finite() {
                        return Err(Error::InvalidValue {
                            element: link.to_owned(),
                            field: "mesh scale",
                            value: x,
                            reason: "must be finite",
                        });
                    }
                }
            }
        }
    }
    Ok(())
}

/// Expands floating and planar joints into chains of one-DOF joints.
fn expand(links: &mut Vec<LinkDesc>, joints: Vec<JointDesc>) -> Vec<JointDesc> {
    let mut out = Vec::with_capacity(joints.len());
    for j in joints {
        let chain: Vec<(&str, JointKind, [f64; 3])> = match j.kind {
            JointType::Simple(_) => {
                out.push(j);
                continue;
            }
            JointType::Floating => vec![
                ("tx", JointKind::Prismatic, [1.0, 0.0, 0.0]),
                ("ty", JointKind::Prismatic, [0.0, 1.0, 0.0]),
                ("tz", JointKind::Prismatic, [0.0, 0.0, 1.0]),
                ("rz", JointKind::Continuous, [0.0, 0.0, 1.0]),
                ("ry", JointKind::Continuous, [0.0, 1.0, 0.0]),
                ("rx", JointKind::Continuous, [1.0, 0.0, 0.0]),
            ],
            JointType::Planar => {
                // Two in-plane directions orthogonal to the normal (the axis).
                let n = Vector3::from(j.axis);
                let n = if n.norm() > 0.0 && n.iter().all(|x| x.is_finite()) {
                    n.normalize()
                } else {
                    Vector3::z()
                };
                let helper = if n.x.abs() < 0.9 {
                    Vector3::x()
                } else {
                    Vector3::y()
                };
                let u = (helper - n * n.dot(&helper)).normalize();
                let v = n.cross(&u);
                vec![
                    ("tu", JointKind::Prismatic, [u.x, u.y, u.z]),
                    ("tv", JointKind::Prismatic, [v.x, v.y, v.z]),
                    ("r", JointKind::Continuous, [n.x, n.y, n.z]),
                ]
            }
        };
        let last = chain.len() - 1;
        let mut parent = j.parent.clone();
        for (k, (suffix, kind, axis)) in chain.into_iter().enumerate() {
            let child = if k == last {
                j.child.clone()
            } else {
                let name = format!("{}::{suffix}", j.name);
                links.push(LinkDesc {
                    name: name.clone(),
                    collision: vec![],
                    visual: vec![],
                });
                name
            };
            out.push(JointDesc {
                name: format!("{}_{suffix}", j.name),
                kind: JointType::Simple(kind),
                parent: std::mem::replace(&mut parent, child.clone()),
                child,
                origin: if k == 0 {
                    j.origin
                } else {
                    Isometry3::identity()
                },
                axis,
                limits: None,
                mimic: None,
            });
        }
    }
    out
}

impl Model {
    /// Builds and validates a model from link and joint descriptions.
    pub fn from_parts(
        name: impl Into<String>,
        mut link_descs: Vec<LinkDesc>,
        joint_descs: Vec<JointDesc>,
    ) -> Result<Model> {
        if link_descs.is_empty() {
            return Err(Error::NoLinks);
        }
        // Validate floating/planar joints before expansion replaces them.
        for j in &joint_descs {
            if j.kind == JointType::Planar {
                check_axis(&j.name, j.axis)?;
            }
            if j.kind != JointType::Floating && j.kind != JointType::Planar {
                continue;
            }
            if let Some((src, ..)) = &j.mimic {
                return Err(Error::InvalidMimic {
                    joint: j.name.clone(),
                    source_joint: src.clone(),
                    reason: "floating and planar joints cannot mimic",
                });
            }
        }
        let joint_descs = expand(&mut link_descs, joint_descs);

        if let Some(j) = joint_descs.iter().find(|j| j.name.is_empty()) {
            return Err(Error::InvalidValue {
                element: format!("joint {} -> {}", j.parent, j.child),
                field: "name",
                value: 0.0,
                reason: "names must not be empty",
            });
        }
        let mut link_index: HashMap<&str, usize> = HashMap::new();
        for (i, l) in link_descs.iter().enumerate() {
            if l.name.is_empty() {
                return Err(Error::InvalidValue {
                    element: format!("link #{i}"),
                    field: "name",
                    value: 0.0,
                    reason: "names must not be empty",
                });
            }
            if link_index.insert(l.name.as_str(), i).is_some() {
                return Err(Error::DuplicateName {
                    what: "link",
                    name: l.name.clone(),
                });
            }
            check_geometry(&l.name, &l.collision)?;
            check_geometry(&l.name, &l.visual)?;
        }
        let mut joint_names: HashMap<&str, usize> = HashMap::new();
        // parent joint (description index) of each link
        let mut parent_of: Vec<Option<usize>> = vec![None; link_descs.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); link_descs.len()];
        for (ji, j) in joint_descs.iter().enumerate() {
            if joint_names.insert(j.name.as_str(), ji).is_some() {
                return Err(Error::DuplicateName {
                    what: "joint",
                    name: j.name.clone(),
                });
            }
            let find = |role: &'static str, link: &str| {
                link_index
                    .get(link)
                    .copied()
                    .ok_or_else(|| Error::MissingLink {
                        joint: j.name.clone(),
                        role,
                        link: link.to_owned(),
                    })
            };
            let p = find("parent", &j.parent)?;
            let c = find("child", &j.child)?;
            if let Some(other) = parent_of[c] {
                return Err(Error::MultipleParents {
                    link: j.child.clone(),
                    first: joint_descs[other].name.clone(),
                    second: j.name.clone(),
                });
            }
            parent_of[c] = Some(ji);
            children[p].push(ji);
            finite_pose(&j.name, "origin", &j.origin)?;
        }
        let roots: Vec<usize> = (0..link_descs.len())
            .filter(|&i| parent_of[i].is_none())
            .collect();
        if roots.len() != 1 {
            return Err(Error::RootCount {
                roots: roots.iter().map(|&i| link_descs[i].name.clone()).collect(),
            });
        }
        // Depth-first pre-order from the root, children in file order: parents come
        // before children, and each chain's joints are contiguous (a right arm's DOF
        // before the left arm's). Unreachable links lie on a cycle.
        let mut order = Vec::with_capacity(link_descs.len());
        let mut new_index = vec![usize::MAX; link_descs.len()];
        let mut stack = vec![roots[0]];
        while let Some(l) = stack.pop() {
            if new_index[l] != usize::MAX {
                continue;
            }
            new_index[l] = order.len();
            order.push(l);
            for &ji in children[l].iter().rev() {
                let c = link_index[joint_descs[ji].child.as_str()];
                if new_index[c] == usize::MAX {
                    stack.push(c);
                }
            }
        }
        if order.len() != link_descs.len() {
            let mut links: Vec<String> = (0..link_descs.len())
                .filter(|&i| new_index[i] == usize::MAX)
                .map(|i| link_descs[i].name.clone())
                .collect();
            links.sort();
            return Err(Error::Cycle { links });
        }

        let mut links = Vec::with_capacity(order.len());
        let mut joints: Vec<Joint> = Vec::with_capacity(order.len().saturating_sub(1));
        let mut mimic_names: Vec<Option<(String, f64, f64)>> = Vec::new();
        for (k, &old) in order.iter().enumerate() {
            let d = &link_descs[old];
            links.push(Link {
                name: d.name.clone(),
                parent_joint: (k > 0).then(|| k - 1),
                collision: d.collision.clone(),
                visual: d.visual.clone(),
            });
            let Some(ji) = parent_of[old] else { continue };
            let jd = &joint_descs[ji];
            let JointType::Simple(kind) = jd.kind else {
                unreachable!("floating and planar joints were expanded above")
            };
            let axis = if kind.is_moving() {
                check_axis(&jd.name, jd.axis)?
            } else {
                Vector3::x_axis()
            };
            let limits = check_limits(&jd.name, kind, jd.limits)?;
            joints.push(Joint {
                name: jd.name.clone(),
                kind,
                parent: new_index[link_index[jd.parent.as_str()]],
                child: k,
                parent_from_joint: jd.origin,
                axis,
                limits,
                mimic: None,
                dof: None,
            });
            mimic_names.push(jd.mimic.clone());
        }
        // Mimics: resolve names; the followed joint must be active.
        let index_of: HashMap<String, usize> = joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.name.clone(), i))
            .collect();
        for (i, m) in mimic_names.iter().enumerate() {
            let Some((src, multiplier, offset)) = m else {
                continue;
            };
            let bad = |reason| Error::InvalidMimic {
                joint: joints[i].name.clone(),
                source_joint: src.clone(),
                reason,
            };
            if !joints[i].kind.is_moving() {
                return Err(bad("a fixed joint cannot mimic"));
            }
            let s = *index_of.get(src).ok_or_else(|| bad("no such joint"))?;
            if s == i || !joints[s].kind.is_moving() || mimic_names[s].is_some() {
                return Err(bad("the followed joint must be a moving, non-mimic joint"));
            }
            if !(multiplier.is_finite() && offset.is_finite()) {
                return Err(bad("multiplier and offset must be finite"));
            }
            joints[i].mimic = Some(Mimic {
                source: s,
                multiplier: *multiplier,
                offset: *offset,
            });
        }
        let mut model = Model {
            name: name.into(),
            links,
            joints,
            dof_joints: Vec::new(),
            dof_bounds: Vec::new(),
            points: Vec::new(),
        };
        model.number_dofs()?;
        model.collect_marker_points()?;
        Ok(model)
    }

    /// Assigns configuration indices to the active joints, in joint order, and their
    /// effective limits (own limits ∩ the limits of their mimic followers mapped back
    /// through `(v - offset) / multiplier`).
    fn number_dofs(&mut self) -> Result<()> {
        self.dof_joints.clear();
        for (i, j) in self.joints.iter_mut().enumerate() {
            j.dof = (j.kind.is_moving() && j.mimic.is_none()).then(|| {
                self.dof_joints.push(i);
                self.dof_joints.len() - 1
            });
        }
        self.dof_bounds = self
            .dof_joints
            .iter()
            .map(|&j| self.joints[j].limits)
            .collect();
        for follower in &self.joints {
            let (Some(m), Some(l)) = (follower.mimic, follower.limits) else {
                continue;
            };
            let Some(k) = self.joints[m.source].dof else {
                continue;
            };
            let bad = |reason| Error::InvalidMimic {
                joint: follower.name.clone(),
                source_joint: self.joints[m.source].name.clone(),
                reason,
            };
            if m.multiplier == 0.0 {
                if m.offset < l.lower || m.offset > l.upper {
                    return Err(bad(
                        "a zero multiplier puts the follower outside its limits",
                    ));
                }
                continue;
            }
            let (a, b) = (
                (l.lower - m.offset) / m.multiplier,
                (l.upper - m.offset) / m.multiplier,
            );
            let (lo, hi) = (a.min(b), a.max(b));
            let bound = self.dof_bounds[k].get_or_insert(Limits {
                lower: f64::NEG_INFINITY,
                upper: f64::INFINITY,
                velocity: f64::INFINITY,
                effort: f64::INFINITY,
            });
            bound.lower = bound.lower.max(lo);
            bound.upper = bound.upper.min(hi);
            if !(bound.lower <= bound.upper) {
                return Err(bad(
                    "the follower's limits leave the followed joint no range",
                ));
            }
        }
        Ok(())
    }

    fn collect_marker_points(&mut self) -> Result<()> {
        let mut points = Vec::new();
        for j in &self.joints {
            let link = &self.links[j.child];
            if let Some(name) = link.name.strip_prefix(MARKER_PREFIX) {
                if j.kind == JointKind::Fixed && link.collision.is_empty() {
                    points.push(AttachedPoint {
                        name: name.to_owned(),
                        link: j.parent,
                        offset: j.parent_from_joint.translation.vector,
                    });
                }
            }
        }
        for p in points {
            self.add_point(p.name, p.link, p.offset)?;
        }
        Ok(())
    }

    /// Parses a URDF document.
    pub fn from_urdf_str(urdf: &str) -> Result<Model> {
        let robot = urdf_rs::read_from_string(urdf).map_err(|e| Error::UrdfParse {
            reason: e.to_string(),
        })?;
        Self::from_urdf_robot(&robot)
    }

    /// Reads and parses a URDF file.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Model> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_urdf_str(&text)
    }

    /// Builds a model from an already parsed `urdf-rs` robot.
    pub fn from_urdf_robot(robot: &urdf_rs::Robot) -> Result<Model> {
        let links = robot
            .links
            .iter()
            .map(|l| LinkDesc {
                name: l.name.clone(),
                collision: l
                    .collision
                    .iter()
                    .map(|c| shape_from_urdf(&c.origin, &c.geometry))
                    .collect(),
                visual: l
                    .visual
                    .iter()
                    .map(|v| shape_from_urdf(&v.origin, &v.geometry))
                    .collect(),
            })
            .collect();
        let joints = robot
            .joints
            .iter()
            .map(joint_from_urdf)
            .collect::<Result<Vec<_>>>()?;
        Model::from_parts(robot.name.clone(), links, joints)
    }

    /// Model name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Links in topological order (root first).
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// Joints; joint `j` moves link `j + 1`.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Number of degrees of freedom (length of the configuration vector).
    pub fn dof(&self) -> usize {
        self.dof_joints.len()
    }

    /// Joint index of configuration entry `k`.
    pub fn dof_joint(&self, k: usize) -> Option<&Joint> {
        self.dof_joints.get(k).map(|&j| &self.joints[j])
    }

    /// Names of the configuration entries, in order.
    pub fn dof_names(&self) -> Vec<&str> {
        self.dof_joints
            .iter()
            .map(|&j| self.joints[j].name.as_str())
            .collect()
    }

    /// Configuration index of the active joint `name`.
    pub fn dof_index(&self, name: &str) -> Result<usize> {
        let j = self.joint_index(name)?;
        self.joints[j].dof.ok_or_else(|| Error::NotActive {
            joint: name.to_owned(),
            reason: if self.joints[j].mimic.is_some() {
                "mimic joint"
            } else {
                "fixed joint"
            },
        })
    }

    /// Index of the link `name`.
    pub fn link_index(&self, name: &str) -> Result<usize> {
        self.links
            .iter()
            .position(|l| l.name == name)
            .ok_or_else(|| Error::UnknownLink {
                name: name.to_owned(),
            })
    }

    /// Index of the joint `name`.
    pub fn joint_index(&self, name: &str) -> Result<usize> {
        self.joints
            .iter()
            .position(|j| j.name == name)
            .ok_or_else(|| Error::UnknownJoint {
                name: name.to_owned(),
            })
    }

    /// Attached points (markers from `marker_*` links, and those added with
    /// [`Model::add_point`]).
    pub fn points(&self) -> &[AttachedPoint] {
        &self.points
    }

    /// Index of the attached point `name`.
    pub fn point_index(&self, name: &str) -> Result<usize> {
        self.points
            .iter()
            .position(|p| p.name == name)
            .ok_or_else(|| Error::UnknownPoint {
                name: name.to_owned(),
            })
    }

    /// Attaches a named point at `offset` (link frame, m) to link `link`; returns its index.
    pub fn add_point(
        &mut self,
        name: impl Into<String>,
        link: usize,
        offset: Vector3<f64>,
    ) -> Result<usize> {
        let name = name.into();
        if link >= self.links.len() {
            return Err(Error::UnknownLink {
                name: format!("#{link}"),
            });
        }
        if let Some(x) = offset.iter().find(|x| !x.is_finite()) {
            return Err(Error::InvalidValue {
                element: name,
                field: "point offset",
                value: *x,
                reason: "must be finite",
            });
        }
        if self.points.iter().any(|p| p.name == name) {
            return Err(Error::DuplicateName {
                what: "point",
                name,
            });
        }
        self.points.push(AttachedPoint { name, link, offset });
        Ok(self.points.len() - 1)
    }

    /// Checks a configuration's length and finiteness (not its limits).
    pub fn check_configuration(&self, q: &[f64]) -> Result<()> {
        if q.len() != self.dof() {
            return Err(Error::JointVectorLength {
                expected: self.dof(),
                got: q.len(),
            });
        }
        if let Some(k) = q.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFiniteJoint {
                joint: self.joints[self.dof_joints[k]].name.clone(),
                value: q[k],
            });
        }
        Ok(())
    }

    /// Checks a configuration strictly: length, finiteness and every joint within its
    /// limits (mimic joints included).
    pub fn check_limits(&self, q: &[f64]) -> Result<()> {
        self.check_configuration(q)?;
        for j in &self.joints {
            let (Some(l), Some(v)) = (j.limits, self.joint_value(j, q)) else {
                continue;
            };
            if v < l.lower || v > l.upper {
                return Err(Error::JointOutOfLimit {
                    joint: j.name.clone(),
                    value: v,
                    lower: l.lower,
                    upper: l.upper,
                });
            }
        }
        Ok(())
    }

    /// Clamps every active joint into its effective limits ([`Model::dof_limits`]), in place.
    pub fn clamp(&self, q: &mut [f64]) {
        for (v, l) in q.iter_mut().zip(&self.dof_bounds) {
            if let Some(l) = l {
                *v = v.clamp(l.lower, l.upper);
            }
        }
    }

    /// Effective position limits of configuration entry `k` (`None` when unbounded):
    /// the joint's own limits intersected with those of the mimic joints following it,
    /// so that a configuration within them keeps every joint within its limits.
    pub fn dof_limits(&self, k: usize) -> Option<Limits> {
        self.dof_bounds.get(k).copied().flatten()
    }

    /// A configuration drawn uniformly within the limits; unbounded revolute joints
    /// draw from `[-π, π]`, unbounded prismatic ones from `[-1, 1]` m.
    pub fn random_configuration<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> Vec<f64> {
        use rand::RngExt;
        (0..self.dof())
            .map(|k| {
                let j = &self.joints[self.dof_joints[k]];
                let (lo, hi) = match (self.dof_limits(k), j.kind) {
                    (Some(l), _) if l.lower.is_finite() && l.upper.is_finite() => {
                        (l.lower, l.upper)
                    }
                    (Some(l), JointKind::Prismatic) => (l.lower.max(-1.0), l.upper.min(1.0)),
                    (Some(l), _) => (
                        l.lower.max(-std::f64::consts::PI),
                        l.upper.min(std::f64::consts::PI),
                    ),
                    (None, JointKind::Prismatic) => (-1.0, 1.0),
                    (None, _) => (-std::f64::consts::PI, std::f64::consts::PI),
                };
                if hi > lo {
                    rng.random_range(lo..=hi)
                } else {
                    lo
                }
            })
            .collect()
    }

    /// The zero configuration clamped into the limits (the neutral pose where 0 is allowed).
    pub fn neutral_configuration(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.dof()];
        self.clamp(&mut q);
        q
    }

    /// Value of joint `j` for configuration `q` (`None` for fixed joints). `q` must be
    /// valid for this model.
    pub(crate) fn joint_value(&self, j: &Joint, q: &[f64]) -> Option<f64> {
        match (j.dof, j.mimic) {
            (Some(k), _) => Some(q[k]),
            (None, Some(m)) => self.joints[m.source]
                .dof
                .map(|k| m.multiplier * q[k] + m.offset),
            (None, None) => None,
        }
    }

    /// A reduced model in which the named active joints are locked at the given values
    /// (as pinocchio's reduced models): they become fixed joints, and mimic joints that
    /// follow them are locked too. Values must lie within the joints' limits.
    pub fn with_locked_joints(&self, locks: &[(&str, f64)]) -> Result<Model> {
        let mut values = vec![None; self.joints.len()];
        for &(name, value) in locks {
            let j = self.joint_index(name)?;
            let joint = &self.joints[j];
            if joint.dof.is_none() {
                return Err(Error::NotActive {
                    joint: name.to_owned(),
                    reason: if joint.mimic.is_some() {
                        "mimic joints follow their source; lock the source"
                    } else {
                        "fixed joint"
                    },
                });
            }
            if !value.is_finite() {
                return Err(Error::NonFiniteJoint {
                    joint: name.to_owned(),
                    value,
                });
            }
            if let Some(l) = joint.dof.and_then(|k| self.dof_limits(k)) {
                if value < l.lower || value > l.upper {
                    return Err(Error::JointOutOfLimit {
                        joint: name.to_owned(),
                        value,
                        lower: l.lower,
                        upper: l.upper,
                    });
                }
            }
            if values[j].is_some() {
                return Err(Error::DuplicateName {
                    what: "locked joint",
                    name: name.to_owned(),
                });
            }
            values[j] = Some(value);
        }
        let mut reduced = self.clone();
        for j in 0..reduced.joints.len() {
            let value = match reduced.joints[j].mimic {
                Some(m) => values[m.source].map(|v| m.multiplier * v + m.offset),
                None => values[j],
            };
            if let Some(v) = value {
                let joint = &mut reduced.joints[j];
                joint.parent_from_joint *= joint_motion(joint.kind, &joint.axis, v);
                joint.kind = JointKind::Fixed;
                joint.mimic = None;
                joint.limits = None;
            }
        }
        reduced.number_dofs()?;
        Ok(reduced)
    }

    /// Pose of link `k`'s frame in its parent's frame for joint value `v`
    /// (`v` ignored for fixed joints).
    #[inline]
    pub fn parent_from_child(&self, joint: &Joint, value: f64) -> Isometry3<f64> {
        joint.parent_from_joint * joint_motion(joint.kind, &joint.axis, value)
    }

    /// Attached point position in its link frame, as a point.
    pub fn point_offset(&self, point: usize) -> Option<Point3<f64>> {
        self.points.get(point).map(|p| Point3::from(p.offset))
    }
}

/// The motion of a joint by `value` (rad or m) in its joint frame.
#[inline]
pub fn joint_motion(kind: JointKind, axis: &Unit<Vector3<f64>>, value: f64) -> Isometry3<f64> {
    match kind {
        JointKind::Revolute | JointKind::Continuous => Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(axis, value),
        ),
        JointKind::Prismatic => {
            Isometry3::translation(axis.x * value, axis.y * value, axis.z * value)
        }
        JointKind::Fixed => Isometry3::identity(),
    }
}

fn check_axis(joint: &str, axis: [f64; 3]) -> Result<Unit<Vector3<f64>>> {
    let v = Vector3::from(axis);
    let n = v.norm();
    if !(n.is_finite() && n > 1e-12) {
        return Err(Error::InvalidAxis {
            joint: joint.to_owned(),
            axis,
        });
    }
    Ok(Unit::new_unchecked(v / n))
}

fn check_limits(joint: &str, kind: JointKind, limits: Option<Limits>) -> Result<Option<Limits>> {
    let invalid = |field, value, reason| Error::InvalidValue {
        element: joint.to_owned(),
        field,
        value,
        reason,
    };
    match kind {
        JointKind::Fixed | JointKind::Continuous => Ok(None),
        JointKind::Revolute | JointKind::Prismatic => {
            let Some(l) = limits else {
                return Ok(None);
            };
            if l.lower.is_nan() || l.upper.is_nan() {
                return Err(invalid("limit", f64::NAN, "limits must not be NaN"));
            }
            // URDF >= 1.2 writes omitted limits as ±inf: unbounded.
            if l.lower == f64::NEG_INFINITY && l.upper == f64::INFINITY {
                return Ok(None);
            }
            if !(l.lower.is_finite() && l.upper.is_finite()) {
                return Err(invalid(
                    "limit",
                    if l.lower.is_finite() {
                        l.upper
                    } else {
                        l.lower
                    },
                    "give both limits or neither",
                ));
            }
            if l.lower >= l.upper {
                return Err(invalid(
                    "limit upper",
                    l.upper,
                    "revolute and prismatic joints need <limit> with lower < upper",
                ));
            }
            if !(l.upper - l.lower).is_finite() {
                return Err(invalid(
                    "limit upper",
                    l.upper,
                    "the range upper - lower overflows",
                ));
            }
            Ok(Some(l))
        }
    }
}

fn pose_from_urdf(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [roll, pitch, yaw] = p.rpy.0;
    // URDF rpy: fixed-axis roll about x, then pitch about y, then yaw about z,
    // R = Rz(yaw) Ry(pitch) Rx(roll) — nalgebra's from_euler_angles convention.
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

fn shape_from_urdf(origin: &urdf_rs::Pose, g: &urdf_rs::Geometry) -> LinkShape {
    let geometry = match g {
        urdf_rs::Geometry::Box { size } => Geometry::Box {
            size: Vector3::from(size.0),
        },
        urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere { radius: *radius },
        urdf_rs::Geometry::Mesh { filename, scale } => Geometry::Mesh {
            filename: filename.clone(),
            scale: scale
                .map(|s| Vector3::from(s.0))
                .unwrap_or(Vector3::new(1.0, 1.0, 1.0)),
        },
    };
    LinkShape {
        link_from_shape: pose_from_urdf(origin),
        geometry,
    }
}

fn joint_from_urdf(j: &urdf_rs::Joint) -> Result<JointDesc> {
    use urdf_rs::JointType as U;
    let kind = match j.joint_type {
        U::Revolute => JointType::Simple(JointKind::Revolute),
        U::Continuous => JointType::Simple(JointKind::Continuous),
        U::Prismatic => JointType::Simple(JointKind::Prismatic),
        U::Fixed => JointType::Simple(JointKind::Fixed),
        U::Floating => JointType::Floating,
        U::Planar => JointType::Planar,
        U::Spherical => {
            return Err(Error::UnsupportedJoint {
                joint: j.name.clone(),
                kind: "spherical (not part of the URDF specification; use three revolute joints)"
                    .into(),
            })
        }
    };
    let l = &j.limit;
    // urdf-rs gives all-zero limits when <limit> is absent (URDF < 1.2).
    let absent = l.lower == 0.0 && l.upper == 0.0 && l.velocity == 0.0 && l.effort == 0.0;
    let limits = match kind {
        JointType::Simple(JointKind::Revolute | JointKind::Prismatic) if absent => {
            return Err(Error::InvalidValue {
                element: j.name.clone(),
                field: "limit",
                value: 0.0,
                reason: "revolute and prismatic joints need a <limit> element",
            })
        }
        JointType::Simple(JointKind::Revolute | JointKind::Prismatic) => Some(Limits {
            lower: l.lower,
            upper: l.upper,
            velocity: if l.velocity > 0.0 {
                l.velocity
            } else {
                f64::INFINITY
            },
            effort: if l.effort > 0.0 {
                l.effort
            } else {
                f64::INFINITY
            },
        }),
        _ => None,
    };
    Ok(JointDesc {
        name: j.name.clone(),
        kind,
        parent: j.parent.link.clone(),
        child: j.child.link.clone(),
        origin: pose_from_urdf(&j.origin),
        axis: j.axis.xyz.0,
        limits,
        mimic: j.mimic.as_ref().map(|m| {
            (
                m.joint.clone(),
                m.multiplier.unwrap_or(1.0),
                m.offset.unwrap_or(0.0),
            )
        }),
    })
}
