//! [`SumoBackend`]: the [`Backend`] trait over a SUMO child process.

use std::collections::HashMap;
use std::net::{Ipv4Addr, SocketAddr, TcpListener, TcpStream};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use super::files::{self, ScenarioDir};
use super::traci::{
    Batch, CollisionRecord, Connection, Payload, SubscriptionResult, TRACI_VERSION, Value, cmd, var,
};
use super::{SumoOptions, resolve_binary};
use crate::backend::Backend;
use crate::config::SimConfig;
use crate::error::{Result, SimError};
use crate::sensing::{LaneNeighbours, Neighbour, Neighbours};
use crate::sim::{Collision, CollisionSide, Control, VehicleId, VehicleSpec, VehicleState};

/// SUMO's default lane-change mode (`0b011001010101`).
const DEFAULT_LANE_CHANGE_MODE: i32 = 1621;

/// The SUMO child process; killed and reaped on drop.
struct Process(Child);

impl Drop for Process {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// How an externally controlled vehicle is commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ExtCommand {
    Accel(f64),
    Speed(f64),
}

/// Leader and follower ids (SUMO names) with SUMO's distances, per lane.
#[derive(Debug, Clone, Default)]
struct RawNeighbours {
    own: [Option<(String, f64)>; 2],
    left: [Option<(String, f64)>; 2],
    right: [Option<(String, f64)>; 2],
}

#[derive(Debug, Clone)]
struct Veh {
    name: String,
    control: Control,
    length: f64,
    min_gap: f64,
    /// Desired speed when known (vehicles added by us); else asked from SUMO.
    max_speed: Option<f64>,
    /// Added, waiting for SUMO to insert it.
    pending: bool,
    /// Removed, arrived or never inserted.
    gone: bool,
    command: Option<ExtCommand>,
    lane_request: Option<usize>,
    state: Option<(u64, VehicleState)>,
    prev_accel: Option<(u64, f64)>,
    raw: Option<(u64, RawNeighbours)>,
    speed: Option<(u64, f64)>,
    neighbours: Option<(u64, Neighbours)>,
}

impl Veh {
    fn external(&self) -> bool {
        self.control != Control::Model
    }
    fn on_road(&self) -> bool {
        !self.pending && !self.gone
    }
}

/// What one reply of a batch is for.
#[derive(Debug, Clone, Copy)]
enum Slot {
    /// A command whose failure is an error of the call.
    Check,
    /// A command whose failure does not matter (the vehicle may have left).
    Ignore,
    /// A step or a new subscription: subscription results to apply.
    Subscriptions,
    Pos(VehicleId),
    Speed(VehicleId),
    Accel(VehicleId),
    Lane(VehicleId),
    Allowed(VehicleId),
    /// 0 leader, 1 follower, 2 left followers, 3 left leaders, 4 right followers, 5 right leaders.
    Raw(VehicleId, u8),
}

/// Real SUMO over TraCI, speaking the crate's conventions (see [`Backend`]).
///
/// - **Ids**: every vehicle gets a [`VehicleId`], counting from 0 after each reset: vehicles
///   added by [`Backend::add_vehicle`] and, on first sight, SUMO's own flow vehicles.
/// - **Externally controlled vehicles** (ego) are added with speed mode 0 and lane-change mode 0,
///   or with the modes of [`crate::SafetyChecks`] when `ego.safety` asks for checks.
///   An acceleration command `a` (clipped to `[ego.a_min, ego.a_max]`) becomes `setSpeed(max(0,
///   v + a dt))` before each step, which SUMO then takes exactly (semi-implicit Euler), as the
///   embedded simulator's [`Control::Acceleration`]; a speed command is `setSpeed`. A lane-change
///   request is `changeLane(lane, dt)`, executed instantly after the next step's movement.
/// - **Gaps**: SUMO's leader/follower distances exclude the minGap of the following vehicle; it
///   is added back, so that gaps are bumper to bumper.
/// - **Steps** are batched: the pending commands, `simulationStep`, the collision list and the
///   state and neighbours of every externally controlled vehicle (with the speeds of its previous
///   neighbours) go in one message, one round trip; [`Backend::vehicle`] and
///   [`Backend::neighbours`] of those vehicles are then answered from the cache.
/// - [`Backend::reset`] reloads SUMO with TraCI `load` and the new `--seed`, without a restart.
pub struct SumoBackend {
    cfg: SimConfig,
    // Field order matters for drop: the connection closes before the process is killed, and the
    // files go last.
    conn: Connection,
    _process: Process,
    files: ScenarioDir,
    args: Vec<String>,
    version: String,
    seed: u64,
    step: u64,
    vehicles: Vec<Veh>,
    by_name: HashMap<String, VehicleId>,
    /// Commands to send with the next exchange (adds, modes, speed factors).
    pending: Batch,
    pending_slots: Vec<Slot>,
    collisions: Vec<Collision>,
    raw_collisions: Vec<CollisionRecord>,
    traffic_min_gap: f64,
    ego_min_gap: f64,
}

/// Held from picking a port until SUMO has accepted our connection on it. Without it two threads
/// launching at once can be handed the same free port: one SUMO then fails to bind it and the
/// other thread's client connects to the first thread's SUMO (and is reset when that one exits).
static LAUNCH: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn free_port() -> Result<u16> {
    let l = TcpListener::bind((Ipv4Addr::LOCALHOST, 0))
        .map_err(|e| SimError::SumoLaunch(format!("finding a free port: {e}")))?;
    l.local_addr()
        .map(|a| a.port())
        .map_err(|e| SimError::SumoLaunch(format!("finding a free port: {e}")))
}

fn expect_f64(v: &Value) -> Result<f64> {
    match v {
        Value::Double(x) => Ok(*x),
        other => Err(SimError::TraciProtocol(format!(
            "expected a double, got {other:?}"
        ))),
    }
}

fn expect_int(v: &Value) -> Result<i32> {
    match v {
        Value::Int(x) => Ok(*x),
        other => Err(SimError::TraciProtocol(format!(
            "expected an integer, got {other:?}"
        ))),
    }
}

/// The lane index at the end of a SUMO lane id `e_3`.
fn lane_of(lane_id: &str) -> Option<usize> {
    lane_id.rsplit('_').next()?.parse().ok()
}

impl SumoBackend {
    /// Validates `sim`, writes its scenario, starts SUMO with `--seed` from `seed` and connects.
    pub fn launch(sim: SimConfig, opts: &SumoOptions, seed: u64) -> Result<Self> {
        sim.validate()?;
        let found = opts.find_binary()?;
        let (binary, home) = resolve_binary(&found);
        let files = ScenarioDir::create(&sim)?;
        let args = files::base_args(&sim, &files, &opts.extra_args);
        // A poisoned lock only means another launch panicked; the port logic is still sound.
        let launching = LAUNCH.lock().unwrap_or_else(|e| e.into_inner());
        let port = free_port()?;
        let log = std::fs::File::create(&files.log)
            .map_err(|e| SimError::SumoLaunch(format!("creating the SUMO log: {e}")))?;
        let log2 = log
            .try_clone()
            .map_err(|e| SimError::SumoLaunch(format!("creating the SUMO log: {e}")))?;
        let mut command = Command::new(&binary);
        command
            .args(&args)
            .arg("--seed")
            .arg(files::sumo_seed(seed).to_string())
            .arg("--remote-port")
            .arg(port.to_string())
            .stdin(Stdio::null())
            .stdout(log)
            .stderr(log2);
        if let Some(h) = home
            && std::env::var_os("SUMO_HOME").is_none()
        {
            command.env("SUMO_HOME", h);
        }
        let child = command.spawn().map_err(|e| SimError::SumoNotFound {
            hint: format!(
                "cannot run {}: {e}; {}",
                binary.display(),
                super::INSTALL_HINT
            ),
        })?;
        let mut process = Process(child);
        let stream = Self::connect(&mut process, port, opts.connect_timeout, &files)?;
        drop(launching);
        let conn = Connection::new(stream, opts.read_timeout)?;
        let mut me = Self {
            traffic_min_gap: files::traffic_min_gap(&sim),
            ego_min_gap: files::ego_min_gap(&sim),
            cfg: sim,
            conn,
            _process: process,
            files,
            args,
            version: String::new(),
            seed,
            step: 0,
            vehicles: Vec::new(),
            by_name: HashMap::new(),
            pending: Batch::new(),
            pending_slots: Vec::new(),
            collisions: Vec::new(),
            raw_collisions: Vec::new(),
        };
        let mut b = Batch::new();
        b.get_version();
        let reply = me.exchange_ok(&b)?;
        match reply.first() {
            Some(Value::Version(api, name)) => {
                if *api < TRACI_VERSION - 1 {
                    return Err(SimError::SumoLaunch(format!(
                        "{name} speaks TraCI {api}; this client needs {TRACI_VERSION} (SUMO 1.28)"
                    )));
                }
                me.version = name.clone();
            }
            other => {
                return Err(SimError::TraciProtocol(format!(
                    "getVersion answered {other:?}"
                )));
            }
        }
        me.subscribe_sim()?;
        Ok(me)
    }

    fn connect(
        process: &mut Process,
        port: u16,
        timeout: Duration,
        files: &ScenarioDir,
    ) -> Result<TcpStream> {
        let addr = SocketAddr::from((Ipv4Addr::LOCALHOST, port));
        let start = Instant::now();
        loop {
            if let Ok(Some(status)) = process.0.try_wait() {
                return Err(SimError::SumoLaunch(format!(
                    "SUMO exited ({status}) before accepting the connection: {}",
                    files.log_tail(2000)
                )));
            }
            match TcpStream::connect_timeout(&addr, Duration::from_millis(200)) {
                Ok(s) => return Ok(s),
                Err(_) if start.elapsed() < timeout => {
                    std::thread::sleep(Duration::from_millis(20));
                }
                Err(e) => {
                    return Err(SimError::Timeout(format!(
                        "SUMO did not accept a connection on port {port} within {timeout:?} ({e}): {}",
                        files.log_tail(2000)
                    )));
                }
            }
        }
    }

    /// The operating-system id of the SUMO child process.
    pub fn process_id(&self) -> u32 {
        self._process.0.id()
    }

    /// SUMO's version string (`SUMO 1.28.0`).
    pub fn sumo_version(&self) -> &str {
        &self.version
    }

    /// The seed of the current episode.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// SUMO's own name of vehicle `id`.
    pub fn sumo_id(&self, id: VehicleId) -> Option<&str> {
        self.vehicles.get(id as usize).map(|v| v.name.as_str())
    }

    /// The directory holding the generated network, routes and SUMO's log.
    pub fn work_dir(&self) -> &std::path::Path {
        self.files.path()
    }

    /// Sets SUMO's speed mode of vehicle `id` (bit field; 0 disables every check, 31 is SUMO's
    /// default), sent with the next step. Externally controlled vehicles start with 0, or 1 when
    /// `ego.safety.safe_speed` is set.
    pub fn set_speed_mode(&mut self, id: VehicleId, mode: i32) -> Result<()> {
        let name = self.get(id)?.name.clone();
        self.pending.set_speed_mode(&name, mode);
        self.pending_slots.push(Slot::Check);
        Ok(())
    }

    fn with_log(&self, e: SimError) -> SimError {
        match e {
            SimError::SumoCrashed(m) => {
                SimError::SumoCrashed(format!("{m}; SUMO log: {}", self.files.log_tail(2000)))
            }
            other => other,
        }
    }

    fn exchange(&mut self, b: &Batch) -> Result<Vec<std::result::Result<Value, SimError>>> {
        self.conn.exchange(b).map_err(|e| self.with_log(e))
    }

    fn exchange_ok(&mut self, b: &Batch) -> Result<Vec<Value>> {
        self.conn.exchange_ok(b).map_err(|e| self.with_log(e))
    }

    fn get(&self, id: VehicleId) -> Result<&Veh> {
        self.vehicles
            .get(id as usize)
            .filter(|v| !v.gone)
            .ok_or(SimError::UnknownVehicle(id))
    }

    fn intern(&mut self, name: &str) -> VehicleId {
        if let Some(&id) = self.by_name.get(name) {
            return id;
        }
        let id = self.vehicles.len() as VehicleId;
        self.vehicles.push(Veh {
            name: name.to_string(),
            control: Control::Model,
            length: self.cfg.traffic.length,
            min_gap: self.traffic_min_gap,
            max_speed: None,
            pending: false,
            gone: false,
            command: None,
            lane_request: None,
            state: None,
            prev_accel: None,
            raw: None,
            speed: None,
            neighbours: None,
        });
        self.by_name.insert(name.to_string(), id);
        id
    }

    fn check_lane(&self, lane: usize) -> Result<()> {
        if lane >= self.cfg.road.lanes {
            return Err(SimError::UnknownLane {
                lane,
                lanes: self.cfg.road.lanes,
            });
        }
        Ok(())
    }

    /// Appends the state queries of `id` to `b`.
    fn push_state_queries(&self, b: &mut Batch, slots: &mut Vec<Slot>, id: VehicleId) {
        let v = &self.vehicles[id as usize];
        b.get_vehicle(var::LANE_POSITION, &v.name);
        slots.push(Slot::Pos(id));
        b.get_vehicle(var::SPEED, &v.name);
        slots.push(Slot::Speed(id));
        b.get_vehicle(var::ACCELERATION, &v.name);
        slots.push(Slot::Accel(id));
        b.get_vehicle(var::LANE_INDEX, &v.name);
        slots.push(Slot::Lane(id));
        if v.max_speed.is_none() {
            b.get_vehicle(var::ALLOWED_SPEED, &v.name);
            slots.push(Slot::Allowed(id));
        }
    }

    /// Appends the neighbour queries of `id` (which must be on the road: `getNeighbors` on a
    /// vehicle that is loaded but not inserted crashes SUMO 1.28).
    fn push_neighbour_queries(&self, b: &mut Batch, slots: &mut Vec<Slot>, id: VehicleId) {
        let v = &self.vehicles[id as usize];
        let range = self.cfg.sensing_range;
        b.get_vehicle_dist(var::LEADER, &v.name, range);
        slots.push(Slot::Raw(id, 0));
        b.get_vehicle_dist(var::FOLLOWER, &v.name, range);
        slots.push(Slot::Raw(id, 1));
        if self.cfg.road.lanes > 1 {
            // Mode bits: 1 = right (else left), 2 = leaders (else followers).
            for (k, mode) in [(2u8, 0u8), (3, 2), (4, 1), (5, 3)] {
                b.get_neighbours(&v.name, mode);
                slots.push(Slot::Raw(id, k));
            }
        }
    }

    /// Sends `b` and applies every reply to the cache. Replies marked [`Slot::Check`] must
    /// succeed; a failing vehicle query marks the vehicle gone.
    fn run(&mut self, b: &Batch, slots: &[Slot]) -> Result<()> {
        let replies = self.exchange(b)?;
        let step = self.step;
        let mut first_error = None;
        // Fresh state parts per vehicle.
        let mut parts: HashMap<VehicleId, [Option<f64>; 5]> = HashMap::new();
        for (reply, slot) in replies.into_iter().zip(slots.iter().copied()) {
            let value = match reply {
                Ok(v) => v,
                Err(e) => {
                    match slot {
                        Slot::Ignore => {}
                        Slot::Check | Slot::Subscriptions => {
                            if first_error.is_none() {
                                first_error = Some(e);
                            }
                        }
                        Slot::Pos(id)
                        | Slot::Speed(id)
                        | Slot::Accel(id)
                        | Slot::Lane(id)
                        | Slot::Allowed(id)
                        | Slot::Raw(id, _) => {
                            // The vehicle is unknown to SUMO: it left or was removed.
                            self.vehicles[id as usize].gone = true;
                        }
                    }
                    continue;
                }
            };
            match slot {
                Slot::Check | Slot::Ignore => {}
                Slot::Subscriptions => {
                    if let Value::Subscriptions(subs) = value {
                        for sub in subs {
                            self.apply_subscription(sub, &mut parts)?;
                        }
                    }
                }
                Slot::Pos(id) => parts.entry(id).or_default()[0] = Some(expect_f64(&value)?),
                Slot::Speed(id) => {
                    let s = expect_f64(&value)?;
                    parts.entry(id).or_default()[1] = Some(s);
                    self.vehicles[id as usize].speed = Some((step, s));
                }
                Slot::Accel(id) => parts.entry(id).or_default()[2] = Some(expect_f64(&value)?),
                Slot::Lane(id) => {
                    parts.entry(id).or_default()[3] = Some(f64::from(expect_int(&value)?));
                }
                Slot::Allowed(id) => parts.entry(id).or_default()[4] = Some(expect_f64(&value)?),
                Slot::Raw(id, k) => self.store_raw(id, k, value)?,
            }
        }
        for (id, p) in parts {
            let v = &self.vehicles[id as usize];
            if v.gone {
                continue;
            }
            let (Some(pos), Some(speed), Some(accel), Some(lane)) = (p[0], p[1], p[2], p[3]) else {
                continue;
            };
            if lane < 0.0 {
                // Not on the road (INVALID_INT_VALUE).
                continue;
            }
            let lane = lane as usize;
            let prev = match v.prev_accel {
                Some((s, a)) if s + 1 == step => a,
                _ => match v.state {
                    Some((s, st)) if s + 1 == step => st.accel,
                    _ => accel,
                },
            };
            let max_speed = v
                .max_speed
                .or(p[4].map(|a| a.min(self.cfg.traffic.max_speed)))
                .unwrap_or(self.cfg.road.speed_limit);
            let state = VehicleState {
                id,
                lane,
                pos,
                speed,
                accel,
                jerk: (accel - prev) / self.cfg.dt,
                length: v.length,
                max_speed,
                lateral: self.cfg.road.lane_center(lane),
                control: v.control,
            };
            let v = &mut self.vehicles[id as usize];
            if let Some((s, st)) = v.state
                && s + 1 == step
            {
                v.prev_accel = Some((s, st.accel));
            }
            v.state = Some((step, state));
        }
        match first_error {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Stores one of the six neighbour answers of `id` for the current step.
    fn store_raw(&mut self, id: VehicleId, k: u8, value: Value) -> Result<()> {
        let entry = match value {
            Value::Pair(p) => p,
            Value::Neighbours(mut n) => {
                // One entry at most without sublanes; keep the nearest.
                n.sort_by(|a, b| a.1.total_cmp(&b.1));
                n.into_iter().next()
            }
            other => {
                return Err(SimError::TraciProtocol(format!(
                    "neighbour query answered {other:?}"
                )));
            }
        };
        let step = self.step;
        let v = &mut self.vehicles[id as usize];
        if v.raw.as_ref().is_none_or(|(s, _)| *s != step) {
            v.raw = Some((step, RawNeighbours::default()));
        }
        if let Some((_, raw)) = &mut v.raw {
            match k {
                0 => raw.own[0] = entry,
                1 => raw.own[1] = entry,
                2 => raw.left[1] = entry,
                3 => raw.left[0] = entry,
                4 => raw.right[1] = entry,
                _ => raw.right[0] = entry,
            }
        }
        Ok(())
    }

    /// The variables subscribed for an externally controlled vehicle, in the order of
    /// [`Self::apply_subscription`]: state, then leader, follower, and the four side neighbours.
    fn vehicle_subscription(&self) -> Vec<(u8, Payload)> {
        let range = self.cfg.sensing_range;
        let mut v = vec![
            (var::LANE_POSITION, Payload::new()),
            (var::SPEED, Payload::new()),
            (var::ACCELERATION, Payload::new()),
            (var::LANE_INDEX, Payload::new()),
            (var::LEADER, Payload::new().typed_double(range)),
            (var::FOLLOWER, Payload::new().typed_double(range)),
        ];
        if self.cfg.road.lanes > 1 {
            // Mode bits: 1 = right (else left), 2 = leaders (else followers).
            for mode in [0u8, 2, 1, 3] {
                v.push((var::NEIGHBORS, Payload::new().typed_ubyte(mode)));
            }
        }
        v
    }

    /// Range of the context subscription around an externally controlled vehicle: every vehicle
    /// that can be a sensed neighbour (distances are between positions, plus lengths and lanes).
    fn context_range(&self) -> f64 {
        let len = self.cfg.traffic.length.max(self.cfg.ego.length);
        self.cfg.sensing_range
            + 2.0 * len
            + self.cfg.road.lanes as f64 * self.cfg.road.lane_width
            + 5.0
    }

    /// Applies one subscription result of the current step.
    fn apply_subscription(
        &mut self,
        sub: SubscriptionResult,
        parts: &mut HashMap<VehicleId, [Option<f64>; 5]>,
    ) -> Result<()> {
        let step = self.step;
        match sub.command {
            cmd::SUBSCRIBE_SIM => {
                for (v, value) in sub.vars {
                    match (v, value) {
                        (var::COLLISIONS, Ok(Value::Collisions(c))) => self.raw_collisions = c,
                        (var::DEPARTED_IDS, Ok(Value::StrList(names))) => {
                            for n in names {
                                let id = self.intern(&n);
                                self.vehicles[id as usize].pending = false;
                            }
                        }
                        (var::ARRIVED_IDS, Ok(Value::StrList(names))) => {
                            for n in names {
                                if let Some(&id) = self.by_name.get(&n) {
                                    self.vehicles[id as usize].gone = true;
                                }
                            }
                        }
                        (v, Err(m)) => {
                            return Err(SimError::Traci {
                                command: cmd::SUBSCRIBE_SIM,
                                status: "error",
                                message: format!("variable 0x{v:02x}: {m}"),
                            });
                        }
                        (v, Ok(other)) => {
                            return Err(SimError::TraciProtocol(format!(
                                "simulation variable 0x{v:02x} answered {other:?}"
                            )));
                        }
                    }
                }
            }
            cmd::SUBSCRIBE_VEHICLE => {
                let Some(&id) = self.by_name.get(&sub.id) else {
                    return Ok(());
                };
                for (k, (_, value)) in sub.vars.into_iter().enumerate() {
                    let Ok(value) = value else {
                        self.vehicles[id as usize].gone = true;
                        return Ok(());
                    };
                    match k {
                        0..=3 => {
                            let x = match value {
                                Value::Int(i) => f64::from(i),
                                other => expect_f64(&other)?,
                            };
                            parts.entry(id).or_default()[k] = Some(x);
                            if k == 1 {
                                self.vehicles[id as usize].speed = Some((step, x));
                            }
                        }
                        _ => self.store_raw(id, (k - 4) as u8, value)?,
                    }
                }
            }
            cmd::SUBSCRIBE_VEHICLE_CONTEXT => {
                for (name, vars) in sub.context {
                    let nid = self.intern(&name);
                    if let Some((_, Ok(v))) = vars.first() {
                        let s = expect_f64(v)?;
                        self.vehicles[nid as usize].speed = Some((step, s));
                    }
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// Subscribes to the state and neighbours of the externally controlled vehicle `id` (which
    /// must be on the road: `getNeighbors` on a vehicle that is loaded but not inserted crashes
    /// SUMO 1.28) and to the speeds of the vehicles around it. The first results are its current
    /// state.
    fn subscribe_external(&self, b: &mut Batch, slots: &mut Vec<Slot>, id: VehicleId) {
        let name = &self.vehicles[id as usize].name;
        b.subscribe_vehicle(name, &self.vehicle_subscription());
        slots.push(Slot::Subscriptions);
        b.subscribe_vehicle_context(name, self.context_range(), &[(var::SPEED, Payload::new())]);
        slots.push(Slot::Subscriptions);
    }

    /// Subscribes to the collision list, insertions and arrivals (after a launch or a load).
    fn subscribe_sim(&mut self) -> Result<()> {
        let mut b = Batch::new();
        b.subscribe_sim(&[var::COLLISIONS, var::DEPARTED_IDS, var::ARRIVED_IDS]);
        self.run(&b, &[Slot::Subscriptions])
    }

    /// One step: pending commands, the commands of externally controlled vehicles, the step, then
    /// the collision list, insertions, departures and every externally controlled vehicle's state
    /// and neighbours, all in one message.
    fn do_step(&mut self) -> Result<()> {
        let dt = self.cfg.dt;
        let mut b = std::mem::take(&mut self.pending);
        let mut slots = std::mem::take(&mut self.pending_slots);
        let external: Vec<VehicleId> = (0..self.vehicles.len() as VehicleId)
            .filter(|&id| {
                let v = &self.vehicles[id as usize];
                v.external() && v.on_road()
            })
            .collect();
        for &id in &external {
            let v = &self.vehicles[id as usize];
            let speed = match v.command {
                Some(ExtCommand::Speed(s)) => Some(s.max(0.0)),
                Some(ExtCommand::Accel(a)) => {
                    let cur = v.state.map(|(_, s)| s.speed).unwrap_or(0.0);
                    Some((cur + a * dt).max(0.0))
                }
                None => None,
            };
            if let Some(s) = speed {
                b.set_speed(&v.name, s);
                slots.push(Slot::Check);
            }
            if let Some(lane) = v.lane_request {
                b.change_lane(&v.name, lane as u8, dt);
                slots.push(Slot::Check);
            }
        }
        self.step += 1;
        b.sim_step(0.0);
        slots.push(Slot::Subscriptions);
        for v in &mut self.vehicles {
            v.lane_request = None;
        }
        self.raw_collisions.clear();
        self.collisions.clear();
        self.run(&b, &slots)?;
        self.convert_collisions()
    }

    /// Turns SUMO's collision list into [`Collision`]s of externally controlled vehicles.
    fn convert_collisions(&mut self) -> Result<()> {
        if self.raw_collisions.is_empty() {
            return Ok(());
        }
        let raw = std::mem::take(&mut self.raw_collisions);
        let mut found = Vec::new();
        for c in &raw {
            let collider = self.intern(&c.collider);
            let victim = self.intern(&c.victim);
            if self.vehicles[collider as usize].external() {
                found.push((collider, victim, CollisionSide::Leader, &c.lane));
            }
            if self.vehicles[victim as usize].external() {
                found.push((victim, collider, CollisionSide::Follower, &c.lane));
            }
        }
        let time = self.time();
        for (vehicle, other, side, lane) in found {
            if self
                .collisions
                .iter()
                .any(|o| o.vehicle == vehicle && o.other == other)
            {
                continue;
            }
            let me = self.vehicle(vehicle).ok();
            let them = self.vehicle(other).ok();
            let gap = match (me, them, side) {
                (Some(a), Some(b), CollisionSide::Leader) => b.pos - b.length - a.pos,
                (Some(a), Some(b), CollisionSide::Follower) => a.pos - a.length - b.pos,
                _ => 0.0,
            };
            let lane = lane_of(lane).or(me.map(|m| m.lane)).unwrap_or(0);
            self.collisions.push(Collision {
                time,
                vehicle,
                other,
                side,
                gap,
                lane,
            });
        }
        self.raw_collisions = raw;
        Ok(())
    }

    fn lane_neighbours(
        &self,
        lane: usize,
        entries: &[Option<(String, f64)>; 2],
        own: &Veh,
        own_speed: f64,
    ) -> LaneNeighbours {
        let range = self.cfg.sensing_range;
        let make = |e: &Option<(String, f64)>, leader: bool| -> Neighbour {
            let Some((name, dist)) = e else {
                return Neighbour::absent(range, own_speed);
            };
            let Some(&nid) = self.by_name.get(name) else {
                return Neighbour::absent(range, own_speed);
            };
            let n = &self.vehicles[nid as usize];
            // SUMO leaves out the minGap of the following vehicle.
            let gap = dist + if leader { own.min_gap } else { n.min_gap };
            let speed = match n.speed {
                Some((s, v)) if s == self.step => v,
                _ => return Neighbour::absent(range, own_speed),
            };
            if gap > range {
                return Neighbour::absent(range, own_speed);
            }
            Neighbour {
                id: Some(nid),
                gap,
                speed,
            }
        };
        LaneNeighbours {
            lane,
            leader: make(&entries[0], true),
            follower: make(&entries[1], false),
        }
    }
}

impl Backend for SumoBackend {
    fn name(&self) -> &'static str {
        "sumo"
    }

    fn config(&self) -> &SimConfig {
        &self.cfg
    }

    fn reset(&mut self, seed: u64) -> Result<()> {
        let mut args = self.args.clone();
        args.push("--seed".into());
        args.push(files::sumo_seed(seed).to_string());
        let mut b = Batch::new();
        b.load(&args);
        self.exchange_ok(&b)?;
        self.seed = seed;
        self.step = 0;
        self.vehicles.clear();
        self.by_name.clear();
        self.pending.clear();
        self.pending_slots.clear();
        self.collisions.clear();
        self.raw_collisions.clear();
        self.subscribe_sim()
    }

    fn step(&mut self) -> Result<()> {
        self.do_step()?;
        // Vehicles added before this step that SUMO has just inserted: their state and, now that
        // they are on the road, their neighbours.
        let fresh: Vec<VehicleId> = (0..self.vehicles.len() as VehicleId)
            .filter(|&id| {
                let v = &self.vehicles[id as usize];
                v.external() && v.on_road() && v.state.is_none_or(|(s, _)| s != self.step)
            })
            .collect();
        if !fresh.is_empty() {
            let mut b = Batch::new();
            let mut slots = Vec::new();
            for &id in &fresh {
                self.subscribe_external(&mut b, &mut slots, id);
            }
            self.run(&b, &slots)?;
        }
        Ok(())
    }

    fn advance(&mut self, steps: u64) -> Result<()> {
        let busy = self
            .vehicles
            .iter()
            .any(|v| !v.gone && (v.external() || v.pending))
            || !self.pending.is_empty();
        if busy || steps <= 1 {
            for _ in 0..steps {
                self.step()?;
            }
            return Ok(());
        }
        // Nobody to command: one round trip for all the steps.
        let mut b = Batch::new();
        b.sim_step((self.step + steps) as f64 * self.cfg.dt);
        self.step += steps;
        self.run(&b, &[Slot::Subscriptions])?;
        // Vehicles that left in between are found out on their next query.
        Ok(())
    }

    fn steps(&self) -> u64 {
        self.step
    }

    fn add_vehicle(&mut self, spec: VehicleSpec) -> Result<VehicleId> {
        self.check_lane(spec.lane)?;
        let external = spec.control != Control::Model;
        let length = spec.validate(&self.cfg)?;
        let id = self.vehicles.len() as VehicleId;
        let name = format!("v{id}");
        let (vtype, arrival) = if external {
            (files::EGO_TYPE, "max".to_string())
        } else {
            (
                files::TRAFFIC_TYPE,
                format!("{}", files::traffic_arrival_pos(&self.cfg)),
            )
        };
        self.pending.add_vehicle(
            &name,
            files::ROUTE,
            vtype,
            "now",
            &spec.lane.to_string(),
            &format!("{}", spec.pos),
            &format!("{}", spec.speed),
            &arrival,
        );
        self.pending_slots.push(Slot::Check);
        let factor = match (spec.speed_factor, external) {
            (Some(f), _) => Some(f),
            (None, true) => Some(1.0),
            (None, false) => None,
        };
        if let Some(f) = factor {
            self.pending.set_speed_factor(&name, f);
            self.pending_slots.push(Slot::Check);
        }
        if external {
            let safety = self.cfg.ego.safety;
            self.pending.set_speed_mode(&name, safety.sumo_speed_mode());
            self.pending_slots.push(Slot::Check);
            self.pending
                .set_lane_change_mode(&name, safety.sumo_lane_change_mode());
            self.pending_slots.push(Slot::Check);
        }
        let max_speed = factor.map(|f| {
            let v = self.cfg.road.speed_limit * f;
            if external {
                v
            } else {
                v.min(self.cfg.traffic.max_speed)
            }
        });
        let interned = self.intern(&name);
        debug_assert_eq!(interned, id);
        let v = &mut self.vehicles[id as usize];
        v.control = spec.control;
        v.length = length;
        v.min_gap = if external {
            self.ego_min_gap
        } else {
            self.traffic_min_gap
        };
        v.max_speed = max_speed;
        v.pending = true;
        v.command = match spec.control {
            Control::Model => None,
            Control::Acceleration => Some(ExtCommand::Accel(0.0)),
            Control::Speed => Some(ExtCommand::Speed(spec.speed)),
        };
        Ok(id)
    }

    fn flush_insertions(&mut self) -> Result<()> {
        let waiting: Vec<VehicleId> = (0..self.vehicles.len() as VehicleId)
            .filter(|&id| {
                let v = &self.vehicles[id as usize];
                v.pending && !v.gone
            })
            .collect();
        if waiting.is_empty() {
            return Ok(());
        }
        // SUMO inserts after the step's lane changes: keep the traffic from changing into a region
        // just cleared for the new vehicles during that step (the embedded simulator places them
        // at once), then give it SUMO's default lane-change mode back.
        let frozen = if self.cfg.road.lanes > 1 && self.cfg.lane_change.enabled {
            let mut b = Batch::new();
            b.get_vehicle(var::ID_LIST, "");
            match self.exchange_ok(&b)?.pop() {
                Some(Value::StrList(names)) => names
                    .into_iter()
                    .filter(|n| {
                        self.by_name
                            .get(n)
                            .is_none_or(|&id| !self.vehicles[id as usize].external())
                    })
                    .collect(),
                other => {
                    return Err(SimError::TraciProtocol(format!(
                        "vehicle ID list answered {other:?}"
                    )));
                }
            }
        } else {
            Vec::new()
        };
        for n in &frozen {
            self.pending.set_lane_change_mode(n, 0);
            self.pending_slots.push(Slot::Ignore);
        }
        self.step()?;
        for n in &frozen {
            self.pending
                .set_lane_change_mode(n, DEFAULT_LANE_CHANGE_MODE);
            self.pending_slots.push(Slot::Ignore);
        }
        let refused: Vec<VehicleId> = waiting
            .into_iter()
            .filter(|&id| self.vehicles[id as usize].pending)
            .collect();
        if refused.is_empty() {
            return Ok(());
        }
        // Take them out again so that they do not appear later.
        let mut b = Batch::new();
        for &id in &refused {
            let v = &mut self.vehicles[id as usize];
            v.gone = true;
            b.remove(&v.name);
        }
        let _ = self.exchange(&b)?;
        Err(SimError::Placement(format!(
            "SUMO did not insert vehicle(s) {refused:?}: the place is occupied or unsafe to enter"
        )))
    }

    fn clear_region(&mut self, lane: usize, from: f64, to: f64) -> Result<usize> {
        self.check_lane(lane)?;
        let mut b = Batch::new();
        b.get_vehicle(var::ID_LIST, "");
        let names = match self.exchange_ok(&b)?.pop() {
            Some(Value::StrList(n)) => n,
            other => {
                return Err(SimError::TraciProtocol(format!(
                    "vehicle ID list answered {other:?}"
                )));
            }
        };
        let mut b = Batch::new();
        for n in &names {
            b.get_vehicle(var::LANE_INDEX, n);
            b.get_vehicle(var::LANE_POSITION, n);
        }
        let replies = self.exchange_ok(&b)?;
        let mut doomed = Vec::new();
        for (n, pair) in names.iter().zip(replies.chunks(2)) {
            let (Some(l), Some(p)) = (pair.first(), pair.get(1)) else {
                continue;
            };
            let (l, p) = (expect_int(l)?, expect_f64(p)?);
            let id = self.intern(n);
            if l == lane as i32 && p >= from && p <= to && !self.vehicles[id as usize].external() {
                doomed.push(id);
            }
        }
        if doomed.is_empty() {
            return Ok(0);
        }
        let mut b = Batch::new();
        for &id in &doomed {
            b.remove(&self.vehicles[id as usize].name);
        }
        self.exchange_ok(&b)?;
        for &id in &doomed {
            self.vehicles[id as usize].gone = true;
        }
        Ok(doomed.len())
    }

    fn set_acceleration(&mut self, id: VehicleId, accel: f64) -> Result<f64> {
        if !accel.is_finite() {
            return Err(SimError::NonFiniteCommand {
                what: "acceleration",
                value: accel,
                vehicle: id,
            });
        }
        let a = accel.clamp(self.cfg.ego.a_min, self.cfg.ego.a_max);
        let v = self.get(id)?;
        if !v.external() {
            return Err(SimError::NotExternallyControlled(id));
        }
        let v = &mut self.vehicles[id as usize];
        v.control = Control::Acceleration;
        v.command = Some(ExtCommand::Accel(a));
        Ok(a)
    }

    fn set_speed(&mut self, id: VehicleId, speed: f64) -> Result<()> {
        if !speed.is_finite() {
            return Err(SimError::NonFiniteCommand {
                what: "speed",
                value: speed,
                vehicle: id,
            });
        }
        let v = self.get(id)?;
        if !v.external() {
            return Err(SimError::NotExternallyControlled(id));
        }
        let v = &mut self.vehicles[id as usize];
        v.control = Control::Speed;
        v.command = Some(ExtCommand::Speed(speed.max(0.0)));
        Ok(())
    }

    fn request_lane_change(&mut self, id: VehicleId, lane: usize) -> Result<()> {
        self.check_lane(lane)?;
        let cur = self.vehicle(id)?.lane;
        if lane.abs_diff(cur) != 1 {
            return Err(SimError::Placement(format!(
                "lane {lane} is not adjacent to lane {cur}"
            )));
        }
        if !self.vehicles[id as usize].external() {
            return Err(SimError::NotExternallyControlled(id));
        }
        self.vehicles[id as usize].lane_request = Some(lane);
        Ok(())
    }

    fn vehicle(&mut self, id: VehicleId) -> Result<VehicleState> {
        let v = self.get(id)?;
        if v.pending {
            return Err(SimError::Placement(format!(
                "vehicle {id} waits for insertion by SUMO; call flush_insertions first"
            )));
        }
        if let Some((s, st)) = v.state
            && s == self.step
        {
            return Ok(st);
        }
        let mut b = Batch::new();
        let mut slots = Vec::new();
        self.push_state_queries(&mut b, &mut slots, id);
        self.run(&b, &slots)?;
        match self.vehicles[id as usize].state {
            Some((s, st)) if s == self.step && !self.vehicles[id as usize].gone => Ok(st),
            _ => {
                self.vehicles[id as usize].gone = true;
                Err(SimError::UnknownVehicle(id))
            }
        }
    }

    fn neighbours(&mut self, id: VehicleId) -> Result<Neighbours> {
        let state = self.vehicle(id)?;
        let step = self.step;
        if let Some((s, n)) = self.vehicles[id as usize].neighbours
            && s == step
        {
            return Ok(n);
        }
        if self.vehicles[id as usize]
            .raw
            .as_ref()
            .is_none_or(|(s, _)| *s != step)
        {
            let mut b = Batch::new();
            let mut slots = Vec::new();
            self.push_neighbour_queries(&mut b, &mut slots, id);
            self.run(&b, &slots)?;
        }
        let Some((_, raw)) = self.vehicles[id as usize].raw.clone() else {
            return Err(SimError::UnknownVehicle(id));
        };
        // Speeds not yet known this step: one more round trip.
        let mut b = Batch::new();
        let mut slots = Vec::new();
        for (name, _) in raw
            .own
            .iter()
            .chain(raw.left.iter())
            .chain(raw.right.iter())
            .flatten()
        {
            let nid = self.intern(name);
            let n = &self.vehicles[nid as usize];
            if n.speed.is_none_or(|(s, _)| s != step) {
                b.get_vehicle(var::SPEED, name);
                slots.push(Slot::Speed(nid));
            }
        }
        if !b.is_empty() {
            self.run(&b, &slots)?;
        }
        let own = &self.vehicles[id as usize];
        let lanes = self.cfg.road.lanes;
        let l = state.lane;
        let n = Neighbours {
            own: self.lane_neighbours(l, &raw.own, own, state.speed),
            left: (l + 1 < lanes).then(|| self.lane_neighbours(l + 1, &raw.left, own, state.speed)),
            right: l
                .checked_sub(1)
                .map(|r| self.lane_neighbours(r, &raw.right, own, state.speed)),
        };
        self.vehicles[id as usize].neighbours = Some((step, n));
        Ok(n)
    }

    fn collisions(&self) -> &[Collision] {
        &self.collisions
    }
}

impl std::fmt::Debug for SumoBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SumoBackend")
            .field("version", &self.version)
            .field("seed", &self.seed)
            .field("step", &self.step)
            .field("vehicles", &self.vehicles.len())
            .field("dir", &self.files.path())
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lane_index_from_sumo_lane_id() {
        assert_eq!(lane_of("e_0"), Some(0));
        assert_eq!(lane_of("e_12"), Some(12));
        assert_eq!(lane_of("e"), None);
    }

    #[test]
    fn backend_is_send() {
        fn send<T: Send>() {}
        send::<SumoBackend>();
    }
}
