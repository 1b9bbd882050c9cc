//! Tests of the ball-throwing simulator (`splines_lwr::sim`): ballistics, the throw
//! error, the goal grids, and the designed example throws of the 7-DOF arm.

use splines_lwr::sim::{
    ball_position, ballistic_release, goal_grid, in_reduced_area, throw_error, ExampleThrow,
    ThrowPlan, ThrowSetup, Thrower,
};
use std::f64::consts::PI;

const ARM: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../datasets/models/humanoid_arm_7dof.urdf"
);

fn thrower() -> Thrower {
    Thrower::from_urdf_file(ARM, ThrowSetup::default()).expect("the shipped arm loads")
}

fn norm(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

// ---------------------------------------------------------------- ballistics

#[test]
fn ballistic_release_hits_the_goal_at_the_entry_angle() {
    let setup = ThrowSetup::default();
    let releases = [[-0.2, 0.3], [-0.1, 0.45], [0.0, 1.0], [-0.3, 0.2]];
    for release in releases {
        for goal in goal_grid(&setup, 0.5) {
            let v = ballistic_release(&setup, release, goal).expect("reachable");
            assert!(
                throw_error(&setup, release, v, goal) < 1e-9,
                "release {release:?} goal {goal:?}"
            );
            // The ball reaches the goal's x at τ = Δx / v_x: it is at the goal, descending
            // at 60° below the horizontal.
            let tau = (goal[0] - release[0]) / v[0];
            assert!(dist(ball_position(release, v, setup.g, tau), goal) < 1e-12);
            let vy_goal = v[1] - setup.g * tau;
            assert!(vy_goal < 0.0);
            let angle = (-vy_goal).atan2(v[0]);
            assert!((angle - 60f64.to_radians()).abs() < 1e-12, "{angle}");
        }
    }
}

#[test]
fn ballistic_release_rejects_impossible_goals() {
    let setup = ThrowSetup::default();
    // Behind or straight above the release point.
    assert!(ballistic_release(&setup, [0.0, 0.5], [-1.0, 0.5]).is_err());
    assert!(ballistic_release(&setup, [0.0, 0.5], [0.0, 2.0]).is_err());
    // 1 m ahead and 2 m below: Δy + Δx tan 60° = −2 + 1.73 < 0.
    assert!(ballistic_release(&setup, [0.0, 0.0], [1.0, -2.0]).is_err());
    assert!(ballistic_release(&setup, [f64::NAN, 0.0], [1.0, 0.0]).is_err());
    let bad = ThrowSetup {
        g: 0.0,
        ..ThrowSetup::default()
    };
    assert!(ballistic_release(&bad, [0.0, 0.0], [1.0, 0.0]).is_err());
}

// ---------------------------------------------------------------- throw error

fn setup_g10() -> ThrowSetup {
    ThrowSetup {
        g: 10.0,
        ..ThrowSetup::default()
    }
}

#[test]
fn throw_error_hand_computed_crossings() {
    let s = setup_g10();
    // From (0, 0) at (3, 4) m/s with g = 10: y = 4t − 5t² = 0.6 at t = 0.2 (rising) and
    // t = 0.6 (descending), where x = 1.8.
    assert!((throw_error(&s, [0.0, 0.0], [3.0, 4.0], [2.0, 0.6]) - 0.2).abs() < 1e-12);
    assert!((throw_error(&s, [0.0, 0.0], [3.0, 4.0], [1.5, 0.6]) - 0.3).abs() < 1e-12);
    // The rising crossing at x = 0.6 does not count: the miss is 1.8 − 0.6 = 1.2 m.
    assert!((throw_error(&s, [0.0, 0.0], [3.0, 4.0], [0.6, 0.6]) - 1.2).abs() < 1e-12);
    // Thrown downwards from above: 2 − t − 5t² = 1 at t = (√21 − 1)/10.
    let t = (21f64.sqrt() - 1.0) / 10.0;
    assert!((throw_error(&s, [0.0, 2.0], [1.0, -1.0], [0.0, 1.0]) - t).abs() < 1e-12);
    // Released exactly at the basket's height while falling: crossing at t = 0.
    assert!((throw_error(&s, [0.5, 1.0], [2.0, -1.0], [0.0, 1.0]) - 0.5).abs() < 1e-15);
}

#[test]
fn throw_error_falls_back_to_the_closest_approach() {
    let s = setup_g10();
    // From (0, 0) at (1, 1): apex (0.1, 0.05) at t = 0.1; the basket 0.95 m above the
    // apex. The path is symmetric about x = 0.1 and curves away: the apex is closest.
    assert!((throw_error(&s, [0.0, 0.0], [1.0, 1.0], [0.1, 1.0]) - 0.95).abs() < 1e-12);
    // Below the basket and falling away from it: the release point is closest.
    assert!((throw_error(&s, [0.0, 0.0], [1.0, -1.0], [0.0, 1.0]) - 1.0).abs() < 1e-12);
    // A ball at rest never rises: the distance from the release point.
    assert!((throw_error(&s, [0.0, 0.0], [0.0, 0.0], [3.0, 4.0]) - 5.0).abs() < 1e-12);
    // Against a brute-force search over the flight for apexes below the basket.
    for (k, (p, v, goal)) in [
        ([0.0, 0.0], [2.0, 1.0], [1.0, 0.5]),
        ([0.0, 0.3], [5.0, 2.0], [1.0, 0.9]),
        ([0.0, 0.3], [5.0, 2.0], [4.0, 0.9]),
        ([-1.0, 0.0], [0.5, 3.0], [2.0, 3.0]),
        ([0.0, 0.0], [-3.0, 2.0], [1.0, 2.0]),
    ]
    .into_iter()
    .enumerate()
    {
        let ours = throw_error(&s, p, v, goal);
        let apex = p[1] + v[1].max(0.0).powi(2) / (2.0 * s.g);
        assert!(apex < goal[1], "case {k} must use the fallback");
        let mut brute = f64::INFINITY;
        for i in 0..=2_000_000 {
            let t = 5.0 * i as f64 / 2_000_000.0;
            brute = brute.min(dist(ball_position(p, v, s.g, t), goal));
        }
        assert!(ours <= brute + 1e-12, "case {k}: {ours} > {brute}");
        assert!(ours >= brute - 1e-9, "case {k}: {ours} < {brute}");
    }
}

#[test]
fn throw_error_is_finite_for_extreme_finite_input() {
    let huge = [
        1e300, -1e300, 1e150, -1e150, 1e-300, 0.0, -0.0, 5e-324, 1.0, -7.5,
    ];
    let mut count = 0;
    for &g in &[9.81, 0.0, -9.81, 1e-300, 1e300, 5e-324] {
        let s = ThrowSetup {
            g,
            ..ThrowSetup::default()
        };
        for (i, &a) in huge.iter().enumerate() {
            for &b in &huge[i % 3..] {
                let cases = [
                    ([a, b], [b, a], [1.0, 1.0]),
                    ([0.0, 0.0], [a, b], [b, a]),
                    ([a, 0.0], [1.0, b], [0.0, a]),
                ];
                for (p, v, goal) in cases {
                    let e = throw_error(&s, p, v, goal);
                    assert!(e.is_finite() && e >= 0.0, "{p:?} {v:?} {goal:?} g {g}: {e}");
                    count += 1;
                }
            }
        }
    }
    assert!(count > 500);
    let s = ThrowSetup::default();
    assert_eq!(
        throw_error(&s, [f64::NAN, 0.0], [1.0, 1.0], [1.0, 1.0]),
        f64::INFINITY
    );
    assert_eq!(
        throw_error(&s, [0.0, 0.0], [1.0, f64::INFINITY], [1.0, 1.0]),
        f64::INFINITY
    );
}

// ---------------------------------------------------------------- grids

#[test]
fn goal_grids_have_the_papers_counts() {
    let s = ThrowSetup::default();
    for (spacing, nx, ny) in [(1.0, 5, 3), (0.5, 9, 5), (0.25, 17, 9), (0.025, 161, 81)] {
        let grid = goal_grid(&s, spacing);
        assert_eq!(grid.len(), nx * ny, "spacing {spacing}");
        // Both edges exactly, X fastest, evenly spaced.
        assert_eq!(grid[0], s.area_min);
        assert_eq!(grid[nx * ny - 1], s.area_max);
        assert_eq!(grid[nx - 1], [s.area_max[0], s.area_min[1]]);
        for w in grid[..nx].windows(2) {
            assert!((w[1][0] - w[0][0] - spacing).abs() < 1e-12);
        }
    }
    // The coarser grids' goals are points of the finer ones.
    let fine = goal_grid(&s, 0.25);
    for g in goal_grid(&s, 1.0) {
        assert!(fine.iter().any(|f| dist(*f, g) < 1e-12));
    }
    assert!(goal_grid(&s, 0.0).is_empty());
    assert!(goal_grid(&s, -1.0).is_empty());
    assert!(goal_grid(&s, f64::NAN).is_empty());
    assert!(goal_grid(&s, 1e-300).is_empty());
    assert_eq!(goal_grid(&s, 10.0).len(), 1);
}

#[test]
fn reduced_area_drops_one_grid_side() {
    let s = ThrowSetup::default();
    let test = goal_grid(&s, 0.025);
    // x ∈ [1.2 + d, 5.2 − d], y ∈ [0.1 + d, 2.1 − d] on the 2.5 cm grid.
    for (spacing, count) in [(1.0, 81), (0.5, 121 * 41), (0.25, 141 * 61)] {
        let n = test
            .iter()
            .filter(|g| in_reduced_area(&s, **g, spacing))
            .count();
        assert_eq!(n, count, "spacing {spacing}");
    }
    assert!(!in_reduced_area(&s, [f64::NAN, 1.0], 0.5));
    assert!(!in_reduced_area(&s, [1.2, 1.1], 0.5));
    assert!(in_reduced_area(&s, [1.7, 1.1], 0.5));
}

// ---------------------------------------------------------------- plans

#[test]
fn plan_geometry_and_speed_profile() {
    let th = thrower();
    let s = th.setup().clone();
    let c = th.shoulder_plane();
    assert!(dist(c, [-0.5, 0.1 + 0.504]) < 1e-12, "shoulder {c:?}");
    for goal in goal_grid(&s, 0.5) {
        let plan = th.plan(goal).expect("plan");
        // The release point is on the circle and the hand's velocity there is the
        // ballistic release velocity, tangent to the circle.
        assert!((dist(plan.release_position, c) - s.radius).abs() < 1e-12);
        let at = plan.at(plan.release_time);
        assert!(dist(at.position, plan.release_position) < 1e-12);
        assert!(dist(at.velocity, plan.release_velocity) < 1e-9);
        assert!(throw_error(&s, at.position, at.velocity, goal) < 1e-9);
        // Zero tangential acceleration at release: only the centripetal v²/r remains.
        let v0 = plan.release_speed;
        let acc = at.acceleration;
        let radial = [c[0] - at.position[0], c[1] - at.position[1]];
        let cross = acc[0] * radial[1] - acc[1] * radial[0];
        assert!(cross.abs() < 1e-9 * v0 * v0, "{cross}");
        assert!((norm(acc) - v0 * v0 / s.radius).abs() < 1e-9 * v0 * v0);
        // Independent speed profile: v0 s(t / t_r) before, v0 s((T − t) / t_f) after.
        let smooth = |u: f64| 6.0 * u.powi(5) - 15.0 * u.powi(4) + 10.0 * u.powi(3);
        let (tr, tt) = (plan.release_time, plan.duration);
        for k in 0..=400 {
            let t = tt * k as f64 / 400.0;
            let expect = if t <= tr {
                v0 * smooth(t / tr)
            } else {
                v0 * smooth((tt - t) / (tt - tr))
            };
            assert!((norm(plan.at(t).velocity) - expect).abs() < 1e-9);
        }
        // Path lengths: L_r = v0 t_r / 2 and the whole path by a numerical integral.
        let lr = s.linear_length + s.radius * (plan.release_angle - s.wind_up_angle);
        assert!((lr - v0 * tr / 2.0).abs() < 1e-12);
        let n = 20_000;
        let mut length = 0.0;
        for k in 0..n {
            let (a, b) = (tt * k as f64 / n as f64, tt * (k + 1) as f64 / n as f64);
            length += dist(plan.at(a).position, plan.at(b).position);
        }
        let total = lr + s.radius * s.follow_through_angle;
        assert!((length - total).abs() < 1e-6, "{length} vs {total}");
        // Every throw starts at the same point and ends on the circle at rest.
        let start = plan.at(0.0);
        let end = plan.at(tt);
        assert_eq!(start.velocity, [0.0, 0.0]);
        assert_eq!(end.velocity, [0.0, 0.0]);
        assert!((dist(end.position, c) - s.radius).abs() < 1e-12);
        let phi_end = (end.position[1] - c[1]).atan2(end.position[0] - c[0]);
        assert!((phi_end - plan.release_angle - s.follow_through_angle).abs() < 1e-9);
        // The start lies linear_length back along the tangent at the wind-up angle.
        let p0 = [
            c[0] + s.radius * s.wind_up_angle.cos(),
            c[1] + s.radius * s.wind_up_angle.sin(),
        ];
        assert!((dist(start.position, p0) - s.linear_length).abs() < 1e-12);
    }
}

#[test]
fn sample_times_end_exactly_at_the_duration() {
    let th = thrower();
    for goal in goal_grid(th.setup(), 1.0) {
        let plan = th.plan(goal).expect("plan");
        let times = plan.sample_times(500.0).expect("times");
        assert_eq!(times[0], 0.0);
        assert_eq!(*times.last().expect("samples"), plan.duration);
        let n = times.len();
        for (k, w) in times[..n - 1].windows(2).enumerate() {
            assert!((w[1] - w[0] - 0.002).abs() < 1e-12, "interval {k}");
        }
        let last = times[n - 1] - times[n - 2];
        assert!(last > 0.0 && last <= 0.002 + 1e-12, "{last}");
        assert_eq!(n, (plan.duration / 0.002 - 1e-6).ceil() as usize + 1);
    }
}

#[test]
fn durations_and_release_times_vary_smoothly_with_the_goal() {
    let th = thrower();
    let lines: [Box<dyn Fn(f64) -> [f64; 2]>; 3] = [
        Box::new(|u| [1.2 + 4.0 * u, 1.1]),
        Box::new(|u| [3.2, 0.1 + 2.0 * u]),
        Box::new(|u| [1.2 + 4.0 * u, 0.1 + 2.0 * u]),
    ];
    for line in &lines {
        let n = 400;
        let plans: Vec<ThrowPlan> = (0..=n)
            .map(|k| th.plan(line(k as f64 / n as f64)).expect("plan"))
            .collect();
        for f in [
            |p: &ThrowPlan| p.duration,
            |p: &ThrowPlan| p.release_time,
            |p: &ThrowPlan| p.release_speed,
            |p: &ThrowPlan| p.release_angle,
        ] {
            let v: Vec<f64> = plans.iter().map(f).collect();
            let d1 = v
                .windows(2)
                .map(|w| (w[1] - w[0]).abs())
                .fold(0.0, f64::max);
            let d2 = v
                .windows(3)
                .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs())
                .fold(0.0, f64::max);
            // No jumps: steps of 0.5–1.1 cm move these by under 1 % (measured ≤ 0.5 %),
            // and second differences are far below first differences (a jump would
            // make them equal; measured ratio ≤ 0.02).
            let largest = v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            assert!(d1 < 0.01 * largest, "d1 {d1}");
            assert!(d2 < 0.05 * d1, "d2 {d2} d1 {d1}");
        }
    }
    // Farther goals are thrown faster, so they take less time.
    let a = th.plan([1.2, 1.1]).expect("plan");
    let b = th.plan([5.2, 1.1]).expect("plan");
    assert!(b.duration < a.duration && b.release_speed > a.release_speed);
}

// ---------------------------------------------------------------- examples

fn check_example(th: &mut Thrower, ex: &ExampleThrow) -> (f64, f64, f64) {
    let s = th.setup().clone();
    let model = th.model().clone();
    let n = model.dof();
    assert_eq!(n, 7);
    assert_eq!(ex.dof(), 7);
    let m = ex.len();
    assert_eq!(ex.joints.len(), m * n);
    assert_eq!(ex.cartesian.len(), m);
    // At rest at both ends, in Cartesian and joint space.
    for k in [0, m - 1] {
        assert_eq!(ex.cartesian_velocity[k], [0.0, 0.0]);
        let qd = ex.joint_velocity_of(k).expect("sample");
        assert!(qd.iter().all(|v| v.abs() < 1e-12), "{qd:?}");
    }
    // Every throw starts in the same configuration.
    assert_eq!(ex.joints_of(0).expect("first"), th.start_configuration());
    // Speed peaks at release: rising before, falling after, never above v0.
    let v0 = norm(ex.release_velocity);
    let kr = ex.release_sample();
    assert!(ex.times[kr] <= ex.release_time && ex.release_time < ex.times[kr + 1]);
    let speeds: Vec<f64> = ex.cartesian_velocity.iter().map(|v| norm(*v)).collect();
    for k in 0..m - 1 {
        if k < kr {
            assert!(speeds[k + 1] > speeds[k]);
        } else if k > kr {
            assert!(speeds[k + 1] < speeds[k]);
        }
    }
    let peak = speeds.iter().fold(0.0f64, |a, b| a.max(*b));
    assert!(peak <= v0 + 1e-12);
    assert!(peak > v0 * (1.0 - 1e-3), "peak {peak} v0 {v0}");
    // Positions and velocities of the samples are consistent (central differences,
    // error ~ Δt²/6 · jerk).
    for k in 1..m - 2 {
        let dt = ex.times[k + 1] - ex.times[k - 1];
        for a in 0..2 {
            let fd = (ex.cartesian[k + 1][a] - ex.cartesian[k - 1][a]) / dt;
            assert!(
                (fd - ex.cartesian_velocity[k][a]).abs() < 0.02,
                "sample {k}: {fd} vs {}",
                ex.cartesian_velocity[k][a]
            );
        }
    }
    // Joints: within limits; FK of the palm reproduces the Cartesian trajectory, in the
    // shoulder's vertical plane, and J q̇ its velocity.
    let mut state = model.new_state();
    let palm = model.point_index("palm").expect("palm");
    let y_plane = th.plane_to_base([0.0, 0.0])[1];
    let (mut worst_p, mut worst_v): (f64, f64) = (0.0, 0.0);
    for k in 0..m {
        let q = ex.joints_of(k).expect("sample");
        let qd = ex.joint_velocity_of(k).expect("sample");
        model.check_limits(q).expect("within the joint limits");
        model.forward(q, &mut state).expect("fk");
        let p = model.point_position(&state, palm).expect("palm");
        assert!((p.y - y_plane).abs() < 1e-9);
        let (pos, vel) = th.release_state_joint(q, qd).expect("state");
        worst_p = worst_p.max(dist(pos, ex.cartesian[k]));
        worst_v = worst_v.max(dist(vel, ex.cartesian_velocity[k]));
    }
    assert!(worst_p < 1e-6, "palm FK error {worst_p} m");
    assert!(worst_v < 1e-5, "palm velocity error {worst_v} m/s");
    assert!(ex.ik_residual < 1e-9);
    // The exact release state thrown from the joints hits; so does the Hermite
    // interpolation of the samples; the nearest sample alone does not.
    let (p, v) = th
        .release_state_joint(&ex.release_joints, &ex.release_joint_velocity)
        .expect("state");
    let exact = throw_error(&s, p, v, ex.goal);
    assert!(exact < 1e-6, "exact release {exact}");
    let (q, qd) = ex.joints_at(ex.release_time).expect("interpolate");
    let (p, v) = th.release_state_joint(&q, &qd).expect("state");
    let interpolated = throw_error(&s, p, v, ex.goal);
    assert!(interpolated < 1e-3, "interpolated release {interpolated}");
    let (p, v) = ex.cartesian_at(ex.release_time).expect("interpolate");
    assert!(throw_error(&s, p, v, ex.goal) < 1e-3);
    (exact, interpolated, worst_v)
}

#[test]
fn designed_examples_are_consistent() {
    let mut th = thrower();
    let goals = goal_grid(th.setup(), 0.5);
    let examples = th.design_many(&goals).expect("design");
    let (mut e_exact, mut e_interp, mut e_vel): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for ex in &examples {
        let (a, b, c) = check_example(&mut th, ex);
        e_exact = e_exact.max(a);
        e_interp = e_interp.max(b);
        e_vel = e_vel.max(c);
    }
    // Nearest-sample release for comparison (not interpolated).
    let s = th.setup().clone();
    let mut nearest: f64 = 0.0;
    for ex in &examples {
        let k = ex.release_sample();
        let k = if ex.release_time - ex.times[k] > ex.times[k + 1] - ex.release_time {
            k + 1
        } else {
            k
        };
        let (p, v) = th
            .release_state_joint(
                ex.joints_of(k).expect("sample"),
                ex.joint_velocity_of(k).expect("sample"),
            )
            .expect("state");
        nearest = nearest.max(throw_error(&s, p, v, ex.goal));
    }
    println!(
        "45 examples: worst throw error from the exact release state {e_exact:.2e} m, \
         Hermite-interpolated {e_interp:.2e} m, nearest sample {nearest:.3} m; \
         worst J q̇ − ẋ {e_vel:.2e} m/s"
    );
}

#[test]
fn joint_velocities_are_the_time_derivative_of_the_joints() {
    // q̇ from the implicit-function theorem against central differences of exactly
    // solved configurations at t ± h (error ~ h² q⃛ / 6).
    let mut th = thrower();
    let ex = th.design([3.2, 1.1]).expect("design");
    let plan = th.plan([3.2, 1.1]).expect("plan");
    let h = 1e-5;
    for &frac in &[0.1, 0.3, 0.5, 0.9] {
        let t = frac * ex.duration;
        let k = ex.times.partition_point(|&s| s <= t) - 1;
        let guess = ex.joints_of(k).expect("sample").to_vec();
        let (_, qd) = th.joint_state_at(&plan, t, &guess).expect("solve");
        let (qp, _) = th.joint_state_at(&plan, t + h, &guess).expect("solve");
        let (qm, _) = th.joint_state_at(&plan, t - h, &guess).expect("solve");
        for j in 0..7 {
            let fd = (qp[j] - qm[j]) / (2.0 * h);
            assert!(
                (fd - qd[j]).abs() < 1e-4,
                "t {t} joint {j}: {fd} vs {}",
                qd[j]
            );
        }
        // And the sampled trajectory agrees with the exact solve at sample times.
        let (q_exact, qd_exact) = th
            .joint_state_at(&plan, ex.times[k], &guess)
            .expect("solve");
        for j in 0..7 {
            assert!((q_exact[j] - guess[j]).abs() < 1e-10);
            assert!((qd_exact[j] - ex.joint_velocity_of(k).expect("sample")[j]).abs() < 1e-8);
        }
    }
}

#[test]
fn the_redundancy_resolution_is_a_local_minimum() {
    // q* = argmin ½ |q − q_p|² subject to palm(q) = x: configurations near q* that put
    // the palm at the same point (perturbed, then projected back by position-only IK
    // without posture) all cost more.
    let mut th = thrower();
    let model = th.model().clone();
    let posture = th.posture().to_vec();
    let palm = model.point_index("palm").expect("palm");
    let (link, offset) = (model.points()[palm].link, model.points()[palm].offset);
    let mut ik = robot_model::IkSolver::new(
        &model,
        robot_model::IkParams {
            position_tolerance: 1e-12,
            max_iterations: 500,
            ..robot_model::IkParams::default()
        },
    )
    .expect("solver");
    let cost = |q: &[f64]| -> f64 {
        0.5 * q
            .iter()
            .zip(&posture)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
    };
    let mut tried = 0;
    for goal in [[1.2, 0.1], [5.2, 2.1], [3.2, 1.1], [1.2, 2.1], [5.2, 0.1]] {
        let plan = th.plan(goal).expect("plan");
        let ex = th.design(goal).expect("design");
        for frac in [0.0, 0.2, 0.5, 0.7, 1.0] {
            let t = frac * ex.duration;
            let k = ex.times.partition_point(|&s| s <= t).saturating_sub(1);
            let guess = ex.joints_of(k).expect("sample").to_vec();
            let (q, _) = th.joint_state_at(&plan, t, &guess).expect("solve");
            let x = th.plane_to_base(plan.at(t).position);
            let target = robot_model::IkTarget::position(
                link,
                offset,
                nalgebra::Point3::new(x[0], x[1], x[2]),
            );
            let c0 = cost(&q);
            for i in 0..40 {
                // Deterministic perturbations of up to 0.05 rad per joint.
                let dq: Vec<f64> = (0..7)
                    .map(|j| 0.05 * ((i * 7 + j) as f64 * 2.399_963).sin())
                    .collect();
                let start: Vec<f64> = q.iter().zip(&dq).map(|(a, b)| a + b).collect();
                let sol = ik.solve(&model, &target, &start).expect("ik");
                if sol.converged {
                    tried += 1;
                    assert!(cost(&sol.q) >= c0 - 1e-12, "goal {goal:?} t {t}");
                }
            }
        }
    }
    assert!(tried > 500, "{tried}");
}

#[test]
fn design_is_deterministic_and_independent_of_threads() {
    let th = thrower();
    let goals = goal_grid(th.setup(), 1.0);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool")
        .install(|| th.design_many(&goals))
        .expect("design");
    let three = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .expect("pool")
        .install(|| th.design_many(&goals))
        .expect("design");
    assert_eq!(one, three);
    // Sequential designs with one thrower, in reverse order, agree too.
    let mut seq = th.clone();
    let mut rev: Vec<ExampleThrow> = goals
        .iter()
        .rev()
        .map(|g| seq.design(*g).expect("design"))
        .collect();
    rev.reverse();
    assert_eq!(one, rev);
}

#[test]
fn full_153_example_design() {
    let th = thrower();
    let goals = goal_grid(th.setup(), 0.25);
    let start = std::time::Instant::now();
    let examples = th.design_many(&goals).expect("design");
    let elapsed = start.elapsed();
    assert_eq!(examples.len(), 153);
    let range = |f: &dyn Fn(&ExampleThrow) -> f64| {
        examples
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            })
    };
    let dur = range(&|e| e.duration);
    let rel = range(&|e| e.release_time);
    let speed = range(&|e| norm(e.release_velocity));
    let samples = range(&|e| e.len() as f64);
    let residual = range(&|e| e.ik_residual);
    let model = th.model();
    let names = model.dof_names();
    let mut qmin = [f64::INFINITY; 7];
    let mut qmax = [f64::NEG_INFINITY; 7];
    let mut qdmax = [0.0f64; 7];
    for e in &examples {
        for k in 0..e.len() {
            for j in 0..7 {
                let (q, qd) = (e.joints[7 * k + j], e.joint_velocity[7 * k + j]);
                qmin[j] = qmin[j].min(q);
                qmax[j] = qmax[j].max(q);
                qdmax[j] = qdmax[j].max(qd.abs());
            }
        }
    }
    println!(
        "153 examples designed in {:.3} s ({} threads): durations {:.3}–{:.3} s, release \
         times {:.3}–{:.3} s, release speeds {:.2}–{:.2} m/s, {}–{} samples, IK residual ≤ {:.1e} m",
        elapsed.as_secs_f64(),
        rayon::current_num_threads(),
        dur.0,
        dur.1,
        rel.0,
        rel.1,
        speed.0,
        speed.1,
        samples.0,
        samples.1,
        residual.1
    );
    for j in 0..7 {
        let l = model.dof_limits(j).expect("limited");
        println!(
            "  {:14} {:7.1}…{:7.1}° (limits {:6.1}…{:6.1}°), |q̇| ≤ {:5.1} rad/s (URDF {:.0})",
            names[j],
            qmin[j].to_degrees(),
            qmax[j].to_degrees(),
            l.lower.to_degrees(),
            l.upper.to_degrees(),
            qdmax[j],
            l.velocity
        );
    }
    // Release times are shorter than durations; speeds in the range of human throws.
    assert!(examples.iter().all(|e| e.release_time < e.duration));
    assert!(speed.0 > 2.0 && speed.1 < 12.0);
}

// ---------------------------------------------------------------- errors

#[test]
fn invalid_input_is_an_error_not_a_panic() {
    let mut th = thrower();
    assert!(th.design([f64::NAN, 1.0]).is_err());
    assert!(th.design([-2.0, 1.0]).is_err()); // behind the arm
    assert!(th.release_state_joint(&[0.0; 6], &[0.0; 7]).is_err());
    assert!(th.release_state_joint(&[0.0; 7], &[0.0; 6]).is_err());
    assert!(th.release_state_joint(&[0.0; 7], &[f64::NAN; 7]).is_err());
    let ex = th.design([2.0, 1.0]).expect("design");
    assert!(ex.joints_at(-0.1).is_err());
    assert!(ex.joints_at(ex.duration + 1e-3).is_err());
    assert!(ex.cartesian_at(f64::NAN).is_err());
    assert!(ex.joints_at(ex.duration).is_ok());
    for bad in [
        ThrowSetup {
            radius: 0.0,
            ..ThrowSetup::default()
        },
        ThrowSetup {
            entry_angle: PI / 2.0,
            ..ThrowSetup::default()
        },
        ThrowSetup {
            area_max: [1.0, 2.1],
            ..ThrowSetup::default()
        },
        ThrowSetup {
            rate_hz: f64::INFINITY,
            ..ThrowSetup::default()
        },
        ThrowSetup {
            linear_length: -0.1,
            ..ThrowSetup::default()
        },
        ThrowSetup {
            follow_through_angle: 0.0,
            ..ThrowSetup::default()
        },
    ] {
        assert!(bad.validate().is_err());
        assert!(Thrower::from_urdf_file(ARM, bad).is_err());
    }
    // A swing too large for the arm: the start point is out of reach.
    let far = ThrowSetup {
        radius: 0.9,
        ..ThrowSetup::default()
    };
    assert!(Thrower::from_urdf_file(ARM, far).is_err());
    // A model without the palm and shoulder points.
    let urdf = r#"<robot name="r"><link name="a"/><link name="b"/>
        <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let model = robot_model::Model::from_urdf_str(urdf).expect("urdf");
    assert!(Thrower::new(model, ThrowSetup::default()).is_err());
}
