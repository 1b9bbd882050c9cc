//! Load the shipped 7-DOF human arm, compute forward kinematics, and follow a
//! throwing-like hand path with warm-started IK.
//!
//! `cargo run -p robot-model --example arm_ik [-- path/to/arm.urdf]`

use nalgebra::{Point3, Vector3};
use robot_model::{Frame, IkParams, IkSolver, IkTarget, Model};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        format!(
            "{}/../../datasets/models/humanoid_arm_7dof.urdf",
            env!("CARGO_MANIFEST_DIR")
        )
    });
    let arm = Model::from_urdf_file(&path)?;
    println!("{}: {} DOF {:?}", arm.name(), arm.dof(), arm.dof_names());

    // Forward kinematics of the neutral pose (arm hanging) and of a raised arm.
    let mut state = arm.new_state();
    let palm = arm.point_index("palm")?;
    for (label, q) in [
        ("neutral", arm.neutral_configuration()),
        ("raised", vec![1.2, 0.3, 0.0, 1.0, 0.0, 0.2, 0.0]),
    ] {
        arm.check_limits(&q)?;
        arm.forward(&q, &mut state)?;
        let p = arm.point_position(&state, palm)?;
        println!("{label:>8}: palm at ({:.3}, {:.3}, {:.3}) m", p.x, p.y, p.z);
    }
    let mut jac = arm.new_jacobian();
    arm.point_jacobian_into(&state, palm, Frame::World, &mut jac)?;
    println!("palm Jacobian (rows: v_x v_y v_z w_x w_y w_z):{jac:.3}");

    // Follow an over-arm arc of the palm: 60 targets, each IK warm-started from the last.
    let (link, offset) = (arm.points()[palm].link, arm.points()[palm].offset);
    let shoulder = arm.point_position(&state, arm.point_index("shoulder")?)?;
    let mut solver = IkSolver::new(&arm, IkParams::default())?;
    let mut q = vec![1.2, 0.3, 0.0, 1.0, 0.0, 0.2, 0.0];
    let (mut iterations, mut worst) = (0, 0.0f64);
    for k in 0..60 {
        let a = -0.6 + 1.6 * k as f64 / 59.0; // angle of the arc in the sagittal plane
        let goal = shoulder + Vector3::new(0.45 * a.cos(), -0.05, 0.45 * a.sin());
        let target = IkTarget::position(link, offset, Point3::from(goal.coords));
        let sol = solver.solve(&arm, &target, &q)?;
        if !sol.converged {
            println!(
                "step {k}: not converged (error {:.2} mm)",
                1e3 * sol.position_error
            );
        }
        iterations += sol.iterations;
        worst = worst.max(sol.position_error);
        q = sol.q;
    }
    println!(
        "followed 60 targets: {:.1} iterations per solve, worst error {:.3} mm",
        iterations as f64 / 60.0,
        1e3 * worst
    );
    Ok(())
}
