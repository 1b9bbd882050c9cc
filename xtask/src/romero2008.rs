//! `cargo xtask eval romero2008`: Romero et al. 2008 (paper 06), DTW vs. affine ICP for
//! stereo hand-contour matching on the four sequences of Fig. 6: fingertip error
//! distributions (Figs. 7–10), match rates, time per frame, and 3-D reconstructions
//! (Figs. 11–13). The protocol lives in `contour_dtw::eval`; this module only builds the
//! report. The paper gives its results as density plots without numbers, so no metric
//! has a paper value.

use crate::figure::{Figure, Series, Style};
use crate::registry::EvalContext;
use crate::report::{Better, Metric, Report, Table};
use anyhow::Result;
use contour_dtw::eval::{run, EvalConfig, MethodResult, SequenceResult};
use std::collections::BTreeMap;

fn metric(value: f64, unit: &str, better: Better, tol: f64) -> Metric {
    Metric {
        value,
        paper: None,
        unit: unit.into(),
        better,
        tol,
        check: true,
    }
}

fn timing(value: f64, unit: &str) -> Metric {
    Metric {
        value,
        paper: None,
        unit: unit.into(),
        better: Better::Lower,
        tol: 0.0,
        check: false,
    }
}

/// The error density of one method as a line: a histogram of `bin_mm` bins normalised
/// to unit area (1/mm).
fn density(label: &str, errors_m: &[f64], bin_mm: f64, max_mm: f64) -> Series {
    let bins = (max_mm / bin_mm).ceil().max(1.0) as usize;
    let mut counts = vec![0usize; bins];
    for &e in errors_m {
        let k = ((e * 1000.0) / bin_mm) as usize;
        counts[k.min(bins - 1)] += 1;
    }
    let total = errors_m.len().max(1) as f64;
    Series {
        label: label.into(),
        points: counts
            .iter()
            .enumerate()
            .map(|(k, &c)| ((k as f64 + 0.5) * bin_mm, c as f64 / (total * bin_mm)))
            .collect(),
        style: Style::Line,
    }
}

fn summary_cells(m: &MethodResult) -> Vec<String> {
    let (mean, median, p90) = m
        .fingertip_summary()
        .map_or((f64::NAN, f64::NAN, f64::NAN), |(a, b, c)| {
            (a * 1000.0, b * 1000.0, c * 1000.0)
        });
    vec![
        format!("{mean:.1}"),
        format!("{median:.1}"),
        format!("{p90:.1}"),
        format!("{:.1}", 100.0 * m.match_rate()),
        format!("{}", m.fingertips_missed),
        format!("{:.3}", 1000.0 * m.time_per_frame_s()),
    ]
}

fn sequence_figures(s: &SequenceResult, figures: &mut Vec<Figure>) {
    let name = s.kind.name();
    let max_mm = s
        .dtw
        .fingertip_errors_m
        .iter()
        .chain(&s.icp.fingertip_errors_m)
        .fold(0.0f64, |a, &e| a.max(e * 1000.0))
        .clamp(10.0, 200.0);
    figures.push(Figure {
        name: format!("fingertip-error-{name}"),
        title: format!("Fingertip error density, {name} (Figs. 7–10)"),
        x_label: "3-D fingertip error (mm)".into(),
        y_label: "density (1/mm)".into(),
        series: vec![
            density("DTW", &s.dtw.fingertip_errors_m, max_mm / 25.0, max_mm),
            density(
                "ICP (affine)",
                &s.icp.fingertip_errors_m,
                max_mm / 25.0,
                max_mm,
            ),
        ],
    });
    let r = &s.reconstruction;
    // Top view (x, depth) and side view (depth, height) in the left camera's frame
    // (x right, y down, z forward), in cm; height is -y so that up is up.
    type View = fn(&nalgebra::Point3<f64>) -> (f64, f64);
    let views: [(&str, &str, &str, &str, View); 2] = [
        (
            "reconstruction",
            "top view",
            "x, left camera (cm)",
            "depth z (cm)",
            |p| (100.0 * p.x, 100.0 * p.z),
        ),
        (
            "reconstruction-side",
            "side view",
            "depth z (cm)",
            "height −y, left camera (cm)",
            |p| (100.0 * p.z, -100.0 * p.y),
        ),
    ];
    for (prefix, view, x_label, y_label, project) in views {
        let series = |label: &str, pts: &[nalgebra::Point3<f64>]| Series {
            label: label.into(),
            points: pts.iter().map(project).collect(),
            style: Style::Points,
        };
        figures.push(Figure {
            name: format!("{prefix}-{name}"),
            title: format!(
                "3-D contour, {name}, frame {} ({view}; Figs. 11–13)",
                r.frame
            ),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: vec![
                series("ground truth", &r.truth),
                series("DTW", &r.dtw),
                series("ICP (affine)", &r.icp),
            ],
        });
    }
}

/// Runs the evaluation and builds the report.
pub fn eval(ctx: &EvalContext) -> Result<Report> {
    let config = EvalConfig::new(ctx.quick);
    let out = run(&config)?;
    let mut metrics = BTreeMap::new();
    let mut rows = Vec::new();
    let mut figures = Vec::new();
    let mut diagnosis_rows = Vec::new();
    for s in &out.sequences {
        let name = s.kind.name();
        let d = &s.dtw_diagnosis;
        if d.frames > 0 {
            metrics.insert(
                format!("dtw_{name}_true_start_match_rate"),
                metric(d.true_start_match_rate(), "fraction", Better::Higher, 0.02),
            );
            diagnosis_rows.push(vec![
                name.to_string(),
                format!("{:.1}", 100.0 * s.dtw.match_rate()),
                format!("{:.1}", 100.0 * d.true_start_match_rate()),
            ]);
        }
        for (method, m) in [("dtw", &s.dtw), ("icp", &s.icp)] {
            if let Some((mean, median, p90)) = m.fingertip_summary() {
                for (stat, v, tol) in [
                    ("mean", mean, 1.0),
                    ("median", median, 1.0),
                    ("p90", p90, 2.0),
                ] {
                    metrics.insert(
                        format!("{method}_{name}_fingertip_{stat}_mm"),
                        metric(1000.0 * v, "mm", Better::Lower, tol),
                    );
                }
            }
            metrics.insert(
                format!("{method}_{name}_match_rate"),
                metric(m.match_rate(), "fraction", Better::Higher, 0.02),
            );
            let mut row = vec![
                name.to_string(),
                if method == "dtw" {
                    "DTW"
                } else {
                    "ICP (affine)"
                }
                .to_string(),
            ];
            row.extend(summary_cells(m));
            rows.push(row);
        }
        sequence_figures(s, &mut figures);
    }
    let dtw_us: f64 = {
        let (t, f) = out.sequences.iter().fold((0.0, 0usize), |(t, f), s| {
            (t + s.dtw.time_s, f + s.dtw.frames)
        });
        1e6 * t / f.max(1) as f64
    };
    metrics.insert("dtw_match_us_300".into(), timing(dtw_us, "µs"));
    metrics.insert(
        "dtw_distance_us_1000".into(),
        timing(out.dtw_distance_us_1000, "µs"),
    );
    metrics.insert("eval_s".into(), timing(out.eval_s, "s"));
    let tables = vec![Table {
        caption: "Per sequence: 3-D fingertip error (mm), correctly matched contour points (%), fingertips without reconstruction, matching time per frame (ms)".into(),
        header: vec![
            "sequence".into(),
            "method".into(),
            "fingertip mean".into(),
            "median".into(),
            "90th pct".into(),
            "match rate %".into(),
            "tips missed".into(),
            "ms / frame".into(),
        ],
        rows,
    }, Table {
        caption: "Diagnosis of the DTW (contour_dtw::eval::DtwDiagnosis): match rate of the tracker (start from the previous frame) and of the same DP started in every frame from a correct pair (by the ground truth). Where the two agree, the wrong matches are the optimum of the eq. 9 objective (the epipolar ambiguity of Fig. 2), not a failure of the start-pair selection".into(),
        header: vec![
            "sequence".into(),
            "DTW match rate %, tracked start".into(),
            "from a true start pair".into(),
        ],
        rows: diagnosis_rows,
    }];
    let mut notes = vec![
        "Data: synthetic stereo hand sequences (contour_dtw::sim, docs/romero2008-hand-sequences.md): the articulated hand of datasets/models/human_hand.urdf ray-cast into a calibrated stereo head, contours by border following, every contour pixel with its true 3-D surface point. The paper's sequences and hand-marked ground truth are not available; it reports only density plots (Figs. 7–10), so no metric has a paper value and the comparison is with the paper's finding: ICP as good or slightly better on waving, DTW clearly better on the three object sequences.".into(),
        format!(
            "Protocol (contour_dtw::eval): contours resampled to {} points; DTW with steps (0,1), (1,0) × 1.5 and (1,1) × 1 on the distance to the epipolar line, the first frame from the minimum-cost start pair and later frames from the previous frame's middle pair; ICP with an affine model from the ellipse initialisation, at most 50 iterations, closest points in 2-D. Fingertips are curvature peaks of the left contour; their error is the distance of their triangulated 3-D point from the true 3-D point of that contour point. A match is correct when the true 3-D points of the two contour points are within {} cm; the match rate counts the left points that have such a partner in the right contour.",
            config.contour_points,
            100.0 * config.match_tolerance_m
        ),
    ];
    if ctx.quick {
        notes.push(format!(
            "--quick: {} frames per sequence (full: 100).",
            config.generator.frames
        ));
    }
    Ok(Report {
        paper: "romero2008".into(),
        title: "Romero, Kragic, Kyrki, Argyros, DTW for binocular hand tracking and reconstruction (ICRA 2008)".into(),
        quick: ctx.quick,
        seed: ctx.seed,
        git_commit: ctx.git_commit.clone(),
        protocol: serde_json::json!({
            "config": config,
            "seed": contour_dtw::eval::SEED,
        }),
        metrics,
        tables,
        notes,
        wall_time_s: 0.0,
        figures,
        heatmaps: vec![],
        images: vec![],
    })
}

/// MCAP schema name of the per-frame stereo contour messages.
pub const CONTOURS_SCHEMA_NAME: &str = "contour_dtw.StereoContours";

/// JSON Schema of [`ContoursMessage`] (the `t` field is added by the writer).
pub const CONTOURS_SCHEMA: &str = r##"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "contour_dtw.StereoContours",
  "description": "The hand's outer contour in both views of one stereo frame, every border pixel with its ground-truth world point (m) and hand link",
  "type": "object",
  "properties": {
    "t": {"type": "number", "description": "time (s)"},
    "frame": {"type": "integer", "minimum": 0},
    "left": {"$ref": "#/$defs/view"},
    "right": {"$ref": "#/$defs/view"},
    "hand_pixels": {"type": "array", "items": {"type": "integer"}, "minItems": 2, "maxItems": 2}
  },
  "required": ["t", "frame", "left", "right", "hand_pixels"],
  "$defs": {
    "view": {
      "type": "object",
      "properties": {
        "points": {"type": "array", "items": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}, "description": "border pixels (px, x right, y down), in order, with contour noise"},
        "world": {"type": "array", "items": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}, "description": "world point (m) seen at each border pixel"},
        "link": {"type": "array", "items": {"type": "integer", "minimum": 0}, "description": "hand link index (index.json: links) of each border pixel"}
      },
      "required": ["points", "world", "link"]
    }
  }
}"##;

/// MCAP schema name of the per-frame object poses.
pub const OBJECTS_SCHEMA_NAME: &str = "contour_dtw.SceneObjects";

/// JSON Schema of [`ObjectsMessage`].
pub const OBJECTS_SCHEMA: &str = r##"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "contour_dtw.SceneObjects",
  "description": "The objects of one frame: shape, sizes (m) and world pose (translation m, unit quaternion x y z w)",
  "type": "object",
  "properties": {
    "t": {"type": "number"},
    "objects": {
      "type": "array",
      "items": {
        "type": "object",
        "properties": {
          "shape": {"enum": ["box", "cylinder", "capsule", "sphere"]},
          "size": {"type": "array", "items": {"type": "number"}, "description": "box: full side lengths x y z; cylinder, capsule: radius, length along z; sphere: radius"},
          "translation": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
          "rotation_xyzw": {"type": "array", "items": {"type": "number"}, "minItems": 4, "maxItems": 4}
        },
        "required": ["shape", "size", "translation", "rotation_xyzw"]
      }
    }
  },
  "required": ["t", "objects"]
}"##;

/// One view of [`ContoursMessage`].
#[derive(serde::Serialize, serde::Deserialize)]
pub struct ViewMessage {
    /// Contour pixels `[x, y]` in this view (pixel (0,0) is the top-left pixel's centre).
    pub points: Vec<[f64; 2]>,
    /// The true world point (m) of each contour pixel.
    pub world: Vec<[f64; 3]>,
    /// The index of the hand model's link each contour pixel belongs to.
    pub link: Vec<usize>,
}

impl ViewMessage {
    fn of(c: &contour_dtw::render::Contour2d) -> Self {
        Self {
            points: c.points.iter().map(|p| [p.x, p.y]).collect(),
            world: c.world.iter().map(|p| [p.x, p.y, p.z]).collect(),
            link: c.link.clone(),
        }
    }
}

/// One frame of `/<sequence>/contours`.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct ContoursMessage {
    /// The frame's index in its sequence.
    pub frame: usize,
    /// The left camera's contour.
    pub left: ViewMessage,
    /// The right camera's contour.
    pub right: ViewMessage,
    /// The number of hand pixels in the left and right image.
    pub hand_pixels: [usize; 2],
}

/// One object of [`ObjectsMessage`].
#[derive(serde::Serialize, serde::Deserialize)]
pub struct ObjectMessage {
    /// `box`, `cylinder`, `capsule` or `sphere`.
    pub shape: String,
    /// The shape's size (m): box edges `[x, y, z]`, `[radius, length]` or `[radius]`.
    pub size: Vec<f64>,
    /// The object's position in the world (m).
    pub translation: [f64; 3],
    /// The object's orientation in the world as a unit quaternion `[x, y, z, w]`.
    pub rotation_xyzw: [f64; 4],
}

/// One frame of `/<sequence>/objects`.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct ObjectsMessage {
    /// The scene's objects.
    pub objects: Vec<ObjectMessage>,
}

fn object_message(o: &contour_dtw::render::SceneObject) -> ObjectMessage {
    use contour_dtw::render::ObjectShape;
    let (shape, size) = match *o.shape() {
        ObjectShape::Box { size } => ("box", vec![size.x, size.y, size.z]),
        ObjectShape::Cylinder { radius, length } => ("cylinder", vec![radius, length]),
        ObjectShape::Capsule { radius, length } => ("capsule", vec![radius, length]),
        ObjectShape::Sphere { radius } => ("sphere", vec![radius]),
    };
    let pose = o.world_from_object();
    let q = pose.rotation.quaternion();
    ObjectMessage {
        shape: shape.into(),
        size,
        translation: [pose.translation.x, pose.translation.y, pose.translation.z],
        rotation_xyzw: [q.i, q.j, q.k, q.w],
    }
}

/// `cargo xtask gen hand-contours`: the eval's four sequences (`contour_dtw::sim`, seeds
/// `contour_dtw::eval::SEED + k` in `SequenceKind::ALL` order, full length) as MCAP.
/// `hand_contours.mcap` holds per sequence `<s>`:
/// - `/<s>/contours`: per frame both views' contour pixels with their true world points
///   and links (`contour_dtw.StereoContours`);
/// - `/<s>/joint_states`: the hand model's 26 joint values (trajectory, named channels);
/// - `/<s>/fingertips`: the five fingertips' world positions (markers);
/// - `/<s>/objects`: the objects' shapes and poses (`contour_dtw.SceneObjects`).
///
/// `index.json` holds the stereo rig (both cameras' intrinsics and poses), the link names
/// per sequence (the model of `pushing` etc. includes the forearm stub), frames and
/// skipped frames.
pub fn generate_hand_contours(dir: &std::path::Path, _seed: u64) -> Result<serde_json::Value> {
    use contour_dtw::eval::SEED;
    use contour_dtw::sim::{Generator, GeneratorParams, SequenceKind};
    use oac_core::{MarkerSet, McapWriter, Trajectory};
    let params = GeneratorParams::default();
    let mut generator = Generator::new(params.clone())?;
    let mut w = McapWriter::create(dir.join("hand_contours.mcap"))?;
    let mut sequences = Vec::new();
    for (k, &kind) in SequenceKind::ALL.iter().enumerate() {
        let seed = SEED + k as u64;
        let seq = generator.sequence(kind, seed)?;
        let name = kind.name();
        let model = generator.model(kind);
        let contours: Vec<(f64, ContoursMessage)> = seq
            .frames
            .iter()
            .map(|f| {
                (
                    f.time_s,
                    ContoursMessage {
                        frame: f.index,
                        left: ViewMessage::of(&f.left),
                        right: ViewMessage::of(&f.right),
                        hand_pixels: f.hand_pixels,
                    },
                )
            })
            .collect();
        w.write_messages(
            &format!("/{name}/contours"),
            CONTOURS_SCHEMA_NAME,
            CONTOURS_SCHEMA,
            &contours,
        )?;
        let times: Vec<f64> = seq.frames.iter().map(|f| f.time_s).collect();
        let dof = model.dof();
        let joint_names: Vec<String> = (0..dof)
            .map(|j| {
                model
                    .dof_joint(j)
                    .map(|joint| joint.name.clone())
                    .ok_or_else(|| anyhow::anyhow!("joint {j} of {dof} missing"))
            })
            .collect::<Result<_>>()?;
        let mut q = Vec::with_capacity(times.len() * dof);
        for f in &seq.frames {
            anyhow::ensure!(
                f.hand_state_q.len() == dof,
                "frame {}: {} joint values for {dof} joints",
                f.index,
                f.hand_state_q.len()
            );
            q.extend_from_slice(&f.hand_state_q);
        }
        let names: Vec<&str> = joint_names.iter().map(String::as_str).collect();
        w.write_trajectory(
            &format!("/{name}/joint_states"),
            &Trajectory::new(times.clone(), dof, q)?,
            Some(&names),
        )?;
        let tips = [
            "tip_thumb",
            "tip_index",
            "tip_middle",
            "tip_ring",
            "tip_little",
        ];
        let mut markers = MarkerSet::new(tips.iter().map(|s| s.to_string()).collect())?;
        for f in &seq.frames {
            let frame: Vec<_> = f.tips_world.iter().map(|p| Some(*p)).collect();
            markers.push_frame(f.time_s, &frame)?;
        }
        w.write_markers(&format!("/{name}/fingertips"), &markers)?;
        let objects: Vec<(f64, ObjectsMessage)> = seq
            .frames
            .iter()
            .map(|f| {
                (
                    f.time_s,
                    ObjectsMessage {
                        objects: f.objects.iter().map(object_message).collect(),
                    },
                )
            })
            .collect();
        w.write_messages(
            &format!("/{name}/objects"),
            OBJECTS_SCHEMA_NAME,
            OBJECTS_SCHEMA,
            &objects,
        )?;
        sequences.push(serde_json::json!({
            "sequence": name,
            "seed": seed,
            "frames": seq.frames.len(),
            "skipped": seq.skipped,
            "links": model.links().iter().map(|l| l.name.as_str()).collect::<Vec<_>>(),
            "topics": {
                "contours": format!("/{name}/contours"),
                "joint_states": format!("/{name}/joint_states"),
                "fingertips": format!("/{name}/fingertips"),
                "objects": format!("/{name}/objects"),
            },
        }));
    }
    w.finish()?;
    let index = serde_json::json!({
        "rig": generator.rig(),
        "sequences": sequences,
    });
    std::fs::write(
        dir.join("index.json"),
        serde_json::to_string_pretty(&index)? + "\n",
    )?;
    Ok(serde_json::json!({
        "generator": params,
        "seeds": SequenceKind::ALL.iter().enumerate().map(|(k, s)| (s.name(), SEED + k as u64)).collect::<BTreeMap<_, _>>(),
        "docs": "docs/romero2008-hand-sequences.md",
    }))
}
