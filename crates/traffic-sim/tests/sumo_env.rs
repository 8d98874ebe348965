//! `SUMO_BINARY` names the binary to run: one that does not exist is an error, not a silent
//! fallback to another SUMO. Alone in its test binary because it sets the environment.
#![cfg(feature = "sumo")]

use traffic_sim::SimError;
use traffic_sim::sumo::SumoOptions;

#[test]
fn a_missing_sumo_binary_is_an_error_not_a_fallback() {
    // SAFETY: the only test in this binary, so no other thread reads the environment.
    unsafe { std::env::set_var("SUMO_BINARY", "/nonexistent/sumo") };
    match SumoOptions::default().find_binary() {
        Err(SimError::SumoNotFound { hint }) => {
            assert!(hint.contains("SUMO_BINARY=/nonexistent/sumo"), "{hint}");
            assert!(hint.contains("scripts/install-sumo.sh"), "{hint}");
        }
        other => panic!("expected SumoNotFound, got {other:?}"),
    }
}
