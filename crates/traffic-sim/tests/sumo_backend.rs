//! The SUMO backend against the `Backend` contract: discovery errors, the ego's kinematics,
//! sensing conventions, lane changes, collisions, determinism, and no orphaned SUMO process.
#![cfg(feature = "sumo")]

use std::time::{Duration, Instant};

use traffic_sim::sumo::{SumoBackend, SumoOptions};
use traffic_sim::{
    Backend, CollisionSide, Control, EgoEpisode, EpisodeStatus, ScenarioConfig, SimConfig,
    SimError, VehicleSpec,
};

fn launch(cfg: SimConfig, seed: u64) -> SumoBackend {
    SumoBackend::launch(cfg, &SumoOptions::default(), seed)
        .expect("SUMO launches (install it with scripts/install-sumo.sh)")
}

fn quiet() -> SimConfig {
    SimConfig {
        flow: traffic_sim::FlowConfig {
            rate: 0.0,
            ..Default::default()
        },
        ..SimConfig::default()
    }
}

#[test]
fn missing_binary_names_the_install_script() {
    let opts = SumoOptions {
        binary: Some("/nonexistent/sumo".into()),
        ..SumoOptions::default()
    };
    match SumoBackend::launch(SimConfig::default(), &opts, 1) {
        Err(SimError::SumoNotFound { hint }) => {
            assert!(hint.contains("scripts/install-sumo.sh"), "{hint}")
        }
        other => panic!("expected SumoNotFound, got {other:?}"),
    }
}

#[test]
fn a_silent_sumo_is_a_timeout_not_a_hang() {
    let dir = std::env::temp_dir().join(format!("fake-sumo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fake = dir.join("sumo");
    std::fs::write(&fake, "#!/bin/sh\nexec sleep 30\n").unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let opts = SumoOptions {
        binary: Some(fake),
        connect_timeout: Duration::from_millis(500),
        ..SumoOptions::default()
    };
    let t = Instant::now();
    let r = SumoBackend::launch(SimConfig::default(), &opts, 1);
    assert!(matches!(r, Err(SimError::Timeout(_))), "{r:?}");
    assert!(t.elapsed() < Duration::from_secs(10));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn drop_kills_sumo() {
    let sumo = launch(quiet(), 1);
    let pid = sumo.process_id();
    assert!(std::path::Path::new(&format!("/proc/{pid}")).exists());
    drop(sumo);
    // Killed and reaped: the process id no longer exists.
    assert!(!std::path::Path::new(&format!("/proc/{pid}")).exists());
}

#[test]
fn ego_integrates_acceleration_like_the_embedded_simulator() {
    let mut sumo = launch(quiet(), 3);
    let ego = sumo
        .add_vehicle(VehicleSpec {
            lane: 0,
            pos: 100.0,
            speed: 10.0,
            control: Control::Acceleration,
            speed_factor: None,
        })
        .unwrap();
    sumo.flush_insertions().unwrap();
    let s0 = sumo.vehicle(ego).unwrap();
    // Inserted unmoved where and how it was asked to be.
    assert_eq!((s0.lane, s0.pos, s0.speed), (0, 100.0, 10.0));
    assert_eq!(s0.control, Control::Acceleration);
    // Clipped to the ego bounds [-4.5, 2.6].
    assert_eq!(sumo.set_acceleration(ego, 5.0).unwrap(), 2.6);
    let (mut x, mut v) = (s0.pos, s0.speed);
    for k in 0..40 {
        let a = if k < 20 { 2.6 } else { -4.5 };
        sumo.set_acceleration(ego, a).unwrap();
        sumo.step().unwrap();
        // Semi-implicit Euler: v' = max(0, v + a dt), x' = x + v' dt.
        v = (v + a * 0.1f64).max(0.0);
        x += v * 0.1;
        let s = sumo.vehicle(ego).unwrap();
        assert!(
            (s.speed - v).abs() < 1e-9,
            "step {k}: speed {} vs {v}",
            s.speed
        );
        assert!((s.pos - x).abs() < 1e-6, "step {k}: pos {} vs {x}", s.pos);
    }
    // Above the speed limit too (speed mode 0 checks nothing).
    sumo.set_speed(ego, 20.0).unwrap();
    sumo.step().unwrap();
    assert!((sumo.vehicle(ego).unwrap().speed - 20.0).abs() < 1e-9);
}

#[test]
fn neighbours_are_bumper_gaps_in_every_lane() {
    let mut sumo = launch(quiet(), 3);
    let ego = sumo
        .add_vehicle(VehicleSpec {
            lane: 0,
            pos: 200.0,
            speed: 10.0,
            control: Control::Acceleration,
            speed_factor: None,
        })
        .unwrap();
    let model = |lane, pos| VehicleSpec {
        lane,
        pos,
        speed: 10.0,
        control: Control::Model,
        speed_factor: Some(10.0 / 13.89),
    };
    let lead = sumo.add_vehicle(model(0, 240.0)).unwrap();
    let back = sumo.add_vehicle(model(0, 150.0)).unwrap();
    let left_lead = sumo.add_vehicle(model(1, 260.0)).unwrap();
    let left_back = sumo.add_vehicle(model(1, 180.0)).unwrap();
    sumo.flush_insertions().unwrap();
    sumo.set_acceleration(ego, 0.0).unwrap();
    sumo.step().unwrap();
    let n = sumo.neighbours(ego).unwrap();
    let e = sumo.vehicle(ego).unwrap();
    let check = |got: &traffic_sim::Neighbour, id, ahead: bool, sumo: &mut SumoBackend| {
        let o = sumo.vehicle(id).unwrap();
        let gap = if ahead {
            o.pos - o.length - e.pos
        } else {
            e.pos - e.length - o.pos
        };
        assert_eq!(got.id, Some(id));
        assert!((got.gap - gap).abs() < 1e-9, "gap {} vs {gap}", got.gap);
        assert!((got.speed - o.speed).abs() < 1e-12);
    };
    assert_eq!(n.own.lane, 0);
    check(&n.own.leader, lead, true, &mut sumo);
    check(&n.own.follower, back, false, &mut sumo);
    let left = n.left.expect("a left lane");
    assert_eq!(left.lane, 1);
    check(&left.leader, left_lead, true, &mut sumo);
    check(&left.follower, left_back, false, &mut sumo);
    assert!(n.right.is_none());

    // An instantaneous lane change at the end of the next step; lane 0 then has nobody ahead
    // within range except `lead`, seen from lane 1 as the right leader.
    sumo.request_lane_change(ego, 1).unwrap();
    sumo.step().unwrap();
    let s = sumo.vehicle(ego).unwrap();
    assert_eq!(s.lane, 1);
    assert!((s.lateral - 1.5 * 3.2).abs() < 1e-12);
    let n = sumo.neighbours(ego).unwrap();
    assert_eq!(n.own.leader.id, Some(left_lead));
    assert_eq!(n.right.expect("a right lane").leader.id, Some(lead));
    // Absent neighbours follow sensing.rs: gap = range, speed = own speed, no id.
    assert!(n.left.is_none());
}

#[test]
fn running_into_the_leader_is_a_collision() {
    let mut sumo = launch(quiet(), 3);
    let ego = sumo
        .add_vehicle(VehicleSpec {
            lane: 0,
            pos: 100.0,
            speed: 15.0,
            control: Control::Speed,
            speed_factor: None,
        })
        .unwrap();
    let lead = sumo
        .add_vehicle(VehicleSpec {
            lane: 0,
            pos: 130.0,
            speed: 0.0,
            control: Control::Model,
            speed_factor: Some(0.01),
        })
        .unwrap();
    sumo.flush_insertions().unwrap();
    let mut found = None;
    for _ in 0..40 {
        sumo.set_speed(ego, 15.0).unwrap();
        sumo.step().unwrap();
        if let Some(c) = sumo.collisions().first() {
            found = Some(*c);
            break;
        }
    }
    let c = found.expect("a collision within 4 s");
    assert_eq!(
        (c.vehicle, c.other, c.side, c.lane),
        (ego, lead, CollisionSide::Leader, 0)
    );
    assert!(c.gap < 0.0, "overlap {}", c.gap);
    assert!((c.time - sumo.time()).abs() < 1e-9);
}

#[test]
fn ego_episode_on_sumo_is_deterministic_and_reports_steps_per_second() {
    let backend = launch(SimConfig::default(), 7);
    let mut ep = EgoEpisode::with_backend(backend, ScenarioConfig::default(), 7).unwrap();
    let run = |ep: &mut EgoEpisode<SumoBackend>| {
        let mut trace = Vec::new();
        let t = Instant::now();
        let mut steps = 0u32;
        loop {
            let n = ep.neighbours().unwrap();
            let e = ep.ego().unwrap();
            trace.push((e.pos, e.speed, e.lane, n.own.leader.gap, n.own.leader.id));
            let accel = if n.own.leader.gap < 15.0 { -3.0 } else { 0.5 };
            let status = ep.step(accel, None).unwrap();
            steps += 1;
            if status.is_over() {
                return (trace, status, steps as f64 / t.elapsed().as_secs_f64());
            }
        }
    };
    let start = ep.ego().unwrap();
    assert_eq!((start.lane, start.pos, start.speed), (0, 50.0, 13.89));
    // The placed leader, 30 m ahead, at 12.89 m/s.
    let n = ep.neighbours().unwrap();
    assert!((n.own.leader.gap - 30.0).abs() < 1e-9, "{:?}", n.own.leader);
    assert!((n.own.leader.speed - 12.89).abs() < 1e-9);
    let (first, status, rate) = run(&mut ep);
    assert!(matches!(
        status,
        EpisodeStatus::ReachedEnd | EpisodeStatus::TimeLimit
    ));
    eprintln!(
        "SUMO ego episode: {} steps at {rate:.0} steps/s ({status:?})",
        first.len()
    );
    ep.reset(7).unwrap();
    let (second, _, _) = run(&mut ep);
    assert_eq!(first, second, "same seed, same commands, same trajectory");
}
