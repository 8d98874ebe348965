//! The paper's Tables 3 and 4, as printed there, and the names it uses.

use super::*;

// ---------------------------------------------------------------------------------------------
// The paper's numbers
// ---------------------------------------------------------------------------------------------

/// One row of the paper's Table 3 or 4, as printed there (100 test episodes each).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PaperRow {
    /// The paper's table number (3 or 4).
    pub table: u8,
    /// Traffic flow, veh/s.
    pub density: Density,
    /// Our controller for the paper's row (PASAC, or TLACC for its MPC).
    pub controller: ControllerId,
    /// Collision rate, percent.
    pub collision_pct: f64,
    /// Average speed, m/s.
    pub avg_speed: f64,
    /// Lane changes, total over the 100 episodes.
    pub lane_changes: usize,
    /// Mean episode reward (cost).
    pub reward: f64,
    /// Reward (cost) difference against MPC, percent (0 for MPC itself).
    pub reward_diff_pct: f64,
}

#[expect(
    clippy::too_many_arguments,
    reason = "one argument per column of the paper's table"
)]
pub(super) const fn paper(
    table: u8,
    density: f64,
    controller: ControllerId,
    collision_pct: f64,
    avg_speed: f64,
    lane_changes: usize,
    reward: f64,
    reward_diff_pct: f64,
) -> PaperRow {
    PaperRow {
        table,
        density: Density::known(density),
        controller,
        collision_pct,
        avg_speed,
        lane_changes,
        reward,
        reward_diff_pct,
    }
}

/// The paper's Table 3 (0.11 veh/s): PASAC and MPC.
pub static PAPER_TABLE3: [PaperRow; 2] = [
    paper(3, 0.11, ControllerId::PASAC, 0.0, 14.34, 34, -27.73, 27.90),
    paper(3, 0.11, ControllerId::TLACC, 0.0, 13.95, 25, -38.46, 0.0),
];

/// The paper's Table 4 (0.05 and 0.20 veh/s): PASAC and MPC at each.
pub static PAPER_TABLE4: [PaperRow; 4] = [
    paper(4, 0.05, ControllerId::PASAC, 0.0, 14.40, 24, -25.74, 29.78),
    paper(4, 0.05, ControllerId::TLACC, 0.0, 13.97, 19, -36.66, 0.0),
    paper(4, 0.20, ControllerId::PASAC, 0.2, 14.25, 46, -27.53, 30.63),
    paper(4, 0.20, ControllerId::TLACC, 0.0, 13.92, 33, -39.69, 0.0),
];

/// The paper's row for `controller` at `density`, if the paper reports one.
pub fn paper_row(controller: ControllerId, density: Density) -> Option<&'static PaperRow> {
    PAPER_TABLE3
        .iter()
        .chain(PAPER_TABLE4.iter())
        .find(|r| r.controller.kind() == controller.kind() && r.density == density)
}
