//! MPC solve times.
//!
//! * `mpc/lp_solve`: one current-lane LP solve from a new state (the states
//!   cycle through a fixed pool, so consecutive solves never repeat one).
//! * `mpc/tlacc_decide`: one TLACC decision that solves both lanes.
//! * `mpc/lp_solve_full_structure`, `mpc/lp_solve_literal`: the same solve
//!   without the sign-based linearisation and with none of the reductions,
//!   for the step-by-step record in BENCHMARKS.md.
//! * `mpc/qp_solve`: the quadratic variant, current lane.
//!
//! Run with `cargo bench --bench mpc`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use tlacc_mpc::{CostForm, Formulation, LaneKind, LaneMpc, MpcConfig, State, Tlacc, TlaccConfig};

/// A deterministic pool of urban car-following states: gaps 3-63 m, speeds
/// 5-20 m/s, accelerations -3 to 2 m/s^2 (xorshift, so no rand dependency).
fn states(n: usize, seed: u64) -> Vec<State> {
    let mut s = seed;
    let mut r = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            State::from_array([
                3.0 + 60.0 * r(),
                3.0 + 60.0 * r(),
                5.0 + 15.0 * r(),
                5.0 + 15.0 * r(),
                5.0 + 15.0 * r(),
                -3.0 + 5.0 * r(),
                0.0,
            ])
        })
        .collect()
}

fn lane_solve(c: &mut Criterion, id: &str, config: &MpcConfig) {
    let pool = states(256, 12345);
    let mut mpc = LaneMpc::new(config, LaneKind::Current).expect("valid config");
    let mut i = 0;
    c.bench_function(id, |b| {
        b.iter(|| {
            let x = &pool[i % pool.len()];
            i += 1;
            black_box(mpc.solve(black_box(x)).expect("solved"))
        })
    });
}

fn bench_mpc(c: &mut Criterion) {
    lane_solve(c, "mpc/lp_solve", &MpcConfig::default());

    let mut config = MpcConfig::default();
    config.formulation.linearize_known_signs = false;
    lane_solve(c, "mpc/lp_solve_full_structure", &config);

    let config = MpcConfig {
        formulation: Formulation::literal(),
        ..MpcConfig::default()
    };
    lane_solve(c, "mpc/lp_solve_literal", &config);

    let config = MpcConfig {
        cost_form: CostForm::Quadratic,
        ..MpcConfig::default()
    };
    lane_solve(c, "mpc/qp_solve", &config);

    let config = TlaccConfig::default();
    let mut tlacc = Tlacc::new(&config).expect("valid config");
    // Keep only pairs whose current-lane cost exceeds J_th, so that every
    // measured decision solves both lanes.
    let pairs: Vec<(State, State)> = states(512, 777)
        .chunks(2)
        .map(|p| (p[0], p[1]))
        .filter(|(xc, xt)| {
            tlacc
                .decide(xc, xt)
                .map(|d| d.cost_target.is_some())
                .unwrap_or(false)
        })
        .collect();
    assert!(pairs.len() > 200);
    let mut i = 0;
    c.bench_function("mpc/tlacc_decide", |b| {
        b.iter(|| {
            let (xc, xt) = &pairs[i % pairs.len()];
            i += 1;
            black_box(tlacc.decide(black_box(xc), black_box(xt)).expect("decided"))
        })
    });
}

criterion_group!(benches, bench_mpc);
criterion_main!(benches);
