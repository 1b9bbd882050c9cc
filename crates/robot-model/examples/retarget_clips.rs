//! Retargets the recorded clips of `datasets/motions/` onto the body models and prints
//! the landmark residuals (the figures quoted in `docs/models.md`).
//!
//! `cargo run -p robot-model --example retarget_clips`

use oac_core::MotionClip;
use robot_model::{BaseMode, Model, RetargetParams, Retargeter};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../datasets");
    let cases = [
        ("human_upper_body", ["punch", "dance_a", "walk", "kick"]),
        ("human_full_body", ["walk", "kick", "punch", "dance_a"]),
    ];
    for (model_name, clips) in cases {
        let model = Model::from_urdf_file(format!("{root}/models/{model_name}.urdf"))?;
        for (mode, label) in [
            (BaseMode::Solve, "solve"),
            (BaseMode::FromRoot, "from root"),
        ] {
            let params = RetargetParams {
                base: mode,
                ..RetargetParams::default()
            };
            let r = Retargeter::new(&model, params)?;
            println!(
                "{model_name} (base: {label}; root scale {:.4})",
                r.root_scale()
            );
            for c in clips {
                let clip = MotionClip::from_file(format!("{root}/motions/humanoid3d_{c}.txt"))?;
                let out = r.retarget(&clip)?;
                let worst_frame = out.frame_rms().into_iter().fold(0.0, f64::max);
                println!(
                    "  {c:8} {:3} frames: RMS {:.2} cm, worst frame RMS {:.2} cm, max {:.2} cm",
                    clip.len(),
                    100.0 * out.rms(),
                    100.0 * worst_frame,
                    100.0 * out.max_residual()
                );
                let per: Vec<String> = out
                    .landmarks
                    .iter()
                    .zip(out.landmark_rms())
                    .map(|(l, v)| format!("{} {:.1}", l.name(), 100.0 * v))
                    .collect();
                println!("           per landmark (cm): {}", per.join(", "));
            }
        }
    }
    Ok(())
}
