//! The SUMO scenario generated from a [`SimConfig`]: a plain-XML network of one straight edge,
//! the vehicle types, the inflow, and SUMO's command line.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::car_following::CarFollowingKind;
use crate::config::SimConfig;
use crate::error::{Result, SimError};

/// The one edge of the network.
pub const EDGE: &str = "e";
/// The one route (that edge).
pub const ROUTE: &str = "r";
/// The vehicle type of the traffic.
pub const TRAFFIC_TYPE: &str = "traffic";
/// The vehicle type of externally controlled vehicles.
pub const EGO_TYPE: &str = "ego";
/// SUMO's `POSITION_EPS`: a vehicle arrives once its front passes `arrivalPos - POSITION_EPS`.
pub const POSITION_EPS: f64 = 0.1;

/// Extra edge length beyond the configured road end, m. Traffic leaves at the road end (its
/// `arrivalPos`); the extension lets externally controlled vehicles drive past it, as on the
/// embedded simulator, instead of being removed by SUMO.
pub fn extension(cfg: &SimConfig) -> f64 {
    cfg.sensing_range.max(200.0)
}

/// The `arrivalPos` of model-driven vehicles: they leave once their front reaches the road end.
pub fn traffic_arrival_pos(cfg: &SimConfig) -> f64 {
    cfg.road.length + POSITION_EPS
}

/// The minGap of the traffic's vehicle type (IDM's `s0` when the traffic follows IDM).
pub fn traffic_min_gap(cfg: &SimConfig) -> f64 {
    match cfg.car_following {
        CarFollowingKind::Krauss => cfg.traffic.min_gap,
        CarFollowingKind::Idm(idm) => idm.min_gap,
    }
}

/// The minGap of externally controlled vehicles (the traffic's, so that followers keep the same
/// standstill distance to them).
pub fn ego_min_gap(cfg: &SimConfig) -> f64 {
    cfg.traffic.min_gap
}

/// The network: one edge `e` from `x = 0` to the road end plus [`extension`], `lanes` lanes of
/// the configured width and speed limit, between two dead ends (what `netconvert` makes of two
/// `dead_end` nodes).
pub fn net_xml(cfg: &SimConfig) -> String {
    let len = cfg.road.length + extension(cfg);
    let w = cfg.road.lane_width;
    let n = cfg.road.lanes;
    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        s,
        r#"<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50">"#
    );
    let _ = writeln!(
        s,
        r#"    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,{len:.2},0.00" origBoundary="0.00,0.00,{len:.2},0.00" projParameter="!"/>"#
    );
    let _ = writeln!(s, r#"    <edge id="{EDGE}" from="a" to="b" priority="-1">"#);
    for i in 0..n {
        // Lane 0 is the rightmost; the edge runs along +x, so right is -y.
        let y = -(w * n as f64) + w * (i as f64 + 0.5);
        let _ = writeln!(
            s,
            r#"        <lane id="{EDGE}_{i}" index="{i}" speed="{}" length="{len}" width="{w}" shape="0.00,{y} {len},{y}"/>"#,
            cfg.road.speed_limit
        );
    }
    let _ = writeln!(s, "    </edge>");
    let lanes: Vec<String> = (0..n).map(|i| format!("{EDGE}_{i}")).collect();
    let bottom = -(w * n as f64);
    let _ = writeln!(
        s,
        r#"    <junction id="a" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,{bottom}"/>"#
    );
    let _ = writeln!(
        s,
        r#"    <junction id="b" type="dead_end" x="{len}" y="0.00" incLanes="{}" intLanes="" shape="{len},{bottom} {len},0.00"/>"#,
        lanes.join(" ")
    );
    let _ = writeln!(s, "</net>");
    s
}

fn speed_factor_attr(mean: f64, dev: f64, lo: f64, hi: f64) -> String {
    if dev == 0.0 {
        format!("{mean}")
    } else {
        format!("normc({mean},{dev},{lo},{hi})")
    }
}

/// The routes file: both vehicle types, the route, and the `probability` flow.
///
/// - Traffic: SUMO's Krauss (or IDM) with every parameter of [`SimConfig::traffic`], the speed
///   factor `normc(mean, dev, min, max)`, SUMO's default lane-change model LC2013 (its strategic,
///   cooperative, speed-gain and keep-right motivations, not the embedded MOBIL), which is
///   switched off (`lcStrategic=-1`, the others 0) when [`crate::LaneChangeConfig::enabled`] is off.
/// - Externally controlled vehicles (`ego`): the ego length, the traffic's minGap, `decel` and
///   `apparentDecel` = `-ego.a_min` (what followers assume it brakes with, as on the embedded
///   simulator), speed factor 1, no dawdling.
/// - The flow: `probability` = [`crate::FlowConfig::rate`] (SUMO draws each step with
///   probability `probability * step-length`, exactly the embedded inflow),
///   `departLane="random"`, `departPos="base"`, `departSpeed="max"` (the highest safe speed up to
///   the desired speed, as the embedded insertion), leaving at the road end.
pub fn routes_xml(cfg: &SimConfig) -> String {
    let t = &cfg.traffic;
    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(s, "<routes>");
    let cf = match cfg.car_following {
        CarFollowingKind::Krauss => format!(
            r#"carFollowModel="Krauss" accel="{}" decel="{}" emergencyDecel="{}" apparentDecel="{}" tau="{}" sigma="{}" minGap="{}""#,
            t.accel, t.decel, t.emergency_decel, t.apparent_decel, t.tau, t.sigma, t.min_gap
        ),
        CarFollowingKind::Idm(idm) => format!(
            r#"carFollowModel="IDM" accel="{}" decel="{}" emergencyDecel="{}" apparentDecel="{}" tau="{}" delta="{}" minGap="{}""#,
            idm.accel,
            idm.decel,
            t.emergency_decel.max(idm.decel),
            idm.decel,
            idm.time_headway,
            idm.delta,
            idm.min_gap
        ),
    };
    let lc = if cfg.lane_change.enabled {
        String::from(r#"laneChangeModel="LC2013""#)
    } else {
        String::from(
            r#"laneChangeModel="LC2013" lcStrategic="-1" lcCooperative="0" lcSpeedGain="0" lcKeepRight="0""#,
        )
    };
    let _ = writeln!(
        s,
        r#"    <vType id="{TRAFFIC_TYPE}" vClass="passenger" {cf} length="{}" maxSpeed="{}" speedFactor="{}" {lc}/>"#,
        t.length,
        t.max_speed,
        speed_factor_attr(
            t.speed_factor_mean,
            t.speed_factor_dev,
            t.speed_factor_min,
            t.speed_factor_max
        )
    );
    let decel = -cfg.ego.a_min;
    let _ = writeln!(
        s,
        r#"    <vType id="{EGO_TYPE}" vClass="passenger" carFollowModel="Krauss" accel="{}" decel="{decel}" emergencyDecel="{}" apparentDecel="{decel}" tau="{}" sigma="0" minGap="{}" length="{}" maxSpeed="{}" speedFactor="1"/>"#,
        cfg.ego.a_max,
        t.emergency_decel.max(decel),
        t.tau,
        ego_min_gap(cfg),
        cfg.ego.length,
        t.max_speed.max(100.0),
    );
    let _ = writeln!(s, r#"    <route id="{ROUTE}" edges="{EDGE}"/>"#);
    if cfg.flow.rate > 0.0 {
        let _ = writeln!(
            s,
            r#"    <flow id="flow" type="{TRAFFIC_TYPE}" route="{ROUTE}" begin="0" end="1e9" probability="{}" insertionChecks="all" departLane="random" departPos="base" departSpeed="max" arrivalPos="{}"/>"#,
            cfg.flow.rate,
            traffic_arrival_pos(cfg)
        );
    }
    let _ = writeln!(s, "</routes>");
    s
}

/// Scenario files in a private temporary directory, removed on drop.
#[derive(Debug)]
pub struct ScenarioDir {
    dir: PathBuf,
    /// The network file.
    pub net: PathBuf,
    /// The routes file.
    pub routes: PathBuf,
    /// SUMO's stdout and stderr.
    pub log: PathBuf,
}

impl ScenarioDir {
    /// Writes the network and routes of `cfg` into a new directory under the system temp dir.
    pub fn create(cfg: &SimConfig) -> Result<Self> {
        use std::sync::atomic::{AtomicU64, Ordering};
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        let dir = std::env::temp_dir().join(format!(
            "lanechange-sumo-{}-{}-{nanos}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let io = |what: &str, p: &Path, e: std::io::Error| {
            SimError::SumoLaunch(format!("{what} {}: {e}", p.display()))
        };
        std::fs::create_dir_all(&dir).map_err(|e| io("creating", &dir, e))?;
        let me = Self {
            net: dir.join("road.net.xml"),
            routes: dir.join("traffic.rou.xml"),
            log: dir.join("sumo.log"),
            dir,
        };
        std::fs::write(&me.net, net_xml(cfg)).map_err(|e| io("writing", &me.net, e))?;
        std::fs::write(&me.routes, routes_xml(cfg)).map_err(|e| io("writing", &me.routes, e))?;
        Ok(me)
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// The last `max` bytes of SUMO's log, for error messages.
    pub fn log_tail(&self, max: usize) -> String {
        match std::fs::read(&self.log) {
            Ok(b) => {
                let from = b.len().saturating_sub(max);
                String::from_utf8_lossy(&b[from..]).trim().to_string()
            }
            Err(_) => String::new(),
        }
    }
}

impl Drop for ScenarioDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// SUMO's arguments for the scenario (without `--seed` and `--remote-port`), shared by the launch
/// and every `load`.
///
/// `--insertion-checks collision` makes SUMO insert a vehicle added over TraCI wherever it does not
/// overlap another one, as the embedded simulator places it (by default SUMO also delays the
/// insertion until the vehicle and its follower could brake safely); the flow keeps all checks
/// (`insertionChecks="all"`). `--collision.action warn` keeps colliding vehicles on the road (the
/// episode decides what a collision means), `--collision.mingap-factor 0` makes a collision an
/// actual overlap (as on the embedded simulator), `--time-to-teleport -1` stops SUMO from
/// teleporting vehicles out of jams.
pub fn base_args(cfg: &SimConfig, files: &ScenarioDir, extra: &[String]) -> Vec<String> {
    let mut a: Vec<String> = [
        "-n",
        &files.net.display().to_string(),
        "-r",
        &files.routes.display().to_string(),
        "--step-length",
        &format!("{}", cfg.dt),
        "--collision.action",
        "warn",
        "--collision.mingap-factor",
        "0",
        "--collision.check-junctions",
        "false",
        "--time-to-teleport",
        "-1",
        "--no-step-log",
        "true",
        "--duration-log.disable",
        "true",
        "--no-warnings",
        "true",
        "--insertion-checks",
        "collision",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    a.extend(extra.iter().cloned());
    a
}

/// The `--seed` SUMO gets for an episode seed: SUMO's seed is a 32-bit signed option, so the seed
/// is folded into `[0, 2^31 - 1)`.
pub fn sumo_seed(seed: u64) -> i64 {
    (seed % (i32::MAX as u64)) as i64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn net_has_the_configured_lanes_and_length() {
        let cfg = SimConfig::default();
        let net = net_xml(&cfg);
        let len = cfg.road.length + extension(&cfg);
        assert_eq!(net.matches("<lane ").count(), cfg.road.lanes);
        assert!(net.contains(&format!(r#"length="{len}""#)));
        assert!(net.contains(r#"speed="13.89""#));
        assert!(net.contains(r#"width="3.2""#));
    }

    #[test]
    fn flow_uses_the_rate_per_second() {
        let cfg = SimConfig::default();
        let r = routes_xml(&cfg);
        assert!(r.contains(r#"probability="0.11""#));
        assert!(r.contains(r#"departSpeed="max""#));
        assert!(r.contains(r#"speedFactor="normc(1,0.1,0.2,2)""#));
    }

    #[test]
    fn seeds_fold_into_sumos_range() {
        assert_eq!(sumo_seed(7), 7);
        assert!(sumo_seed(u64::MAX) < i32::MAX as i64);
    }
}
