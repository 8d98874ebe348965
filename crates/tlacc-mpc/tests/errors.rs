//! Bad input gives typed errors; configuration round-trips through serde.

use tlacc_mpc::{
    ConfigError, CostWeights, LaneKind, LaneMpc, MpcConfig, MpcError, SolveStatus, State, Tlacc,
    TlaccConfig, fallback_accel, plan_cost,
};

const X0: [f64; 7] = [30.0, 20.0, 13.89, 12.89, 13.0, 0.0, 0.0];

#[test]
fn non_finite_states_are_rejected() {
    let mut mpc = LaneMpc::new(&MpcConfig::default(), LaneKind::Current).unwrap();
    for (index, bad) in [(0, f64::NAN), (2, f64::INFINITY), (6, f64::NEG_INFINITY)] {
        let mut x = X0;
        x[index] = bad;
        match mpc.solve(&State::from_array(x)) {
            Err(MpcError::NonFiniteState {
                index: i,
                name,
                value,
            }) => {
                assert_eq!(i, index);
                assert_eq!(name, tlacc_mpc::STATE_NAMES[index]);
                assert!(value.is_nan() == bad.is_nan());
            }
            other => panic!("expected NonFiniteState, got {other:?}"),
        }
    }
    // The solver stays usable after a rejected state.
    assert!(mpc.solve(&State::from_array(X0)).is_ok());

    let mut tlacc = Tlacc::new(&TlaccConfig::default()).unwrap();
    let mut bad = X0;
    bad[3] = f64::NAN;
    let err = tlacc
        .decide(&State::from_array(X0), &State::from_array(bad))
        .unwrap_err();
    assert!(matches!(err, MpcError::NonFiniteState { index: 3, .. }));
}

#[test]
fn bad_configs_are_rejected_at_construction() {
    let cases: Vec<(MpcConfig, ConfigError)> = vec![
        (
            MpcConfig {
                a_min: 1.0,
                a_max: 1.0,
                ..MpcConfig::default()
            },
            ConfigError::InvalidAccelBounds {
                a_min: 1.0,
                a_max: 1.0,
            },
        ),
        (
            MpcConfig {
                a_min: 3.0,
                a_max: -3.0,
                ..MpcConfig::default()
            },
            ConfigError::InvalidAccelBounds {
                a_min: 3.0,
                a_max: -3.0,
            },
        ),
        (
            MpcConfig {
                horizon: 0,
                ..MpcConfig::default()
            },
            ConfigError::ZeroHorizon,
        ),
        (
            MpcConfig {
                horizon: tlacc_mpc::MAX_HORIZON + 1,
                ..MpcConfig::default()
            },
            ConfigError::HorizonTooLong {
                got: tlacc_mpc::MAX_HORIZON + 1,
                max: tlacc_mpc::MAX_HORIZON,
            },
        ),
        (
            MpcConfig {
                ts: -0.1,
                ..MpcConfig::default()
            },
            ConfigError::NonPositiveTs(-0.1),
        ),
        (
            MpcConfig {
                weights: CostWeights {
                    w3: -0.72,
                    ..CostWeights::default()
                },
                ..MpcConfig::default()
            },
            ConfigError::Negative {
                field: "weights.w3",
                value: -0.72,
            },
        ),
        (
            MpcConfig {
                rho: -1.0,
                ..MpcConfig::default()
            },
            ConfigError::Negative {
                field: "rho",
                value: -1.0,
            },
        ),
        (
            MpcConfig {
                current_lane_w2: -0.4,
                ..MpcConfig::default()
            },
            ConfigError::Negative {
                field: "current_lane_w2",
                value: -0.4,
            },
        ),
    ];
    for (config, expected) in cases {
        assert_eq!(config.validate(), Err(expected.clone()));
        assert_eq!(
            LaneMpc::new(&config, LaneKind::Target).unwrap_err(),
            MpcError::Config(expected.clone())
        );
        let t = TlaccConfig {
            mpc: config,
            ..TlaccConfig::default()
        };
        assert_eq!(Tlacc::new(&t).unwrap_err(), MpcError::Config(expected));
    }

    let nan_weight = MpcConfig {
        weights: CostWeights {
            w1: f64::NAN,
            ..CostWeights::default()
        },
        ..MpcConfig::default()
    };
    assert!(matches!(
        nan_weight.validate(),
        Err(ConfigError::NonFinite {
            field: "weights.w1",
            ..
        })
    ));
    let bad_k = TlaccConfig {
        k_p: -0.1,
        ..TlaccConfig::default()
    };
    assert_eq!(
        bad_k.validate(),
        Err(ConfigError::Negative {
            field: "k_p",
            value: -0.1
        })
    );
    let mut bad_solver = MpcConfig::default();
    bad_solver.solver.max_iter = 0;
    assert_eq!(bad_solver.validate(), Err(ConfigError::ZeroMaxIter));
    bad_solver.solver.max_iter = 10;
    bad_solver.solver.tol_feas = 0.0;
    assert!(matches!(
        bad_solver.validate(),
        Err(ConfigError::NonPositiveTolerance { .. })
    ));
}

#[test]
fn error_messages_name_the_problem() {
    let err = MpcError::Config(ConfigError::InvalidAccelBounds {
        a_min: 1.0,
        a_max: 0.5,
    });
    let msg = err.to_string();
    assert!(msg.contains("a_min") && msg.contains("a_max"), "{msg}");
    let err = MpcError::SolveFailed {
        lane: LaneKind::Target,
        status: SolveStatus::MaxIterations,
        fallback_accel: -1.5,
    };
    assert!(err.to_string().contains("MaxIterations"));
    assert!(err.to_string().contains("target"));
    assert_eq!(err.fallback_accel(), Some(-1.5));
    assert_eq!(err.solve_status(), Some(SolveStatus::MaxIterations));
}

#[test]
fn solver_failure_is_a_typed_error_with_fallback() {
    // One iteration cannot reach the tolerances.
    let mut config = MpcConfig::default();
    config.solver.max_iter = 1;
    let mut mpc = LaneMpc::new(&config, LaneKind::Current).unwrap();
    let x = State::from_array([8.0, 20.0, 15.0, 10.0, 13.0, 0.0, 0.0]);
    match mpc.solve(&x) {
        Err(MpcError::SolveFailed {
            lane,
            status,
            fallback_accel: a,
        }) => {
            assert_eq!(lane, LaneKind::Current);
            assert_eq!(status, SolveStatus::MaxIterations);
            assert_eq!(a, fallback_accel(&x, &config));
        }
        other => panic!("expected SolveFailed, got {other:?}"),
    }
}

#[test]
fn fallback_brakes_safely() {
    let c = MpcConfig::default();
    // Inside the minimum gap: full braking.
    let s = State::from_array([4.0, 20.0, 10.0, 10.0, 10.0, 0.0, 0.0]);
    assert_eq!(fallback_accel(&s, &c), c.a_min);
    // Closing at 5 m/s with 25 m to spare: -25 / 50.
    let s = State::from_array([30.0, 20.0, 15.0, 10.0, 10.0, 0.0, 0.0]);
    assert!((fallback_accel(&s, &c) + 0.5).abs() < 1e-12);
    // Closing too fast to avoid: limited to a_min.
    let s = State::from_array([6.0, 20.0, 30.0, 0.0, 10.0, 0.0, 0.0]);
    assert_eq!(fallback_accel(&s, &c), c.a_min);
    // Opening gap: hold speed.
    let s = State::from_array([30.0, 20.0, 10.0, 12.0, 10.0, 1.0, 0.0]);
    assert_eq!(fallback_accel(&s, &c), 0.0);
    // No information: brake.
    let s = State::from_array([f64::NAN, 20.0, 10.0, 12.0, 10.0, 1.0, 0.0]);
    assert_eq!(fallback_accel(&s, &c), c.a_min);
}

#[test]
fn plan_cost_checks_its_inputs() {
    let c = MpcConfig::default();
    let x = State::from_array(X0);
    assert_eq!(
        plan_cost(&c, LaneKind::Current, &x, &[0.0; 4]),
        Err(MpcError::InputLength {
            got: 4,
            expected: 5
        })
    );
    assert!(matches!(
        plan_cost(&c, LaneKind::Current, &x, &[0.0, f64::NAN, 0.0, 0.0, 0.0]),
        Err(MpcError::NonFiniteInput { index: 1, .. })
    ));
    let j = plan_cost(&c, LaneKind::Current, &x, &[0.0; 5]).unwrap();
    assert!((j - 11.75).abs() < 1e-12);
}

#[test]
fn configs_round_trip_through_json() {
    let config = TlaccConfig::default();
    let json = serde_json::to_string(&config).unwrap();
    let back: TlaccConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(back, config);

    // Partial documents fill in defaults.
    let partial: TlaccConfig =
        serde_json::from_str(r#"{"k_p":0.2,"mpc":{"weights":{"w1":1.0},"cost_form":"quadratic"}}"#)
            .unwrap();
    assert_eq!(partial.k_p, 0.2);
    assert_eq!(partial.mpc.weights.w1, 1.0);
    assert_eq!(partial.mpc.weights.w2, 0.4);
    assert_eq!(partial.mpc.cost_form, tlacc_mpc::CostForm::Quadratic);

    // Typos are errors, not silently ignored.
    assert!(serde_json::from_str::<MpcConfig>(r#"{"horizn":5}"#).is_err());

    // Deserialised configs are validated when a controller is built.
    let bad: TlaccConfig = serde_json::from_str(r#"{"mpc":{"a_min":3.0,"a_max":2.0}}"#).unwrap();
    assert!(matches!(
        Tlacc::new(&bad),
        Err(MpcError::Config(ConfigError::InvalidAccelBounds { .. }))
    ));

    // The weights alone, as a reward would read them.
    let w: CostWeights = serde_json::from_str(r#"{"w4":0.25}"#).unwrap();
    assert_eq!(w.w4, 0.25);
    assert_eq!(w.d_safe, 25.0);
}

#[test]
fn absent_neighbours_are_far_vehicles() {
    let x = State::from_array(X0)
        .with_absent_preceding()
        .with_absent_following();
    assert_eq!(x.d_p, State::FAR_GAP);
    assert_eq!(x.d_f, State::FAR_GAP);
    assert_eq!(x.v_p, x.v_ego);
    assert_eq!(x.v_f, x.v_ego);
    // The far gaps stay constant over the horizon, so their term is the
    // same for every plan.
    let mut mpc = LaneMpc::new(&MpcConfig::default(), LaneKind::Target).unwrap();
    let plan = mpc.solve(&x).unwrap();
    let tracked = 5.0 * (0.5 + 0.4) * (State::FAR_GAP - 25.0);
    assert!((plan.cost - tracked).abs() <= 1e-6 * tracked);
}

#[test]
fn other_horizons_and_sampling_times_work() {
    for (horizon, ts) in [(1, 0.1), (2, 0.1), (3, 0.05), (10, 0.2), (20, 0.1)] {
        let config = MpcConfig {
            horizon,
            ts,
            ..MpcConfig::default()
        };
        for lane in [LaneKind::Current, LaneKind::Target] {
            let mut mpc = LaneMpc::new(&config, lane).unwrap();
            let x = State::from_array([12.0, 9.0, 14.0, 12.0, 15.0, 0.7, 0.0]);
            let plan = mpc.solve(&x).unwrap();
            assert_eq!(plan.u.len(), horizon);
            let j = plan_cost(&config, lane, &x, &plan.u).unwrap();
            assert!((j - plan.cost).abs() <= 1e-12 * j.max(1.0));
            assert!(
                (plan.solver_cost - j).abs() <= 1e-6 * j.max(1.0),
                "N={horizon}"
            );
        }
    }
    // N = 1: only the jerk of u(0) depends on the input, so u(0) = a(0).
    let config = MpcConfig {
        horizon: 1,
        ..MpcConfig::default()
    };
    let plan = LaneMpc::new(&config, LaneKind::Current)
        .unwrap()
        .solve(&State::from_array([12.0, 9.0, 14.0, 12.0, 15.0, 0.7, 0.0]))
        .unwrap();
    assert!((plan.u[0] - 0.7).abs() < 1e-6);
}

#[test]
fn controllers_can_move_between_threads() {
    // Evaluation code runs episodes in parallel; each worker owns its controller.
    fn assert_send<T: Send>() {}
    assert_send::<Tlacc>();
    assert_send::<LaneMpc>();
}
