//! SUMO 1.28's Krauss (sigma = 0) against its own output: `data/sumo_krauss_platoon.csv` (a copy of
//! the shared reference, with its README beside it). The replay gets only the leader's rows and
//! each follower's first row, and must reproduce every follower at every step within 1e-6 m/s and
//! 1e-6 m.

use traffic_sim::platoon::{PlatoonRow, read_rows, replay};

mod common;

use common::{input_of, reference};

#[test]
fn reference_has_the_documented_shape() {
    let rows = reference();
    assert_eq!(rows.len(), 4500);
    assert_eq!(rows.iter().filter(|r| r.vehicle == "leader").count(), 900);
}

#[test]
fn krauss_reproduces_sumo_platoon_within_1e_6() {
    let reference = reference();
    let input = input_of(&reference);
    assert_eq!(input.len(), 900 + 4);
    let out = replay(&input).expect("replay succeeds");
    assert_eq!(out.len(), reference.len());
    let (mut max_dx, mut max_dv, mut max_dg) = (0.0f64, 0.0f64, 0.0f64);
    for (got, want) in out.iter().zip(&reference) {
        assert_eq!(
            (got.step, got.vehicle.as_str()),
            (want.step, want.vehicle.as_str())
        );
        max_dx = max_dx.max((got.pos_m - want.pos_m).abs());
        max_dv = max_dv.max((got.speed_mps - want.speed_mps).abs());
        if let (Some(g), Some(w)) = (got.gap_to_leader_m, want.gap_to_leader_m) {
            max_dg = max_dg.max((g - w).abs());
        }
        assert_eq!(
            got.gap_to_leader_m.is_some(),
            want.gap_to_leader_m.is_some()
        );
    }
    assert!(max_dx < 1e-6, "max position error {max_dx}");
    assert!(max_dv < 1e-6, "max speed error {max_dv}");
    assert!(max_dg < 1e-6, "max gap error {max_dg}");
}

#[test]
fn replay_brakes_at_decel_exactly_where_sumo_does() {
    // The README's 22 emergency-branch steps end at exactly -decel (max(1.2 d, b) = b there):
    // the replay must hit the bound in the same rows.
    let reference = reference();
    let out = replay(&input_of(&reference)).unwrap();
    let at_bound = |rows: &[PlatoonRow]| -> Vec<(u64, String)> {
        rows.iter()
            .filter(|r| r.vehicle != "leader" && (r.accel_mps2 + 4.5).abs() < 1e-6)
            .map(|r| (r.step, r.vehicle.clone()))
            .collect()
    };
    assert_eq!(at_bound(&reference).len(), 22);
    assert_eq!(at_bound(&out), at_bound(&reference));
}

#[test]
fn malformed_input_is_a_typed_error() {
    let bad = "step,time_s,vehicle,pos_m,speed_mps,accel_mps2,gap_to_leader_m,leader_profile_speed_mps\n1,0.1,leader,abc,15,0,,15\n";
    let err = read_rows(bad.as_bytes()).unwrap_err();
    assert!(err.to_string().contains("row 1"), "{err}");
    let no_leader = "step,time_s,vehicle,pos_m,speed_mps,accel_mps2,gap_to_leader_m,leader_profile_speed_mps\n1,0.1,f1,10,15,0,2.5,15\n";
    let rows = read_rows(no_leader.as_bytes()).unwrap();
    assert!(replay(&rows).unwrap_err().to_string().contains("no leader"));
}
