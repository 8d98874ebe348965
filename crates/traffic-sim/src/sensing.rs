//! What a vehicle senses around it: leader and follower in its own lane and in each adjacent lane.
//!
//! Convention for an absent neighbour (none on the road within [`crate::SimConfig::sensing_range`]):
//! `id` is `None` (the flag), `gap` equals the sensing range and `speed` equals the observer's own
//! speed, so that the relative speed is zero. Callers that need another encoding (the MPC's "far
//! vehicle", say) test [`Neighbour::is_present`].

use crate::sim::VehicleId;

/// One neighbouring vehicle as seen from the observer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbour {
    /// The neighbour, or `None` when no vehicle is within sensing range.
    pub id: Option<VehicleId>,
    /// Bumper-to-bumper gap, m: for a leader its rear minus the observer's front, for a follower the
    /// observer's rear minus its front. Negative when the two overlap.
    pub gap: f64,
    /// The neighbour's speed, m/s.
    pub speed: f64,
}

impl Neighbour {
    /// Whether a vehicle was sensed.
    pub fn is_present(&self) -> bool {
        self.id.is_some()
    }

    pub(crate) fn absent(range: f64, own_speed: f64) -> Self {
        Self {
            id: None,
            gap: range,
            speed: own_speed,
        }
    }
}

/// Leader and follower in one lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaneNeighbours {
    /// The lane these neighbours are on.
    pub lane: usize,
    /// Nearest vehicle ahead.
    pub leader: Neighbour,
    /// Nearest vehicle behind.
    pub follower: Neighbour,
}

/// The six neighbours of a vehicle. `left`/`right` are `None` where the road has no such lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbours {
    /// The observer's own lane.
    pub own: LaneNeighbours,
    /// The lane to the left (higher index), if any.
    pub left: Option<LaneNeighbours>,
    /// The lane to the right (lower index), if any.
    pub right: Option<LaneNeighbours>,
}

impl Neighbours {
    /// The neighbours in `lane` if it is the observer's own or an adjacent lane.
    pub fn in_lane(&self, lane: usize) -> Option<&LaneNeighbours> {
        [Some(&self.own), self.left.as_ref(), self.right.as_ref()]
            .into_iter()
            .flatten()
            .find(|n| n.lane == lane)
    }
}
