//! The environment with SUMO's TraCI safety checks (`EnvConfig::safety`).
//!
//! Expectation, from how the checks are built: Krauss's safe speed lets a follower stop behind a
//! leader that brakes at up to its deceleration, and a lane change is carried out only into a
//! gap that both the ego and its new follower can hold. So even a driver that commands random
//! accelerations and asks for a lane change at every other step does not collide, while the same
//! driver without the checks does, at every density.
//!
//! The floors are loose on purpose. Without the checks the driver's mean command (-0.95 m/s²)
//! soon has it crawling while traffic passes at about 13 m/s in the other lane, into which it
//! jumps every other step: in an episode of up to two minutes with a vehicle every 5-20 s, a
//! change onto a passing vehicle is close to certain, so at least a quarter of 40 episodes must
//! end in a collision. With the checks, half the steps request a change and any moment with no
//! vehicle near the ego in the other lane allows one, so more than one carried-out change per
//! episode shows that the checks do not simply forbid changing.

use lanechange_eval::env::{Action, EnvConfig, LaneChangeEnv};
use traffic_sim::{EpisodeStatus, SafetyChecks};

/// A reckless driver: uniform accelerations over the whole range, a change request half the time
/// (xorshift, so that the test does not depend on a random-number crate's streams).
struct Reckless(u64);

impl Reckless {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn act(&mut self) -> Action {
        Action {
            accel: -4.5 + 7.1 * self.uniform(),
            change_lane: self.uniform() < 0.5,
        }
    }
}

/// Collisions and carried-out lane changes of the reckless driver over `episodes` episodes.
fn reckless_episodes(safety: SafetyChecks, density: f64, episodes: u64) -> (u64, u64) {
    let mut cfg = EnvConfig::default();
    cfg.sim.flow.rate = density;
    cfg.safety = safety;
    let mut env = LaneChangeEnv::new(cfg, 0).unwrap();
    let mut driver = Reckless(0x9e37_79b9_7f4a_7c15);
    let (mut collisions, mut changes) = (0, 0);
    for ep in 0..episodes {
        env.reset(1000 + ep).unwrap();
        loop {
            let s = env.step(driver.act()).unwrap();
            changes += u64::from(s.info.lane_changed);
            if matches!(s.info.status, EpisodeStatus::Collision(_)) {
                collisions += 1;
            }
            if s.terminated || s.truncated {
                break;
            }
        }
    }
    (collisions, changes)
}

#[test]
fn a_reckless_driver_never_collides_with_the_checks_on() {
    for density in [0.05, 0.11, 0.20] {
        let (collisions, changes) = reckless_episodes(SafetyChecks::on(), density, 40);
        assert_eq!(collisions, 0, "density {density}");
        // The checks must not simply forbid lane changes.
        assert!(changes > 40, "density {density}: {changes} lane changes");
    }
}

#[test]
fn the_same_driver_collides_without_them() {
    for density in [0.05, 0.11, 0.20] {
        let (collisions, _) = reckless_episodes(SafetyChecks::default(), density, 40);
        assert!(collisions >= 10, "density {density}: {collisions} of 40");
    }
}

#[test]
fn the_default_environment_has_the_checks_and_one_place_sets_them() {
    let cfg = EnvConfig::default();
    assert_eq!(cfg.safety, SafetyChecks::on());
    assert_eq!(cfg.sim_config().ego.safety, SafetyChecks::on());
    // Setting them inside `sim` as well would be overridden; it is refused with the field's name.
    let mut twice = cfg;
    twice.sim.ego.safety = SafetyChecks::on();
    let err = LaneChangeEnv::new(twice, 0).err().expect("refused");
    assert!(err.to_string().contains("sim.ego.safety"), "{err}");
}
