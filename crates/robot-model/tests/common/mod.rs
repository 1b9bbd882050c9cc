//! Helpers shared by the integration tests.

#![allow(clippy::unwrap_used, dead_code)] // tests may unwrap; not every test uses every helper

use nalgebra::{Matrix6xX, Point3, Vector3};
use oac_core::rng_from_seed;
use robot_model::{Frame, Model};

/// Loads a model shipped in `datasets/models/`.
pub fn load(file: &str) -> Model {
    let path = format!(
        "{}/../../datasets/models/{file}",
        env!("CARGO_MANIFEST_DIR")
    );
    Model::from_urdf_file(path).unwrap()
}

/// Central finite differences of a point's position and of its link's orientation.
fn finite_difference_jacobian(
    m: &Model,
    link: usize,
    local: &Vector3<f64>,
    q: &[f64],
) -> Matrix6xX<f64> {
    let h = 1e-6;
    let mut out = Matrix6xX::zeros(m.dof());
    let mut s = m.new_state();
    for k in 0..m.dof() {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[k] += h;
        qm[k] -= h;
        m.forward(&qp, &mut s).unwrap();
        let pp = s.link_pose(link).unwrap() * Point3::from(*local);
        let rp = s.link_pose(link).unwrap().rotation;
        m.forward(&qm, &mut s).unwrap();
        let pm = s.link_pose(link).unwrap() * Point3::from(*local);
        let rm = s.link_pose(link).unwrap().rotation;
        let v = (pp - pm) / (2.0 * h);
        let w = (rp * rm.inverse()).scaled_axis() / (2.0 * h);
        for r in 0..3 {
            out[(r, k)] = v[r];
            out[(r + 3, k)] = w[r];
        }
    }
    out
}

/// Checks every link's Jacobian (world and local) at random configurations.
pub fn check_jacobians(m: &Model, seed: u64, configurations: usize) {
    let mut rng = rng_from_seed(seed);
    let mut s = m.new_state();
    let mut j = m.new_jacobian();
    let local = Vector3::new(0.03, -0.02, 0.05);
    for _ in 0..configurations {
        let q = m.random_configuration(&mut rng);
        m.forward(&q, &mut s).unwrap();
        for link in 0..m.links().len() {
            let fd = finite_difference_jacobian(m, link, &local, &q);
            m.jacobian_into(&s, link, &local, Frame::World, &mut j)
                .unwrap();
            let err = (&j - &fd).amax();
            assert!(
                err < 1e-6,
                "{}: world Jacobian off by {err}\n{j}\n{fd}",
                m.links()[link].name
            );
            m.jacobian_into(&s, link, &local, Frame::Local, &mut j)
                .unwrap();
            let r = s.link_pose(link).unwrap().rotation.to_rotation_matrix();
            let mut world = j.clone();
            for k in 0..m.dof() {
                let lin = r * Vector3::new(j[(0, k)], j[(1, k)], j[(2, k)]);
                let ang = r * Vector3::new(j[(3, k)], j[(4, k)], j[(5, k)]);
                for a in 0..3 {
                    world[(a, k)] = lin[a];
                    world[(a + 3, k)] = ang[a];
                }
            }
            assert!(
                (&world - &fd).amax() < 1e-6,
                "local Jacobian of {}",
                m.links()[link].name
            );
        }
    }
}
