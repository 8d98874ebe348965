//! Replaying the single-lane Krauss platoon of SUMO's reference run
//! (`tests/data/sumo_krauss_platoon.csv`, made by SUMO 1.28): the leader follows its recorded
//! speeds, the followers are simulated from their first rows.

use std::io::{Read, Write};

use crate::backend::Backend;
use crate::config::{EgoConfig, FlowConfig, LaneChangeConfig, RoadConfig, SimConfig, VehicleType};
use crate::error::{Result, SimError};
use crate::sim::{Control, Simulation, VehicleId, VehicleSpec};

/// One row of the platoon CSV (columns of `sumo_krauss_platoon.csv`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlatoonRow {
    /// Step index; time = 0.1 step.
    pub step: u64,
    /// Time after the step, s.
    pub time_s: f64,
    /// Vehicle name; the leader is the vehicle whose `gap_to_leader_m` is empty.
    pub vehicle: String,
    /// Front-bumper lane position, m.
    pub pos_m: f64,
    /// Speed, m/s.
    pub speed_mps: f64,
    /// `(v(t) - v(t - dt)) / dt`, m/s².
    pub accel_mps2: f64,
    /// SUMO's `getLeader` distance: the bumper gap minus the follower's minGap; empty for the leader.
    pub gap_to_leader_m: Option<f64>,
    /// The leader's commanded speed at this time, m/s.
    pub leader_profile_speed_mps: f64,
}

/// The reference set-up: one lane of 3000 m with a 16.67 m/s limit, the vType of the reference
/// README (SUMO passenger defaults, sigma 0, speed factor 1), no inflow and no lane changes.
pub fn platoon_config() -> SimConfig {
    SimConfig {
        dt: 0.1,
        road: RoadConfig {
            length: 3000.0,
            lanes: 1,
            lane_width: 3.2,
            speed_limit: 16.67,
        },
        traffic: VehicleType {
            sigma: 0.0,
            speed_factor_dev: 0.0,
            ..VehicleType::default()
        },
        flow: FlowConfig {
            rate: 0.0,
            ..FlowConfig::default()
        },
        lane_change: LaneChangeConfig {
            enabled: false,
            ..LaneChangeConfig::default()
        },
        // The leader is speed-driven; a_min sets the deceleration its followers assume (4.5, as SUMO).
        ego: EgoConfig {
            length: 5.0,
            a_min: -4.5,
            a_max: 2.6,
            ..EgoConfig::default()
        },
        ..SimConfig::default()
    }
}

/// Reads platoon rows from CSV with a header.
pub fn read_rows<R: Read>(reader: R) -> Result<Vec<PlatoonRow>> {
    let mut rdr = csv::Reader::from_reader(reader);
    let mut rows = Vec::new();
    for (i, rec) in rdr.deserialize::<PlatoonRow>().enumerate() {
        let row = rec.map_err(|e| SimError::PlatoonInput(format!("row {}: {e}", i + 1)))?;
        let finite = [
            row.time_s,
            row.pos_m,
            row.speed_mps,
            row.accel_mps2,
            row.leader_profile_speed_mps,
        ]
        .iter()
        .chain(row.gap_to_leader_m.iter())
        .all(|x| x.is_finite());
        if !finite {
            return Err(SimError::PlatoonInput(format!(
                "row {}: non-finite number",
                i + 1
            )));
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(SimError::PlatoonInput("no rows".into()));
    }
    Ok(rows)
}

/// Writes rows as CSV with a header and 10 decimals.
pub fn write_rows<W: Write>(mut w: W, rows: &[PlatoonRow]) -> Result<()> {
    let io = |e: std::io::Error| SimError::PlatoonInput(format!("write: {e}"));
    writeln!(
        w,
        "step,time_s,vehicle,pos_m,speed_mps,accel_mps2,gap_to_leader_m,leader_profile_speed_mps"
    )
    .map_err(io)?;
    for r in rows {
        let gap = r
            .gap_to_leader_m
            .map(|g| format!("{g:.10}"))
            .unwrap_or_default();
        writeln!(
            w,
            "{},{:.1},{},{:.10},{:.10},{:.10},{},{:.10}",
            r.step,
            r.time_s,
            r.vehicle,
            r.pos_m,
            r.speed_mps,
            r.accel_mps2,
            gap,
            r.leader_profile_speed_mps
        )
        .map_err(io)?;
    }
    w.flush().map_err(io)
}

/// Replays a platoon: the leader (the vehicle without `gap_to_leader_m`) is driven by the speeds of
/// its rows, every other vehicle starts from its first row and is simulated by Krauss. Returns one
/// row per vehicle per leader step, ordered by step and then by first appearance in `rows`.
///
/// Runs on the embedded simulator with [`platoon_config`]; [`replay_on`] runs it on any backend.
pub fn replay(rows: &[PlatoonRow]) -> Result<Vec<PlatoonRow>> {
    let mut sim = Simulation::new(platoon_config(), 0)?;
    replay_on(&mut sim, rows)
}

/// [`replay`] on any backend, which should run [`platoon_config`] (one lane, no inflow, the
/// reference vType). The backend is reset (seed 0) first. The leader is an externally controlled
/// vehicle driven by [`Backend::set_speed`] before every step; the followers are model-driven with
/// speed factor 1. Vehicles are placed with [`Backend::add_vehicle`] and
/// [`Backend::flush_insertions`]: on a backend that inserts during a step (SUMO) that step is the
/// first row's step, as in SUMO's reference run, so every vehicle must start at the leader's first
/// row there.
pub fn replay_on<B: Backend + ?Sized>(sim: &mut B, rows: &[PlatoonRow]) -> Result<Vec<PlatoonRow>> {
    let err = |m: String| SimError::PlatoonInput(m);
    let mut order: Vec<&str> = Vec::new();
    for r in rows {
        if !order.contains(&r.vehicle.as_str()) {
            order.push(&r.vehicle);
        }
    }
    let leaders: Vec<&str> = order
        .iter()
        .copied()
        .filter(|name| {
            rows.iter()
                .any(|r| r.vehicle == *name && r.gap_to_leader_m.is_none())
        })
        .collect();
    let leader = match leaders.as_slice() {
        [one] => *one,
        [] => {
            return Err(err(
                "no leader (a vehicle with an empty gap_to_leader_m)".into()
            ));
        }
        _ => {
            return Err(err(format!(
                "several vehicles without a leader gap: {leaders:?}"
            )));
        }
    };
    let mut leader_rows: Vec<&PlatoonRow> = rows.iter().filter(|r| r.vehicle == leader).collect();
    leader_rows.sort_by_key(|r| r.step);
    for w in leader_rows.windows(2) {
        if w[1].step != w[0].step + 1 {
            return Err(err(format!(
                "leader rows must cover consecutive steps; {} follows {}",
                w[1].step, w[0].step
            )));
        }
    }
    let first_step = leader_rows[0].step;
    let cfg = *sim.config();
    sim.reset(0)?;
    // Vehicles in input order, each with its sim id once it is on the road.
    let mut ids: Vec<(&str, Option<VehicleId>)> = order.iter().map(|n| (*n, None)).collect();
    let first_row = |name: &str| {
        rows.iter()
            .filter(|r| r.vehicle == name)
            .min_by_key(|r| r.step)
    };
    let mut out = Vec::with_capacity(leader_rows.len() * order.len());
    for (k, lr) in leader_rows.iter().enumerate() {
        if k > 0 {
            if let Some(id) = ids
                .iter()
                .find(|(n, _)| *n == leader)
                .and_then(|(_, id)| *id)
            {
                sim.set_speed(id, lr.speed_mps)?;
            }
            sim.step()?;
        }
        let mut placed_any = false;
        // Place vehicles whose first row is at this step.
        for (name, id) in ids.iter_mut() {
            if id.is_some() {
                continue;
            }
            let Some(fr) = first_row(name) else { continue };
            if fr.step != lr.step {
                if fr.step < first_step {
                    return Err(err(format!(
                        "{name} starts at step {} before the leader's first row",
                        fr.step
                    )));
                }
                continue;
            }
            let control = if *name == leader {
                Control::Speed
            } else {
                Control::Model
            };
            let placed = sim.add_vehicle(VehicleSpec {
                lane: 0,
                pos: fr.pos_m,
                speed: fr.speed_mps,
                control,
                speed_factor: Some(1.0),
            });
            *id = Some(placed.map_err(|e| err(format!("{name}: {e}")))?);
            placed_any = true;
        }
        if placed_any {
            let before = sim.steps();
            sim.flush_insertions()?;
            if k > 0 && sim.steps() != before {
                return Err(err(format!(
                    "the {} backend inserts vehicles during a step, so every vehicle must start \
                     at the leader's first row (step {first_step}), not at step {}",
                    sim.name(),
                    lr.step
                )));
            }
        }
        for (name, id) in &ids {
            let Some(id) = *id else { continue };
            let st = sim.vehicle(id)?;
            let fresh = first_row(name).is_some_and(|fr| fr.step == lr.step);
            let accel = if fresh {
                first_row(name).map_or(0.0, |fr| fr.accel_mps2)
            } else {
                st.accel
            };
            let gap = if *name == leader {
                None
            } else {
                let n = sim.neighbours(id)?;
                Some(if n.own.leader.is_present() {
                    n.own.leader.gap - cfg.traffic.min_gap
                } else {
                    f64::NAN
                })
            };
            if gap.is_some_and(f64::is_nan) {
                return Err(err(format!(
                    "{name} has no vehicle ahead within sensing range at step {}",
                    lr.step
                )));
            }
            out.push(PlatoonRow {
                step: lr.step,
                time_s: lr.time_s,
                vehicle: name.to_string(),
                pos_m: st.pos,
                speed_mps: st.speed,
                accel_mps2: accel,
                gap_to_leader_m: gap,
                leader_profile_speed_mps: lr.leader_profile_speed_mps,
            });
        }
    }
    Ok(out)
}
