//! The 11.75 optimum of the issue, derived by hand and checked three ways.

use tlacc_mpc::{LaneKind, LaneMpc, MpcConfig, State};

const X0: [f64; 7] = [30.0, 20.0, 13.89, 12.89, 13.0, 0.0, 0.0];

/// The current-lane cost written out from the paper's eq. (22) with its own
/// simulation loop, sharing nothing with the crate beyond the defaults:
/// w1 = 0.5, w2 = 0 (current lane), w3 = 0.72, w4 = 0.5, d_safe = 25,
/// v_safe = 13.89, d_min = 5, rho = 100, Ts = 0.1.
fn independent_cost(x0: [f64; 7], u: &[f64]) -> f64 {
    let ts = 0.1;
    let [mut dp, _df, mut v, vp, _vf, mut a, _j] = x0;
    let mut cost = 0.0;
    for &uk in u {
        // x(k+1) from x(k): gaps use the speed at k, the speed uses a(k).
        dp += ts * (vp - v);
        v += ts * a;
        let jerk = (uk - a) / ts;
        a = uk;
        cost += 0.5 * (dp - 25.0).abs()
            + 0.72 * (v - 13.89).abs()
            + 0.5 * jerk.abs()
            + 100.0 * (5.0 - dp).max(0.0);
    }
    cost
}

/// Derivation of J* = 11.75 for x0 = [30, 20, 13.89, 12.89, 13, 0, 0]:
///
/// With all inputs 0 the ego keeps v = 13.89 = v_safe and a = j = 0, so only
/// the gap term is non-zero. The leader is 1 m/s slower, so d_p falls by
/// Ts * 1 = 0.1 m per step: d_p(1..5) = 29.9, 29.8, 29.7, 29.6, 29.5, all
/// above d_min (no slack) and above d_safe. The cost is therefore
/// 0.5 * (4.9 + 4.8 + 4.7 + 4.6 + 4.5) = 0.5 * 23.5 = 11.75.
///
/// No plan is cheaper. v(k) = 13.89 + Ts * sum_{i <= k-2} u(i), so
/// d_p(k) moves by -Ts^2 * max(0, k - 2 - i) per unit of u(i); summed over
/// k = 3..5 and all i that is 0.01 * (1 + 3 + 6) = 0.1 m per unit of
/// max |u|, and since |.| is 1-Lipschitz the gap term can fall by at most
/// 0.5 * 0.1 = 0.05 max |u|. The jerk term alone costs
/// 0.5 / Ts * sum_k |u(k) - u(k-1)| >= 5 max_k |u(k)| (telescoping from
/// u(-1) = a(0) = 0), while the speed and slack terms are >= 0, their value
/// at U = 0. So J(U) - J(0) >= (5 - 0.05) max |u| > 0 for every U != 0:
/// U = 0 is the unique optimum and J* = 11.75 exactly.
#[test]
fn optimum_is_11_75() {
    let x0 = State::from_array(X0);
    let config = MpcConfig::default();
    let mut mpc = LaneMpc::new(&config, LaneKind::Current).unwrap();
    let plan = mpc.solve(&x0).unwrap();

    let exact = 11.75;
    // The hand derivation evaluated by the independent simulation.
    assert!((independent_cost(X0, &[0.0; 5]) - exact).abs() < 1e-12);

    // 1. The reported cost and the solver's objective.
    let rel = |j: f64| (j - exact).abs() / exact;
    assert!(rel(plan.cost) <= 1e-6, "cost {}", plan.cost);
    assert!(
        rel(plan.solver_cost) <= 1e-6,
        "solver cost {}",
        plan.solver_cost
    );

    // 2. Forward simulation of the returned plan, independently of the crate.
    let j_sim = independent_cost(X0, &plan.u);
    assert!(rel(j_sim) <= 1e-6, "simulated {j_sim}");
    assert!((j_sim - plan.cost).abs() <= 1e-12 * exact);
    // A feasible plan cannot beat the optimum.
    assert!(j_sim >= exact - 1e-12);
    // And the plan is the derived one, U = 0, to solver accuracy.
    for &u in &plan.u {
        assert!(u.abs() < 1e-6, "plan {:?}", plan.u);
    }

    // 3. Perturbation: no feasible neighbour is cheaper.
    let (lo, hi) = (config.a_min, config.a_max);
    let mut directions: Vec<[f64; 5]> = Vec::new();
    for i in 0..5 {
        let mut e = [0.0; 5];
        e[i] = 1.0;
        directions.push(e);
        e[i] = -1.0;
        directions.push(e);
    }
    // A few mixed directions, including the "accelerate to close the gap" one.
    directions.push([1.0, 1.0, 1.0, 1.0, 1.0]);
    directions.push([-1.0, -1.0, -1.0, -1.0, -1.0]);
    directions.push([1.0, 0.5, 0.0, -0.5, -1.0]);
    directions.push([0.3, -0.2, 0.7, 0.1, -0.4]);
    for d in &directions {
        for step in [1e-4, 1e-3, 1e-2, 0.1, 1.0] {
            let u: Vec<f64> = plan
                .u
                .iter()
                .zip(d)
                .map(|(u, d)| (u + step * d).clamp(lo, hi))
                .collect();
            let j = independent_cost(X0, &u);
            assert!(
                j >= j_sim - 1e-9,
                "direction {d:?} step {step}: {j} < {j_sim}"
            );
        }
    }
}

#[test]
fn solve_is_repeatable_after_other_states() {
    // The solver is reused with in-place updates; an intervening solve must
    // not leak into the next one.
    let mut mpc = LaneMpc::new(&MpcConfig::default(), LaneKind::Current).unwrap();
    let first = mpc.solve(&State::from_array(X0)).unwrap();
    mpc.solve(&State::from_array([4.0, 2.0, 20.0, 8.0, 25.0, -2.0, 3.0]))
        .unwrap();
    mpc.solve(&State::from_array([900.0, 900.0, 2.0, 30.0, 1.0, 2.5, 0.0]))
        .unwrap();
    let again = mpc.solve(&State::from_array(X0)).unwrap();
    assert!((first.cost - again.cost).abs() <= 1e-9);
}
