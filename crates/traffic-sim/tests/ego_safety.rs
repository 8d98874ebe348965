//! SUMO-style safety checks on externally controlled vehicles (`EgoConfig::safety`).
//!
//! Speed: in SUMO's reference platoon (`data/sumo_krauss_platoon.csv`, Krauss, sigma 0) the first
//! follower `f1` is driven by SUMO's Krauss: `v' = min(vsafe, v + a dt, 16.67)` (README step 4).
//! An ego put in its place that commands `min(v + a dt, 16.67)` at every step, with the safe-speed
//! check on, must therefore drive exactly as `f1` did; without the check it runs into the
//! leader.
//!
//! Lane changes: the expectations are worked out by hand in each test from Krauss's stop speed.

use traffic_sim::platoon::{PlatoonRow, platoon_config};
use traffic_sim::{
    Backend, Control, EgoConfig, LaneChangeConfig, RoadConfig, SafetyChecks, SimConfig, Simulation,
    VehicleSpec,
};

mod common;

/// What the ego in `f1`'s place did: per step, its speed and whether it collided.
struct EgoRun {
    speeds: Vec<(u64, f64)>,
    first_collision: Option<u64>,
}

fn with_safety(mut cfg: SimConfig, safety: SafetyChecks) -> SimConfig {
    cfg.ego.safety = safety;
    cfg
}

/// The leader replays its recorded speeds; the ego starts from `f1`'s first row and asks for
/// full acceleration up to the lane limit (16.67 m/s) at every step.
fn drive_f1_as_ego<B: Backend + ?Sized>(sim: &mut B, reference: &[PlatoonRow]) -> EgoRun {
    let rows_of = |name: &str| -> Vec<&PlatoonRow> {
        let mut r: Vec<&PlatoonRow> = reference.iter().filter(|r| r.vehicle == name).collect();
        r.sort_by_key(|r| r.step);
        r
    };
    let leader_rows = rows_of("leader");
    let f1 = rows_of("f1");
    sim.reset(0).unwrap();
    let spec = |r: &PlatoonRow| VehicleSpec {
        lane: 0,
        pos: r.pos_m,
        speed: r.speed_mps,
        control: Control::Speed,
        speed_factor: Some(1.0),
    };
    let leader = sim.add_vehicle(spec(leader_rows[0])).unwrap();
    let ego = sim.add_vehicle(spec(f1[0])).unwrap();
    sim.flush_insertions().unwrap();
    let a = sim.config().traffic.accel;
    let dt = sim.config().dt;
    let mut run = EgoRun {
        speeds: Vec::new(),
        first_collision: None,
    };
    for lr in &leader_rows[1..] {
        let v = sim.vehicle(ego).unwrap().speed;
        sim.set_speed(leader, lr.speed_mps).unwrap();
        sim.set_speed(ego, (v + a * dt).min(16.67)).unwrap();
        sim.step().unwrap();
        if run.first_collision.is_none() && !sim.collisions().is_empty() {
            run.first_collision = Some(lr.step);
        }
        run.speeds.push((lr.step, sim.vehicle(ego).unwrap().speed));
    }
    run
}

/// Largest speed difference between the ego and the reference `f1`, step by step.
fn max_speed_error(run: &EgoRun, reference: &[PlatoonRow]) -> f64 {
    run.speeds
        .iter()
        .map(|&(step, v)| {
            let want = reference
                .iter()
                .find(|r| r.vehicle == "f1" && r.step == step)
                .expect("f1 has a row at every step");
            (v - want.speed_mps).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn safe_speed_check_makes_a_full_throttle_ego_drive_like_sumo_krauss() {
    let reference = common::reference();
    let cfg = with_safety(
        platoon_config(),
        SafetyChecks {
            safe_speed: true,
            safe_lane_change: false,
        },
    );
    let mut sim = Simulation::new(cfg, 0).unwrap();
    let run = drive_f1_as_ego(&mut sim, &reference);
    assert_eq!(run.first_collision, None);
    assert_eq!(run.speeds.len(), 899);
    let err = max_speed_error(&run, &reference);
    assert!(err < 1e-9, "ego vs SUMO's f1: speed error {err}");
}

#[test]
fn without_the_check_the_same_commands_run_into_the_leader() {
    let reference = common::reference();
    let mut sim = Simulation::new(platoon_config(), 0).unwrap();
    let run = drive_f1_as_ego(&mut sim, &reference);
    // The leader holds 15 m/s until t = 20 s; the ego starts 20 m behind it at 15 m/s, reaches
    // 16.67 m/s after 0.64 s (gaining 0.54 m) and then closes at 1.67 m/s: the gap is gone at
    // t = 0.64 + 19.46 / 1.67 = 12.3 s, with one step of rounding either way.
    let step = run.first_collision.expect("the unchecked ego collides");
    assert!((122..=125).contains(&step), "collision at step {step}");
}

/// Two lanes, no inflow, no traffic lane changes.
fn two_lanes(safety: SafetyChecks) -> SimConfig {
    SimConfig {
        road: RoadConfig {
            lanes: 2,
            ..RoadConfig::default()
        },
        lane_change: LaneChangeConfig {
            enabled: false,
            ..LaneChangeConfig::default()
        },
        flow: traffic_sim::FlowConfig {
            rate: 0.0,
            ..Default::default()
        },
        ego: EgoConfig {
            safety,
            ..EgoConfig::default()
        },
        ..SimConfig::default()
    }
}

/// The ego at 100 m in lane 0 doing 15 m/s, one traffic vehicle in lane 1, and a change request;
/// returns the ego's lane after the step.
fn change_next_to<B: Backend + ?Sized>(sim: &mut B, other_pos: f64, other_speed: f64) -> usize {
    sim.reset(0).unwrap();
    let ego = sim
        .add_vehicle(VehicleSpec {
            lane: 0,
            pos: 100.0,
            speed: 15.0,
            control: Control::Speed,
            speed_factor: Some(1.0),
        })
        .unwrap();
    sim.add_vehicle(VehicleSpec {
        lane: 1,
        pos: other_pos,
        speed: other_speed,
        control: Control::Model,
        speed_factor: Some(2.0),
    })
    .unwrap();
    sim.flush_insertions().unwrap();
    sim.set_speed(ego, 15.0).unwrap();
    sim.request_lane_change(ego, 1).unwrap();
    sim.step().unwrap();
    sim.vehicle(ego).unwrap().lane
}

/// [`change_next_to`] on the embedded simulator, with the count of refused requests.
fn lane_change_case(safety: SafetyChecks, other_pos: f64, other_speed: f64) -> (usize, u64) {
    let mut sim = Simulation::new(two_lanes(safety), 0).unwrap();
    let lane = change_next_to(&mut sim, other_pos, other_speed);
    (lane, sim.stats().refused_lane_changes)
}

const CHECKED: SafetyChecks = SafetyChecks {
    safe_speed: false,
    safe_lane_change: true,
};

#[test]
fn lane_change_in_front_of_a_close_fast_follower_is_refused() {
    // After the step the ego's front is at 101.5, its rear at 96.5; the follower (20.26 m/s after
    // free acceleration, front at about 94.0) has a net gap of about 2.5 - 2.5 = 0 m plus the
    // ego's brake gap at 15 m/s (n = 33: 0.1 (33 * 15 - 0.45 * 33 * 34 / 2) = 24.26 m): its stop
    // speed over 24.26 m with tau = 1 s (v + v² / 9 = 24.26) is about 11 m/s, far below
    // 20 - 0.45, so the change is unsafe.
    assert_eq!(lane_change_case(CHECKED, 92.0, 20.0), (0, 1));
    // Without the check the change happens.
    assert_eq!(
        lane_change_case(SafetyChecks::default(), 92.0, 20.0),
        (1, 0)
    );
}

#[test]
fn lane_change_behind_a_close_slow_leader_is_refused() {
    // After the step the new leader's rear (10.26 m/s, front at about 109.0) is about 2.5 m
    // ahead of the ego's front at 101.5 (net gap about 0): the ego at 15 m/s would need to brake
    // far harder than 4.5 m/s².
    assert_eq!(lane_change_case(CHECKED, 108.0, 10.0), (0, 1));
}

#[test]
fn regression_a_stopped_ego_may_not_change_onto_a_vehicle_beside_it() {
    // The first version tested only the braking the change would need; from standstill every
    // safe speed clamps to 0 >= 0 - 0.45, so a stopped ego was let into a vehicle beside it.
    let cfg = two_lanes(CHECKED);
    let mut sim = Simulation::new(cfg, 0).unwrap();
    let ego = sim
        .add_vehicle(VehicleSpec {
            lane: 0,
            pos: 100.0,
            speed: 0.0,
            control: Control::Speed,
            speed_factor: Some(1.0),
        })
        .unwrap();
    // Front 2 m ahead of the ego's front, so its rear overlaps the ego.
    sim.add_vehicle(VehicleSpec {
        lane: 1,
        pos: 102.0,
        speed: 0.0,
        control: Control::Speed,
        speed_factor: Some(1.0),
    })
    .unwrap();
    sim.set_speed(ego, 0.0).unwrap();
    sim.request_lane_change(ego, 1).unwrap();
    sim.step();
    assert_eq!(sim.vehicle(ego).unwrap().lane, 0);
    assert!(sim.collisions().is_empty());
}

#[test]
fn lane_change_into_a_wide_gap_is_carried_out() {
    // A follower 35 m behind the ego's rear after the step, at 15 m/s: net gap 32.5 m plus the
    // brake gap 24.26 m; v + v² / 9 = 56.8 gives a stop speed of about 18.5 m/s, above 15 - 0.45,
    // so the change is safe.
    assert_eq!(lane_change_case(CHECKED, 60.0, 15.0), (1, 0));
}

#[test]
fn safety_checks_deserialise_only_whole_and_default_off() {
    let cfg: SimConfig = serde_json::from_str(
        r#"{"ego": {"safety": {"safe_speed": true, "safe_lane_change": false}}}"#,
    )
    .unwrap();
    assert!(cfg.ego.safety.safe_speed);
    assert!(!cfg.ego.safety.safe_lane_change);
    // Half a setting would leave the other half to a default that differs between the simulator
    // (off) and the environment (on): refused, naming the missing field.
    let err = serde_json::from_str::<SimConfig>(r#"{"ego": {"safety": {"safe_speed": true}}}"#)
        .unwrap_err();
    assert!(err.to_string().contains("safe_lane_change"), "{err}");
    assert_eq!(SimConfig::default().ego.safety, SafetyChecks::default());
    assert_eq!(SafetyChecks::on().sumo_speed_mode(), 1);
    assert_eq!(SafetyChecks::on().sumo_lane_change_mode(), 768);
    assert_eq!(SafetyChecks::default().sumo_speed_mode(), 0);
    assert_eq!(SafetyChecks::default().sumo_lane_change_mode(), 0);
}
