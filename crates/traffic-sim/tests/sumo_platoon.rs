//! Cross-validation: SUMO 1.28 run live through [`SumoBackend`] against the embedded simulator and
//! SUMO's own recorded reference (`data/sumo_krauss_platoon.csv`, Krauss, sigma 0). The leader
//! follows its recorded speeds through `Backend::set_speed`, the four followers start from their
//! first rows and are driven by SUMO's Krauss; every follower must match at every step within
//! 1e-6 m and 1e-6 m/s.
#![cfg(feature = "sumo")]

use traffic_sim::Backend;
use traffic_sim::platoon::{PlatoonRow, platoon_config, replay, replay_on};
use traffic_sim::sumo::{SumoBackend, SumoOptions};

mod common;

use common::{input_of, reference};

/// Largest position, speed and gap differences, after checking that the rows line up.
fn max_errors(got: &[PlatoonRow], want: &[PlatoonRow]) -> (f64, f64, f64) {
    assert_eq!(got.len(), want.len());
    let (mut dx, mut dv, mut dg) = (0.0f64, 0.0f64, 0.0f64);
    for (g, w) in got.iter().zip(want) {
        assert_eq!((g.step, g.vehicle.as_str()), (w.step, w.vehicle.as_str()));
        assert_eq!(g.gap_to_leader_m.is_some(), w.gap_to_leader_m.is_some());
        dx = dx.max((g.pos_m - w.pos_m).abs());
        dv = dv.max((g.speed_mps - w.speed_mps).abs());
        if let (Some(a), Some(b)) = (g.gap_to_leader_m, w.gap_to_leader_m) {
            dg = dg.max((a - b).abs());
        }
    }
    (dx, dv, dg)
}

#[test]
fn live_sumo_platoon_matches_reference_and_embedded_within_1e_6() {
    let reference = reference();
    let input = input_of(&reference);
    let mut sumo = SumoBackend::launch(platoon_config(), &SumoOptions::default(), 1)
        .expect("SUMO launches (install it with scripts/install-sumo.sh)");
    assert_eq!(sumo.name(), "sumo");
    assert!(
        sumo.sumo_version().contains("1.28"),
        "{}",
        sumo.sumo_version()
    );
    let live = replay_on(&mut sumo, &input).expect("replay on SUMO");
    let embedded = replay(&input).expect("replay on the embedded simulator");

    let (dx, dv, dg) = max_errors(&live, &reference);
    assert!(dx < 1e-6, "SUMO vs reference: position error {dx}");
    assert!(dv < 1e-6, "SUMO vs reference: speed error {dv}");
    assert!(dg < 1e-6, "SUMO vs reference: gap error {dg}");
    let (dx, dv, dg) = max_errors(&live, &embedded);
    assert!(dx < 1e-6, "SUMO vs embedded: position error {dx}");
    assert!(dv < 1e-6, "SUMO vs embedded: speed error {dv}");
    assert!(dg < 1e-6, "SUMO vs embedded: gap error {dg}");
    // SUMO's accelerations are what the reference recorded as well.
    let da = live
        .iter()
        .zip(&reference)
        .map(|(g, w)| (g.accel_mps2 - w.accel_mps2).abs())
        .fold(0.0, f64::max);
    assert!(da < 1e-5, "acceleration error {da}");

    // A second run after `reset` (TraCI load) gives the same trajectories.
    let again = replay_on(&mut sumo, &input).expect("second replay on SUMO");
    assert_eq!(max_errors(&again, &live), (0.0, 0.0, 0.0));
}
