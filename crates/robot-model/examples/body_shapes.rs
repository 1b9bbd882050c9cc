//! The 14-DOF upper-body tracker model (paper 04): lock the wrists of the shipped
//! upper body, pose it, find the body surface nearest to a few 3-D points (as depth
//! ICP does), and sample surface points with normals (as edge and depth cues do).
//!
//! `cargo run -p robot-model --example body_shapes`

use nalgebra::Point3;
use oac_core::rng_from_seed;
use robot_model::{BodyShapes, Model};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = format!(
        "{}/../../datasets/models/human_upper_body.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    let full = Model::from_urdf_file(path)?;
    let wrists: Vec<(&str, f64)> = full
        .dof_names()
        .into_iter()
        .filter(|n| n.contains("wrist"))
        .map(|n| (n, 0.0))
        .collect();
    let body = full.with_locked_joints(&wrists)?;
    println!("{} DOF after locking {:?}", body.dof(), wrists);

    // Standing (pelvis 0.9275 m up), right arm raised forward.
    let mut q = body.neutral_configuration();
    q[body.dof_index("base_tz")?] = 0.9275;
    q[body.dof_index("r_shoulder_flex")?] = 1.3;
    q[body.dof_index("r_elbow_flex")?] = 0.6;
    let mut state = body.new_state();
    body.forward(&q, &mut state)?;

    let shapes = BodyShapes::new(&body)?;
    let mut poses = shapes.new_poses();
    shapes.place(&state, &mut poses)?;
    println!(
        "{} shapes on {} links, surface {:.2} m²",
        shapes.shape_count(),
        shapes.link_count(),
        shapes.total_area()
    );
    for p in [
        Point3::new(0.5, -0.2, 1.45),
        Point3::new(0.3, 0.0, 1.2),
        Point3::new(0.0, 0.0, 1.65),
    ] {
        if let Some(s) = shapes.closest_point(&poses, &p) {
            println!(
                "({:.2}, {:.2}, {:.2}) → {:<14} at {:.3} m, normal ({:.2}, {:.2}, {:.2})",
                p.x,
                p.y,
                p.z,
                body.links()[s.link].name,
                s.distance,
                s.normal.x,
                s.normal.y,
                s.normal.z
            );
        }
    }
    let mut rng = rng_from_seed(1);
    let samples = shapes.sample_surface(&state, 2000, &mut rng)?;
    let on_hand = samples
        .iter()
        .filter(|s| body.links()[s.link].name.contains("hand"))
        .count();
    println!(
        "sampled {} surface points, {on_hand} on the hands",
        samples.len()
    );
    Ok(())
}
