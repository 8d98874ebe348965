//! The prefilled warm-up (`Simulation::prefill` + a short simulated settle) leaves the same traffic
//! as simulating the whole warm-up, checked on statistics over many seeds and against the
//! free-flow count derived by hand.

use traffic_sim::{FlowConfig, SimConfig, Simulation};

#[derive(Default, Debug)]
struct Stats {
    count: f64,
    speed: f64,
    right_lane: f64,
    near_start: f64,
    runs: f64,
}

impl Stats {
    fn add(&mut self, sim: &Simulation) {
        let n = sim.vehicle_count() as f64;
        self.count += n;
        self.speed += sim.vehicles().map(|v| v.speed).sum::<f64>() / n.max(1.0);
        self.right_lane += sim.vehicles().filter(|v| v.lane == 0).count() as f64 / n.max(1.0);
        self.near_start += sim.vehicles().filter(|v| v.pos < 200.0).count() as f64;
        self.runs += 1.0;
    }
    fn mean(&self) -> [f64; 4] {
        [
            self.count / self.runs,
            self.speed / self.runs,
            self.right_lane / self.runs,
            self.near_start / self.runs,
        ]
    }
}

fn compare(rate: f64) -> ([f64; 4], [f64; 4]) {
    let cfg = SimConfig {
        flow: FlowConfig {
            rate,
            ..FlowConfig::default()
        },
        ..SimConfig::default()
    };
    let mut sim = Simulation::new(cfg, 0).unwrap();
    let (mut full, mut pre) = (Stats::default(), Stats::default());
    for seed in 0..1000u64 {
        sim.reset(seed);
        for _ in 0..800 {
            sim.step();
        }
        full.add(&sim);
        // A different seed for the prefill: the two are compared as distributions.
        sim.reset(seed + 1_000_000);
        sim.prefill(70.0).unwrap();
        for _ in 0..100 {
            sim.step();
        }
        pre.add(&sim);
    }
    (full.mean(), pre.mean())
}

#[test]
fn prefill_matches_simulated_warm_up() {
    for rate in [0.05, 0.11, 0.20] {
        let (full, pre) = compare(rate);
        println!("rate {rate}: full {full:?} prefill {pre:?}");
        // By hand: in free flow a vehicle stays L / v_d on the road, so the mean count is
        // q * L * E[1 / v_d] ~= q * 1000 / 13.89 * 1.01 (speed factor N(1, 0.1)), less the
        // few still blocked at the start.
        let expected = rate * 1000.0 / 13.89 * 1.01;
        for (what, s) in [("full", full), ("prefill", pre)] {
            assert!(
                (s[0] - expected).abs() < 0.1 * expected,
                "{what} count {} vs {expected}",
                s[0]
            );
        }
        assert!((full[0] - pre[0]).abs() < 0.05 * full[0], "count");
        assert!((full[1] - pre[1]).abs() < 0.01 * full[1], "mean speed");
        assert!((full[2] - pre[2]).abs() < 0.05, "share in the right lane");
        assert!(
            (full[3] - pre[3]).abs() < 0.1 * full[3] + 0.1,
            "vehicles near the start"
        );
    }
}

#[test]
fn prefill_rejects_bad_input() {
    let mut sim = Simulation::new(SimConfig::default(), 1).unwrap();
    assert!(sim.prefill(f64::NAN).is_err());
    assert!(sim.prefill(-1.0).is_err());
    sim.prefill(70.0).unwrap();
    assert!(sim.vehicle_count() > 0);
    // A second fill on a road that has traffic is refused rather than overlapping it.
    assert!(sim.prefill(70.0).is_err());
    // The filled road is consistent: sorted lanes, no overlaps, all on the road.
    for lane in 0..2 {
        let vs: Vec<_> = sim.lane_vehicles(lane).unwrap().collect();
        for w in vs.windows(2) {
            assert!(w[0].pos - w[0].length - w[1].pos >= 2.5 - 1e-9, "{w:?}");
        }
        assert!(vs.iter().all(|v| v.pos >= v.length && v.pos < 1000.0));
    }
}
