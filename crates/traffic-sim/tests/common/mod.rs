//! Shared by the platoon tests: the committed SUMO reference and what a replay may see of it.
// Each test binary that includes this module uses only part of it.
#![allow(dead_code)]

use std::fs::File;

use traffic_sim::platoon::{PlatoonRow, read_rows};

/// `tests/data/sumo_krauss_platoon.csv`, made by real SUMO 1.28.
pub fn reference() -> Vec<PlatoonRow> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/sumo_krauss_platoon.csv"
    );
    read_rows(File::open(path).expect("reference CSV is committed")).expect("reference CSV parses")
}

/// The leader's rows and each follower's first row: all a replay may see.
pub fn input_of(reference: &[PlatoonRow]) -> Vec<PlatoonRow> {
    let mut seen = std::collections::HashSet::new();
    reference
        .iter()
        .filter(|r| r.vehicle == "leader" || seen.insert(r.vehicle.clone()))
        .cloned()
        .collect()
}
