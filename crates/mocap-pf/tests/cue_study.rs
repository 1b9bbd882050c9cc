//! The 1-D cue study (§III-B, Fig. 1): the observation, the likelihoods' peaks, and the
//! qualitative finding the paper reports.

#![allow(clippy::unwrap_used)]

use mocap_pf::cue_study::{
    iterations_to_converge, run_study, Cue, CueStudyParams, LineObservation,
};
use mocap_pf::Error;

#[test]
fn the_observation_and_each_likelihood_peak_at_the_goal() {
    let p = CueStudyParams::default();
    let obs = LineObservation::new(&p).unwrap();
    // The square covers the pixels 285..=355 (centres within 320 ± 35).
    assert_eq!(obs.region.iter().filter(|&&v| v == 1.0).count(), 71);
    assert_eq!(
        (
            obs.region[284],
            obs.region[285],
            obs.region[355],
            obs.region[356]
        ),
        (0.0, 1.0, 1.0, 0.0)
    );
    // An edge pixel reads 1; 10 px away (5 σ) nothing is left.
    assert!((obs.gradient[285] - 1.0).abs() < 1e-12 && obs.gradient[295] < 1e-4);
    for cue in Cue::ALL {
        let at_goal = obs.ln_likelihood(cue, &p, 320.0);
        assert!(at_goal > -1e-9, "{cue:?}: {at_goal}");
        for d in [3.0, 10.0, 30.0] {
            assert!(
                obs.ln_likelihood(cue, &p, 320.0 + d) < at_goal - 1e-6,
                "{cue:?} at +{d}"
            );
        }
    }
    // Beyond the square's width the region cue is flat (no overlap), and beyond the
    // spread the edge cue is flat: the reason they fail from far away.
    let flat = |cue| obs.ln_likelihood(cue, &p, 420.0) - obs.ln_likelihood(cue, &p, 440.0);
    assert_eq!(flat(Cue::Region), 0.0);
    assert_eq!(flat(Cue::Edge), 0.0);
    assert!(flat(Cue::Distance) > 0.0);
}

#[test]
fn fig_1_edges_are_fastest_near_the_goal_and_distances_find_it_from_afar() {
    let p = CueStudyParams {
        runs: 10,
        ..CueStudyParams::default()
    };
    let pts = run_study(&p, &[10.0, 150.0], 11).unwrap();
    let [edge, region, distance] = pts[0].iterations;
    assert!(
        edge < region && edge < distance,
        "near: {:?}",
        pts[0].iterations
    );
    let [edge, _, distance] = pts[1].iterations;
    assert_eq!(edge, 100.0, "the edge cue cannot see a square 150 px away");
    assert!(
        distance < 60.0 && pts[1].failed[2] == 0.0,
        "far: {:?}",
        pts[1]
    );
    // Deterministic for a seed.
    assert_eq!(run_study(&p, &[10.0, 150.0], 11).unwrap(), pts);
}

#[test]
fn bad_settings_are_errors() {
    let obs = LineObservation::new(&CueStudyParams::default()).unwrap();
    let p = CueStudyParams {
        particles: 0,
        ..CueStudyParams::default()
    };
    assert!(matches!(
        iterations_to_converge(&p, &obs, Cue::Edge, 300.0, 1),
        Err(Error::Empty { .. })
    ));
    let p = CueStudyParams {
        omega_px: -1.0,
        ..CueStudyParams::default()
    };
    assert!(matches!(
        p.check(),
        Err(Error::InvalidParameter {
            name: "omega_px",
            ..
        })
    ));
    let p = CueStudyParams {
        goal_px: 1e6,
        ..CueStudyParams::default()
    };
    assert!(matches!(
        LineObservation::new(&p),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        run_study(&CueStudyParams::default(), &[f64::NAN], 1),
        Err(Error::NonFinite { .. })
    ));
}
