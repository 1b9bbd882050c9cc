//! Forward kinematics and geometric Jacobians.
//!
//! [`State`] is a caller-owned buffer of link poses and joint frames: filling it with
//! [`Model::forward`] allocates nothing, so trackers and IK can call it per particle or
//! per iteration.
//!
//! Jacobian layout: a `6 × dof` matrix whose first three rows map joint velocities to
//! the linear velocity of the chosen point and whose last three rows map them to the
//! angular velocity of its link, `[v; ω] = J q̇` (Siciliano et al., *Robotics*, eq. 3.30):
//! for a revolute joint with world axis `z` through `o`, column `[z × (p - o); z]`; for a
//! prismatic one `[z; 0]`. [`Frame::World`] expresses both in world axes,
//! [`Frame::Local`] in the link's axes.

use crate::error::{Error, Result};
use crate::model::{Joint, JointKind, Model};
use nalgebra::{Isometry3, Matrix6xX, Point3, Vector3};
use rayon::prelude::*;

/// Frame in which Jacobian rows are expressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    /// World axes (velocities of the point, world-aligned).
    World,
    /// The link's own axes.
    Local,
}

/// Link poses and joint frames of one configuration (see [`Model::forward`]).
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// `world_from_link` for every link.
    poses: Vec<Isometry3<f64>>,
    /// `world_from_joint` (before the joint's own motion) for every joint.
    joint_frames: Vec<Isometry3<f64>>,
    /// Configuration the state was computed for.
    q: Vec<f64>,
    /// `world_from_root`.
    base: Isometry3<f64>,
}

impl State {
    /// `world_from_link` of link `link`.
    pub fn link_pose(&self, link: usize) -> Option<&Isometry3<f64>> {
        self.poses.get(link)
    }

    /// All link poses, in the model's link order.
    pub fn link_poses(&self) -> &[Isometry3<f64>] {
        &self.poses
    }

    /// `world_from_joint` of joint `joint` (its frame before its own motion).
    pub fn joint_frame(&self, joint: usize) -> Option<&Isometry3<f64>> {
        self.joint_frames.get(joint)
    }

    /// The configuration this state holds.
    pub fn configuration(&self) -> &[f64] {
        &self.q
    }

    /// World position of a point given in link `link`'s frame.
    pub fn point_on_link(&self, link: usize, local: &Vector3<f64>) -> Option<Point3<f64>> {
        self.poses.get(link).map(|p| p * Point3::from(*local))
    }
}

impl Model {
    /// A state buffer sized for this model (holding the neutral configuration's poses).
    pub fn new_state(&self) -> State {
        let mut s = State {
            poses: vec![Isometry3::identity(); self.links().len()],
            joint_frames: vec![Isometry3::identity(); self.joints().len()],
            q: vec![0.0; self.dof()],
            base: Isometry3::identity(),
        };
        let q = self.neutral_configuration();
        self.forward(&q, &mut s)
            .expect("the neutral configuration is valid and the buffer fits");
        s
    }

    /// Forward kinematics: fills `state` with every link pose for configuration `q`,
    /// with the root link at the world origin. Allocates nothing.
    pub fn forward(&self, q: &[f64], state: &mut State) -> Result<()> {
        self.forward_from(&Isometry3::identity(), q, state)
    }

    /// Forward kinematics with the root link at `world_from_root`.
    pub fn forward_from(
        &self,
        world_from_root: &Isometry3<f64>,
        q: &[f64],
        state: &mut State,
    ) -> Result<()> {
        self.check_configuration(q)?;
        self.check_state(state)?;
        state.base = *world_from_root;
        state.poses[0] = *world_from_root;
        for (j, joint) in self.joints().iter().enumerate() {
            let frame = state.poses[joint.parent] * joint.parent_from_joint;
            state.joint_frames[j] = frame;
            state.poses[joint.child] = self.moved(joint, frame, q);
        }
        state.q.copy_from_slice(q);
        Ok(())
    }

    /// `world_from_child` from the joint's world frame: the one place FK composes a
    /// joint's motion, so every FK entry point gives bit-identical poses.
    #[inline]
    fn moved(&self, joint: &Joint, world_from_joint: Isometry3<f64>, q: &[f64]) -> Isometry3<f64> {
        match self.joint_value(joint, q) {
            Some(v) => world_from_joint * crate::model::joint_motion(joint.kind, &joint.axis, v),
            None => world_from_joint,
        }
    }

    /// Link poses for configuration `q` written into `out` (one per link).
    pub fn link_poses_into(&self, q: &[f64], out: &mut [Isometry3<f64>]) -> Result<()> {
        self.check_configuration(q)?;
        if out.len() != self.links().len() {
            return Err(Error::BufferSize {
                what: "link pose buffer",
                expected: self.links().len(),
                got: out.len(),
            });
        }
        out[0] = Isometry3::identity();
        for joint in self.joints() {
            let frame = out[joint.parent] * joint.parent_from_joint;
            out[joint.child] = self.moved(joint, frame, q);
        }
        Ok(())
    }

    /// Forward kinematics of many configurations in parallel (rayon); `qs` holds the
    /// configurations back to back (`len = count × dof`). Returns one pose vector per
    /// configuration. Results do not depend on the thread count.
    pub fn batch_link_poses(&self, qs: &[f64]) -> Result<Vec<Vec<Isometry3<f64>>>> {
        let d = self.dof();
        if d == 0 || !qs.len().is_multiple_of(d) {
            return Err(Error::BufferSize {
                what: "batch of configurations (a multiple of dof)",
                expected: d,
                got: qs.len(),
            });
        }
        qs.par_chunks_exact(d)
            .map(|q| {
                let mut out = vec![Isometry3::identity(); self.links().len()];
                self.link_poses_into(q, &mut out).map(|()| out)
            })
            .collect()
    }

    /// Checks that `state` was made for this model.
    fn check_state(&self, state: &State) -> Result<()> {
        if state.poses.len() != self.links().len()
            || state.joint_frames.len() != self.joints().len()
        {
            return Err(Error::BufferSize {
                what: "kinematic state (made for another model)",
                expected: self.links().len(),
                got: state.poses.len(),
            });
        }
        Ok(())
    }

    /// World position of attached point `point` (see [`Model::points`]).
    pub fn point_position(&self, state: &State, point: usize) -> Result<Point3<f64>> {
        self.check_state(state)?;
        let p = self
            .points()
            .get(point)
            .ok_or_else(|| Error::UnknownPoint {
                name: format!("#{point}"),
            })?;
        Ok(state.poses[p.link] * Point3::from(p.offset))
    }

    /// Geometric Jacobian (6 × dof) of the point `local` (link frame) on link `link`,
    /// written into `out`. Rows: linear velocity of the point, then angular velocity of
    /// the link, in `frame`. Mimic joints add `multiplier ×` their column to the
    /// followed joint's. Allocates nothing.
    pub fn jacobian_into(
        &self,
        state: &State,
        link: usize,
        local: &Vector3<f64>,
        frame: Frame,
        out: &mut Matrix6xX<f64>,
    ) -> Result<()> {
        self.check_state(state)?;
        if link >= self.links().len() {
            return Err(Error::UnknownLink {
                name: format!("#{link}"),
            });
        }
        if out.ncols() != self.dof() {
            return Err(Error::BufferSize {
                what: "Jacobian columns",
                expected: self.dof(),
                got: out.ncols(),
            });
        }
        out.fill(0.0);
        let p = state.poses[link] * Point3::from(*local);
        // Walk from the link up to the root through parent joints.
        let mut l = link;
        while let Some(j) = self.links()[l].parent_joint {
            let joint: &Joint = &self.joints()[j];
            let (col, gain) = match (joint.dof, joint.mimic) {
                (Some(k), _) => (Some(k), 1.0),
                (None, Some(m)) => (self.joints()[m.source].dof, m.multiplier),
                (None, None) => (None, 0.0),
            };
            if let Some(k) = col {
                let f = &state.joint_frames[j];
                let z = f.rotation * joint.axis.into_inner();
                let (lin, ang) = match joint.kind {
                    JointKind::Revolute | JointKind::Continuous => {
                        let o = Point3::from(f.translation.vector);
                        (z.cross(&(p - o)), z)
                    }
                    JointKind::Prismatic => (z, Vector3::zeros()),
                    JointKind::Fixed => (Vector3::zeros(), Vector3::zeros()),
                };
                for r in 0..3 {
                    out[(r, k)] += gain * lin[r];
                    out[(r + 3, k)] += gain * ang[r];
                }
            }
            l = joint.parent;
        }
        if frame == Frame::Local {
            let rt = state.poses[link].rotation.inverse().to_rotation_matrix();
            for k in 0..out.ncols() {
                let lin = rt * Vector3::new(out[(0, k)], out[(1, k)], out[(2, k)]);
                let ang = rt * Vector3::new(out[(3, k)], out[(4, k)], out[(5, k)]);
                for r in 0..3 {
                    out[(r, k)] = lin[r];
                    out[(r + 3, k)] = ang[r];
                }
            }
        }
        Ok(())
    }

    /// Jacobian of attached point `point` (see [`Model::jacobian_into`]).
    pub fn point_jacobian_into(
        &self,
        state: &State,
        point: usize,
        frame: Frame,
        out: &mut Matrix6xX<f64>,
    ) -> Result<()> {
        let p = self
            .points()
            .get(point)
            .ok_or_else(|| Error::UnknownPoint {
                name: format!("#{point}"),
            })?;
        let (link, offset) = (p.link, p.offset);
        self.jacobian_into(state, link, &offset, frame, out)
    }

    /// A zeroed Jacobian buffer of the right size.
    pub fn new_jacobian(&self) -> Matrix6xX<f64> {
        Matrix6xX::zeros(self.dof())
    }
}
