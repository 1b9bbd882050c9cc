//! `cargo xtask eval ude2007`: Ude et al. 2007 (paper 01), Tables I and II, the eq. 5
//! baseline, the locally linear variant, the 1-D line experiment and Figs. 2, 3, 4, 6.
//! The protocol lives in `splines_lwr::eval`; this module only builds the report.

use crate::figure::{Figure, HeatMap, Series, Style};
use crate::registry::EvalContext;
use crate::report::{Better, Metric, Report, Table};
use anyhow::Result;
use splines_lwr::eval::{run, Cell, Condition, EvalConfig, Space};
use splines_lwr::lwr::Method;
use std::collections::BTreeMap;

/// The paper's Tables I (with velocities) and II (positions only): per grid (cm side),
/// `[joint full, joint reduced, cart full, cart reduced]` averages then maxima (cm).
const PAPER: [(u8, u32, [f64; 4], [f64; 4]); 6] = [
    (1, 25, [2.18, 1.52, 1.70, 1.28], [10.39, 5.79, 9.63, 4.67]),
    (1, 50, [2.72, 1.75, 2.25, 1.40], [12.57, 7.08, 13.79, 6.01]),
    (
        1,
        100,
        [10.15, 7.03, 9.85, 6.37],
        [38.97, 15.27, 37.71, 13.23],
    ),
    (2, 25, [2.25, 1.50, 2.25, 1.60], [10.03, 4.89, 9.69, 4.58]),
    (2, 50, [2.41, 1.54, 2.43, 1.61], [13.35, 6.17, 13.77, 5.91]),
    (
        2,
        100,
        [10.39, 6.55, 10.23, 6.40],
        [38.31, 13.34, 37.78, 12.94],
    ),
];

fn paper_value(table: u8, grid_cm: u32, space: Space, reduced: bool, max: bool) -> Option<f64> {
    let row = PAPER.iter().find(|r| r.0 == table && r.1 == grid_cm)?;
    let col = match (space, reduced) {
        (Space::Joint, false) => 0,
        (Space::Joint, true) => 1,
        (Space::Cartesian, false) => 2,
        (Space::Cartesian, true) => 3,
    };
    Some(if max { row.3[col] } else { row.2[col] })
}

fn cm(value: f64, paper: Option<f64>, tol: f64) -> Metric {
    Metric {
        value,
        paper,
        unit: "cm".into(),
        better: Better::Lower,
        tol,
        check: true,
    }
}

fn grid_cm(grid: f64) -> u32 {
    (grid * 100.0).round() as u32
}

/// `cargo xtask gen throwing`: the designed example throws of the 0.25 m training grid
/// (153 baskets; the 0.5 and 1.0 m grids are subsets) as MCAP — per throw the joint
/// trajectory (`/throw/NNN/joints`, channels named after the arm's joints) and the palm
/// in the throwing plane (`/throw/NNN/palm`, x = distance, y = height) — plus
/// `index.json` with each throw's goal, duration, release time and topics. The throws
/// are deterministic (no random draws); the seed only names the run.
pub fn generate_throwing(dir: &std::path::Path, _seed: u64) -> Result<serde_json::Value> {
    use oac_core::{McapWriter, Trajectory};
    use splines_lwr::sim::{goal_grid, ThrowSetup, Thrower};
    let setup = ThrowSetup::default();
    let model = robot_model::Model::from_urdf_str(splines_lwr::eval::ARM_URDF)?;
    let joint_names: Vec<String> = model.dof_names().iter().map(|s| s.to_string()).collect();
    let thrower = Thrower::new(model, setup.clone())?;
    let goals = goal_grid(&setup, 0.25);
    let throws = thrower.design_many(&goals)?;
    let mut w = McapWriter::create(dir.join("throws.mcap"))?;
    let names: Vec<&str> = joint_names.iter().map(String::as_str).collect();
    let mut index = Vec::new();
    let bar = crate::report::progress(throws.len() as u64, "writing throws");
    for (k, t) in throws.iter().enumerate() {
        bar.inc(1);
        let joints = Trajectory::new(t.times.clone(), names.len(), t.joints.clone())?;
        let palm = Trajectory::new(
            t.times.clone(),
            2,
            t.cartesian.iter().flatten().copied().collect(),
        )?;
        let (jt, pt) = (
            format!("/throw/{k:03}/joints"),
            format!("/throw/{k:03}/palm"),
        );
        w.write_trajectory(&jt, &joints, Some(&names))?;
        w.write_trajectory(&pt, &palm, Some(&["x", "y"]))?;
        index.push(serde_json::json!({
            "goal": t.goal,
            "duration_s": t.duration,
            "release_time_s": t.release_time,
            "release_position": t.release_position,
            "release_velocity": t.release_velocity,
            "joints_topic": jt,
            "palm_topic": pt,
        }));
    }
    bar.finish_and_clear();
    w.finish()?;
    std::fs::write(
        dir.join("index.json"),
        serde_json::to_string_pretty(&index)? + "\n",
    )?;
    Ok(serde_json::json!({
        "setup": setup,
        "grid_spacing_m": 0.25,
        "throws": throws.len(),
        "model": "datasets/models/humanoid_arm_7dof.urdf",
        "docs": "docs/ude2007-throwing.md",
    }))
}

/// Runs the evaluation and builds the report.
pub fn eval(ctx: &EvalContext) -> Result<Report> {
    let config = EvalConfig::new(ctx.quick);
    // The training throws are designed deterministically in memory by the protocol;
    // the same throws are the `throwing` dataset, generated on demand here so the
    // report names the data it stands on.
    let (_, manifest) = ctx.dataset("throwing")?;
    let out = run(&config)?;
    let mut metrics = BTreeMap::new();
    for c in &out.conditions {
        let prefix = if c.method == Method::LocallyLinear {
            "loclin_"
        } else {
            ""
        };
        let g = grid_cm(c.grid);
        for (area, cell, reduced) in [("full", c.full, false), ("reduced", c.reduced, true)] {
            for (stat, value, max) in [("avg", cell.avg_cm, false), ("max", cell.max_cm, true)] {
                let name = format!(
                    "{prefix}tab{}_{}_{area}_{stat}_g{g}_cm",
                    c.table,
                    c.space.id()
                );
                // Tolerances: 10 % of the value (at least 0.05 cm) for averages, 25 %
                // for maxima, which depend on single throws.
                let tol = if max {
                    (0.25 * value).max(0.2)
                } else {
                    (0.1 * value).max(0.05)
                };
                let paper = paper_value(c.table, g, c.space, reduced, max);
                metrics.insert(name, cm(value, paper, tol));
            }
        }
    }
    let e5 = out.eq5_cart_g50.reduced.avg_cm;
    metrics.insert(
        "eq5_baseline_cart_reduced_avg_g50_cm".into(),
        cm(e5, None, (0.1 * e5).max(0.05)),
    );
    metrics.insert(
        "robot_line_avg_cm".into(),
        cm(
            out.robot_line.avg_cm,
            Some(3.36),
            (0.1 * out.robot_line.avg_cm).max(0.05),
        ),
    );
    metrics.insert(
        "query_us_45ex".into(),
        Metric {
            value: out.query_us_45ex,
            paper: None,
            unit: "µs".into(),
            better: Better::Lower,
            tol: 0.0,
            check: false,
        },
    );
    metrics.insert(
        "query_loclin_us_45ex".into(),
        Metric {
            value: out.query_loclin_us_45ex,
            paper: None,
            unit: "µs".into(),
            better: Better::Lower,
            tol: 0.0,
            check: false,
        },
    );
    metrics.insert(
        "eval_s".into(),
        Metric {
            value: out.eval_s,
            paper: None,
            unit: "s".into(),
            better: Better::Lower,
            tol: 0.0,
            check: false,
        },
    );

    let tables = vec![
        table(
            &out.conditions,
            1,
            Method::LocallyConstant,
            "Table I — errors with velocities (eq. 6), cm: paper | ours | Δ",
        ),
        table(
            &out.conditions,
            2,
            Method::LocallyConstant,
            "Table II — errors without velocities (eq. 6), cm: paper | ours | Δ",
        ),
        table(
            &out.conditions,
            1,
            Method::LocallyLinear,
            "Table I data, locally linear LWR (beyond the paper), cm: paper's eq. 6 | ours | Δ",
        ),
        table(
            &out.conditions,
            2,
            Method::LocallyLinear,
            "Table II data, locally linear LWR (beyond the paper), cm: paper's eq. 6 | ours | Δ",
        ),
        Table {
            caption: "Baselines and the line experiment (cm)".into(),
            header: vec![
                "experiment".into(),
                "avg: paper".into(),
                "ours".into(),
                "Δ".into(),
                "max (ours)".into(),
            ],
            rows: vec![
                vec![
                    "eq. 5 blend, Cartesian, 0.5 m grid, reduced area".into(),
                    Table::cell(&cm(e5, None, 0.0), 2),
                    format!("{:.2}", out.eq5_cart_g50.reduced.max_cm),
                ],
                vec![
                    "1-D line, 5 joint-space examples (paper: real robot)".into(),
                    Table::cell(&cm(out.robot_line.avg_cm, Some(3.36), 0.0), 2),
                    format!("{:.2}", out.robot_line.max_cm),
                ],
            ],
        },
        Table {
            caption:
                "Common knots per space and grid (tolerance from the 1 mm self-reproduction budget)"
                    .into(),
            header: vec![
                "space".into(),
                "grid (m)".into(),
                "tolerance".into(),
                "reached".into(),
                "max error".into(),
                "interior knots".into(),
                "worst self-miss (mm)".into(),
                "within budget".into(),
            ],
            rows: out
                .knots
                .iter()
                .map(|k| {
                    vec![
                        k.space.id().into(),
                        format!("{}", k.grid),
                        format!("{:e}", k.tolerance),
                        k.reached_tolerance.to_string(),
                        format!("{:.2e}", k.max_error),
                        k.interior_knots.to_string(),
                        format!("{:.2}", 1e3 * k.self_miss_m),
                        k.within_budget.to_string(),
                    ]
                })
                .collect(),
        },
    ];

    let mut notes = vec![
        "Miss distance: horizontal distance between the basket and the point where the descending ball crosses the basket's height (eq. 13 flight); minimum distance to the flight path when it never does (docs/ude2007-throwing.md).".into(),
        "Examples are designed throws (circular swing with a linear wind-up, speed peaking at release, 60° entry), mapped to joint space by IK on datasets/models/humanoid_arm_7dof.urdf; the paper's throws were designed similarly but their exact shapes are not given, so absolute errors are not directly comparable.".into(),
        format!("Test grid spacing {} m ({} throws per condition).", config.test_spacing, out.conditions.first().map_or(0, |c| c.full.n)),
    ];
    if ctx.quick {
        notes.push("--quick: 10 cm test grid instead of the paper's 2.5 cm; paper columns refer to the full protocol.".into());
    }

    let (xs, ys) = (out.fig3_xs.clone(), out.fig3_ys.clone());
    let fig3 = grid_values(&out.fig3, &xs, &ys, ctx.quick, &config);
    let heatmaps = vec![HeatMap {
        name: "fig3-error-map".into(),
        title: "Fig. 3 — throw error, joint space, 0.5 m grid, Tab. I, eq. 6".into(),
        x_label: "basket distance x (m)".into(),
        y_label: "basket height y (m)".into(),
        xs,
        ys,
        values: fig3.iter().map(|e| 100.0 * e).collect(),
        value_label: "miss (cm)".into(),
    }];
    let profiles = |name: &str, title: &str, data: &[(f64, Vec<(f64, f64)>)]| Figure {
        name: name.into(),
        title: title.into(),
        x_label: "time (s)".into(),
        y_label: "palm speed (m/s)".into(),
        series: data
            .iter()
            .map(|(x, p)| Series {
                label: format!("x = {x:.2} m"),
                points: p.clone(),
                style: Style::Line,
            })
            .collect(),
    };
    let mut figures = vec![
        profiles(
            "fig2-example-speeds",
            "Fig. 2 — palm speed of example throws (y = 1.1 m row, 0.5 m grid)",
            &out.fig2,
        ),
        profiles(
            "fig6-synthesized-speeds",
            "Fig. 6 — synthesized throws for baskets at 1.40 … 2.10 m (joint space, eq. 6)",
            &out.fig6,
        ),
    ];
    figures.push(Figure {
        name: "fig4-release-time".into(),
        title: "Fig. 4 — release-time function (lines) and examples (points), 0.5 m grid".into(),
        x_label: "basket distance x (m)".into(),
        y_label: "release time (s)".into(),
        series: out
            .fig4
            .iter()
            .flat_map(|(y, curve, pts)| {
                [
                    Series {
                        label: format!("fitted, y = {y:.1} m"),
                        points: curve.clone(),
                        style: Style::Line,
                    },
                    Series {
                        label: format!("examples, y = {y:.1} m"),
                        points: pts.clone(),
                        style: Style::Points,
                    },
                ]
            })
            .collect(),
    });

    Ok(Report {
        paper: "ude2007".into(),
        title: "Ude et al., Synthesizing goal-directed actions from a library of example movements (Humanoids 2007)".into(),
        quick: ctx.quick,
        seed: ctx.seed,
        git_commit: ctx.git_commit.clone(),
        protocol: serde_json::json!({
            "dataset": {
                "name": "throwing",
                "manifest_fnv1a": crate::gen::manifest_hash(&manifest)?,
                "generator_version": manifest.generator_version,
            },
            "config": config,
            "knots": out.knots,
            "throws_per_condition": out.conditions.first().map(|c| c.full.n),
            "note": "deterministic: the throwing simulator and the evaluation draw no random numbers; the seed is recorded for the harness",
        }),
        metrics,
        tables,
        notes,
        wall_time_s: 0.0,
        figures,
        heatmaps,
        images: vec![],
    })
}

/// The Fig. 3 errors reordered to `ys × xs` row-major (the test grid's own order is
/// whatever `goal_grid` produces).
fn grid_values(
    errors: &[f64],
    xs: &[f64],
    ys: &[f64],
    _quick: bool,
    config: &EvalConfig,
) -> Vec<f64> {
    let setup = splines_lwr::sim::ThrowSetup::default();
    let goals = splines_lwr::sim::goal_grid(&setup, config.test_spacing);
    let mut out = vec![0.0; xs.len() * ys.len()];
    for (g, e) in goals.iter().zip(errors) {
        let ix = xs.iter().position(|x| (x - g[0]).abs() < 1e-9);
        let iy = ys.iter().position(|y| (y - g[1]).abs() < 1e-9);
        if let (Some(ix), Some(iy)) = (ix, iy) {
            out[iy * xs.len() + ix] = *e;
        }
    }
    out
}

fn table(conditions: &[Condition], tab: u8, method: Method, caption: &str) -> Table {
    let mut rows = Vec::new();
    for grid in [0.25, 0.5, 1.0] {
        let g = grid_cm(grid);
        let find = |space: Space| {
            conditions.iter().find(|c| {
                c.table == tab && c.method == method && c.space == space && grid_cm(c.grid) == g
            })
        };
        for (label, max) in [("average", false), ("max.", true)] {
            let mut row = vec![format!("{label} error"), format!("{g} × {g}")];
            for space in [Space::Joint, Space::Cartesian] {
                for reduced in [false, true] {
                    let cellv = find(space).map(|c| if reduced { c.reduced } else { c.full });
                    let value =
                        cellv.map_or(f64::NAN, |c: Cell| if max { c.max_cm } else { c.avg_cm });
                    let paper = paper_value(tab, g, space, reduced, max);
                    row.push(Table::cell(&cm(value, paper, 0.0), 2));
                }
            }
            rows.push(row);
        }
    }
    let mut header = vec!["".to_string(), "grid (cm)".to_string()];
    for col in [
        "joint, full",
        "joint, reduced",
        "Cartesian, full",
        "Cartesian, reduced",
    ] {
        header.extend([format!("{col}: paper"), "ours".into(), "Δ".into()]);
    }
    Table {
        caption: caption.into(),
        header,
        rows,
    }
}
