//! The probe's empty-road settling speed (`lanechange_eval::probe`), checked on TLACC, whose
//! cost has its minimum at the set speed: from 1 m/s below and above 13.89 m/s it must settle
//! within 0.1 m/s of it and stay there.

use lanechange_eval::controllers::TlaccController;
use lanechange_eval::env::EnvConfig;
use lanechange_eval::probe::{free_road_observation, settle};

#[test]
fn tlacc_settles_within_a_tenth_of_the_set_speed_on_the_empty_road() {
    let env = EnvConfig::default();
    let v_safe = env.reward.weights.v_safe;
    assert_eq!(v_safe, 13.89);
    let mut tlacc = TlaccController::new(&env).unwrap();
    for from in [12.89, 14.89] {
        let s = settle(&mut tlacc, &env, from, v_safe, 0.1).unwrap();
        // It started where it was put: the first step moves at most a_max dt (0.26 m/s) or
        // a_min dt (0.45 m/s) from the initial speed.
        assert!(
            (s.speeds[0] - from).abs() <= 0.45 + 1e-9,
            "{from}: {}",
            s.speeds[0]
        );
        // The road's 950 m at about 13.9 m/s take about 68 s; it is settled well before 10 s.
        assert!(s.speeds.len() > 600, "{}", s.speeds.len());
        let t = s.settle_time.expect("settles");
        assert!(t < 10.0, "from {from}: settled only after {t} s");
        assert!(
            (s.settled_speed - v_safe).abs() < 0.1,
            "{}",
            s.settled_speed
        );
        assert!(s.max_deviation_after(v_safe, 10.0, env.sim.dt) <= 0.1);
    }
}

#[test]
fn the_free_road_observation_has_no_neighbour_within_the_sensing_range() {
    let env = EnvConfig::default();
    let o = free_road_observation(&env, 14.89, 0.0).unwrap();
    assert_eq!(o.v_ego, 14.89);
    assert_eq!(o.a_ego, 0.0);
    // Absent neighbours read at the 200 m sensing range with the ego's speed.
    for gap in [o.d_p, o.d_f, o.d_tp, o.d_tf] {
        assert_eq!(gap, 200.0);
    }
    for v in [o.v_p, o.v_f, o.v_tp, o.v_tf] {
        assert_eq!(v, 14.89);
    }
}
