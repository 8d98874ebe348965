//! What an experiment needs from a traffic simulator, as one trait: the embedded [`Simulation`]
//! implements it, and so does real SUMO over TraCI (feature `sumo`, [`crate::sumo`]).
//!
//! The trait speaks the crate's own conventions whatever the backend: vehicle ids are
//! [`VehicleId`]s handed out by [`Backend::add_vehicle`] (and interned for the backend's own
//! traffic), positions are front bumpers in metres from the road start, lanes count from the
//! right (0), and gaps are bumper to bumper with no minGap subtracted.

use crate::config::SimConfig;
use crate::error::{Result, SimError};
use crate::sensing::Neighbours;
use crate::sim::{Collision, Simulation, VehicleId, VehicleSpec, VehicleState};

/// A traffic simulator that can host externally controlled vehicles.
///
/// Queries take `&mut self` because a remote backend answers them over a socket.
pub trait Backend {
    /// Short name for tables and messages (`embedded`, `sumo`).
    fn name(&self) -> &'static str;

    /// The road, traffic and ego settings the backend runs with.
    fn config(&self) -> &SimConfig;

    /// Empties the road and restarts time and all randomness from `seed`.
    fn reset(&mut self, seed: u64) -> Result<()>;

    /// Advances by one step of [`SimConfig::dt`].
    fn step(&mut self) -> Result<()>;

    /// Advances by `steps` steps. A remote backend may do this in one round trip.
    fn advance(&mut self, steps: u64) -> Result<()> {
        for _ in 0..steps {
            self.step()?;
        }
        Ok(())
    }

    /// Steps taken since the last reset.
    fn steps(&self) -> u64;

    /// Fills the freshly reset road with the traffic `seconds` of inflow would have left on it,
    /// without simulating them (see [`Simulation::prefill`]). Returns `false` when the backend
    /// cannot, and the caller simulates the warm-up instead.
    fn prefill(&mut self, seconds: f64) -> Result<bool> {
        let _ = seconds;
        Ok(false)
    }

    /// Simulation time since the last reset, s.
    fn time(&self) -> f64 {
        self.steps() as f64 * self.config().dt
    }

    /// Adds a vehicle. It is on the road after the next [`Backend::flush_insertions`] (at once on
    /// the embedded simulator).
    fn add_vehicle(&mut self, spec: VehicleSpec) -> Result<VehicleId>;

    /// Puts the vehicles added since the last step on the road. The embedded simulator places
    /// them at once, so this does nothing; SUMO inserts vehicles during a simulation step, so its
    /// backend takes one step in which the new vehicles appear, unmoved, at their positions.
    fn flush_insertions(&mut self) -> Result<()> {
        Ok(())
    }

    /// Takes every model-driven vehicle whose front lies in `[from, to]` off `lane`; returns how
    /// many.
    fn clear_region(&mut self, lane: usize, from: f64, to: f64) -> Result<usize>;

    /// Commands the acceleration of an externally controlled vehicle, clipped to the ego bounds;
    /// returns the clipped value.
    fn set_acceleration(&mut self, id: VehicleId, accel: f64) -> Result<f64>;

    /// Commands the speed of an externally controlled vehicle.
    fn set_speed(&mut self, id: VehicleId, speed: f64) -> Result<()>;

    /// Asks for an instantaneous change to the adjacent `lane` at the end of the next step's
    /// movement.
    fn request_lane_change(&mut self, id: VehicleId, lane: usize) -> Result<()>;

    /// The state of vehicle `id`.
    fn vehicle(&mut self, id: VehicleId) -> Result<VehicleState>;

    /// Leader and follower of vehicle `id` in its own and each adjacent lane.
    fn neighbours(&mut self, id: VehicleId) -> Result<Neighbours>;

    /// Collisions of externally controlled vehicles found in the last step.
    fn collisions(&self) -> &[Collision];

    /// Every vehicle on the road, lane by lane (for a renderer). A backend that cannot list
    /// them says so with [`SimError::Unsupported`].
    fn all_vehicles(&mut self) -> Result<Vec<VehicleState>> {
        Err(SimError::Unsupported {
            backend: self.name(),
            what: "listing every vehicle",
        })
    }
}

impl Backend for Simulation {
    fn name(&self) -> &'static str {
        "embedded"
    }
    fn all_vehicles(&mut self) -> Result<Vec<VehicleState>> {
        Ok(Simulation::vehicles(self).collect())
    }
    fn config(&self) -> &SimConfig {
        Simulation::config(self)
    }
    fn reset(&mut self, seed: u64) -> Result<()> {
        Simulation::reset(self, seed);
        Ok(())
    }
    fn step(&mut self) -> Result<()> {
        Simulation::step(self);
        Ok(())
    }
    fn steps(&self) -> u64 {
        Simulation::steps(self)
    }
    fn prefill(&mut self, seconds: f64) -> Result<bool> {
        Simulation::prefill(self, seconds)?;
        Ok(true)
    }
    fn add_vehicle(&mut self, spec: VehicleSpec) -> Result<VehicleId> {
        Simulation::add_vehicle(self, spec)
    }
    fn clear_region(&mut self, lane: usize, from: f64, to: f64) -> Result<usize> {
        Simulation::clear_region(self, lane, from, to)
    }
    fn set_acceleration(&mut self, id: VehicleId, accel: f64) -> Result<f64> {
        Simulation::set_acceleration(self, id, accel)
    }
    fn set_speed(&mut self, id: VehicleId, speed: f64) -> Result<()> {
        Simulation::set_speed(self, id, speed)
    }
    fn request_lane_change(&mut self, id: VehicleId, lane: usize) -> Result<()> {
        Simulation::request_lane_change(self, id, lane)
    }
    fn vehicle(&mut self, id: VehicleId) -> Result<VehicleState> {
        Simulation::vehicle(self, id)
    }
    fn neighbours(&mut self, id: VehicleId) -> Result<Neighbours> {
        Simulation::neighbours(self, id)
    }
    fn collisions(&self) -> &[Collision] {
        Simulation::collisions(self)
    }
}

/// A boxed backend is a backend, so that the choice can be made at run time.
impl<B: Backend + ?Sized> Backend for Box<B> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn config(&self) -> &SimConfig {
        (**self).config()
    }
    fn reset(&mut self, seed: u64) -> Result<()> {
        (**self).reset(seed)
    }
    fn step(&mut self) -> Result<()> {
        (**self).step()
    }
    fn advance(&mut self, steps: u64) -> Result<()> {
        (**self).advance(steps)
    }
    fn steps(&self) -> u64 {
        (**self).steps()
    }
    fn prefill(&mut self, seconds: f64) -> Result<bool> {
        (**self).prefill(seconds)
    }
    fn add_vehicle(&mut self, spec: VehicleSpec) -> Result<VehicleId> {
        (**self).add_vehicle(spec)
    }
    fn flush_insertions(&mut self) -> Result<()> {
        (**self).flush_insertions()
    }
    fn clear_region(&mut self, lane: usize, from: f64, to: f64) -> Result<usize> {
        (**self).clear_region(lane, from, to)
    }
    fn set_acceleration(&mut self, id: VehicleId, accel: f64) -> Result<f64> {
        (**self).set_acceleration(id, accel)
    }
    fn set_speed(&mut self, id: VehicleId, speed: f64) -> Result<()> {
        (**self).set_speed(id, speed)
    }
    fn request_lane_change(&mut self, id: VehicleId, lane: usize) -> Result<()> {
        (**self).request_lane_change(id, lane)
    }
    fn vehicle(&mut self, id: VehicleId) -> Result<VehicleState> {
        (**self).vehicle(id)
    }
    fn neighbours(&mut self, id: VehicleId) -> Result<Neighbours> {
        (**self).neighbours(id)
    }
    fn collisions(&self) -> &[Collision] {
        (**self).collisions()
    }
    fn all_vehicles(&mut self) -> Result<Vec<VehicleState>> {
        (**self).all_vehicles()
    }
}
