//! Running episodes: one controller on one seeded episode, and many episodes spread over threads
//! with the same seeds for every controller (the same traffic for everyone).

use std::time::Instant;

use crate::controllers::Controller;
use crate::env::{EnvConfig, LaneChangeEnv};
use crate::error::{EvalError, Result, invalid};
use crate::keys::Density;
use crate::record::{EpisodeResult, StepRecord};

/// The seed of evaluation episode `index` at flow `density` under `base_seed`. Evaluation seeds
/// live in a range training never uses (training seeds are below 2^40).
pub fn episode_seed(base_seed: u64, density: f64, index: usize) -> u64 {
    let d = (density * 1000.0).round() as u64;
    // Wrapping: any `--seed` is valid (a large one must not overflow), and for the seeds in use
    // nothing wraps, so they are unchanged.
    (1u64 << 40)
        .wrapping_add(base_seed.wrapping_mul(1_000_000_007))
        .wrapping_add(d.wrapping_mul(1_000_000))
        .wrapping_add(index as u64)
}

/// Runs one episode of `ctrl` from `seed` to its end (collision, road end or time limit).
pub fn run_episode(
    env: &mut LaneChangeEnv,
    ctrl: &mut dyn Controller,
    seed: u64,
    record: bool,
) -> Result<EpisodeResult> {
    let mut obs = env.reset(seed)?;
    ctrl.reset();
    let mut trace = record.then(Vec::new);
    let mut decision_ns = Vec::with_capacity(1024);
    let (mut total, mut speed_sum, mut steps, mut changes) = (0.0, 0.0, 0usize, 0usize);
    let mut terms = crate::reward::TermSums::default();
    let (mut jerk_sq, mut cap_interventions) = (0.0, 0usize);
    let (mut last_change, mut min_interval): (Option<f64>, Option<f64>) = (None, None);
    let (collided, truncated) = loop {
        let t0 = Instant::now();
        let action = ctrl.act(&obs)?;
        let elapsed = t0.elapsed().as_nanos() as u64;
        if ctrl.decided() {
            decision_ns.push(elapsed);
        }
        let step = env.step(action)?;
        obs = step.obs;
        total += step.reward;
        terms.add(&step.info.terms);
        speed_sum += obs.v_ego;
        steps += 1;
        changes += usize::from(step.info.lane_changed);
        jerk_sq += obs.jerk * obs.jerk;
        cap_interventions += usize::from(step.info.cap_intervened);
        if step.info.lane_changed {
            if let Some(prev) = last_change {
                let gap = step.info.time - prev;
                min_interval = Some(min_interval.map_or(gap, |m: f64| m.min(gap)));
            }
            last_change = Some(step.info.time);
        }
        if let Some(tr) = trace.as_mut() {
            let ego = env.episode().ego()?;
            tr.push(StepRecord {
                t: step.info.time,
                x: ego.pos,
                lane: ego.lane,
                lateral: ego.lateral,
                speed: ego.speed,
                accel: ego.accel,
                jerk: ego.jerk,
                gap_leader: obs.d_p,
                reward: step.reward,
                lane_change: step.info.lane_changed,
            });
        }
        if step.terminated || step.truncated {
            break (
                matches!(step.info.status, traffic_sim::EpisodeStatus::Collision(_)),
                step.truncated,
            );
        }
    };
    let passed_leader = env.passed_initial_leader()?;
    Ok(EpisodeResult {
        controller: ctrl.kind().into(),
        density: Density::new(env.config().sim.flow.rate)?,
        seed,
        steps,
        total_reward: total,
        avg_speed: speed_sum / steps.max(1) as f64,
        lane_changes: changes,
        collided,
        truncated,
        passed_leader,
        jerk_rms: (jerk_sq / steps.max(1) as f64).sqrt(),
        cap_interventions,
        min_lane_change_interval_s: min_interval,
        checkpoint: None,
        terms,
        decision_ns,
        trace,
    })
}

/// Runs the episodes of `seeds` with controllers made by `make` (one per thread) on up to
/// `threads` threads. Results come back in the order of `seeds`. An episode whose backend process
/// fails ([`traffic_sim::SimError::is_backend_failure`]) is replayed once on a new backend.
pub fn run_episodes<F>(
    env_cfg: &EnvConfig,
    make: &F,
    seeds: &[u64],
    threads: usize,
) -> Result<Vec<EpisodeResult>>
where
    F: Fn() -> Result<Box<dyn Controller>> + Sync,
{
    if threads == 0 {
        return Err(invalid("threads", "must be at least 1"));
    }
    env_cfg.validate()?;
    let chunk = seeds.len().div_ceil(threads).max(1);
    let parts: Vec<Result<Vec<EpisodeResult>>> = std::thread::scope(|s| {
        let handles: Vec<_> = seeds
            .chunks(chunk)
            .map(|part| {
                s.spawn(move || -> Result<Vec<EpisodeResult>> {
                    let mut ctrl = make()?;
                    let mut env = LaneChangeEnv::new(*env_cfg, part[0])?;
                    let mut out = Vec::with_capacity(part.len());
                    for &seed in part {
                        let r = match run_episode(&mut env, ctrl.as_mut(), seed, false) {
                            // A crashed SUMO loses the episode, not the run: a new backend
                            // replays it from its seed (same seed, same traffic), once.
                            Err(EvalError::Sim(e)) if e.is_backend_failure() => {
                                env = LaneChangeEnv::new(*env_cfg, seed)?;
                                run_episode(&mut env, ctrl.as_mut(), seed, false)?
                            }
                            r => r?,
                        };
                        out.push(r);
                    }
                    Ok(out)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(invalid("worker", "an evaluation thread panicked")))
            })
            .collect()
    });
    let mut out = Vec::with_capacity(seeds.len());
    for p in parts {
        out.extend(p?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regression_episode_seed_does_not_overflow_for_a_large_seed() {
        // By hand: 2^40 + 2024 * 1_000_000_007 + 110 * 1_000_000 + 0.
        assert_eq!(
            episode_seed(2024, 0.11, 0),
            (1u64 << 40) + 2024 * 1_000_000_007 + 110_000_000
        );
        let a = episode_seed(u64::MAX, 0.11, 7);
        assert_ne!(a, episode_seed(u64::MAX, 0.11, 8));
    }
}
