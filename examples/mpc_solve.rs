//! Line-oriented JSON front end to the TLACC MPC, with the default configuration.
//!
//! Each stdin line is one request and gets exactly one stdout line, flushed
//! immediately, so the program can be driven interactively or from another
//! process:
//!
//! ```text
//! {"lane":"current","x0":[30,20,13.89,12.89,13,0,0]}
//!   -> {"status":"solved","cost":11.75...,"u":[0.0,0.0,0.0,0.0,0.0]}
//! {"x_current":[12,30,13,9,13,0,0],"x_target":[25,25,13,13,13,0,0]}
//!   -> {"change":true,"cost_current":...,"cost_target":...,"accel":...}
//! ```
//!
//! `x0 = [d_p, d_f, v_ego, v_p, v_f, a, j]` with the neighbours' absolute
//! speeds. An absent neighbour must be sent as a far vehicle (gap 1000 m at
//! the ego's speed). `cost` is the forward-simulated cost of the returned
//! plan; `cost_target` is `null` when the current lane was cheap enough that
//! the target lane was not solved. A malformed line yields
//! `{"error":"..."}`; a solver failure yields
//! `{"error":"...","status":"<solver status>","fallback_accel":a}` with the
//! crate's safe braking fallback. Either way the next line is still served.
//!
//! Run with `cargo run --release --example mpc_solve`.

use std::io::{self, BufRead, Write};

use serde::{Deserialize, Serialize};
use serde_json::Value;
use tlacc_mpc::{LaneKind, MpcError, State, Tlacc, TlaccConfig};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SolveRequest {
    lane: LaneKind,
    x0: [f64; 7],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DecideRequest {
    x_current: [f64; 7],
    x_target: [f64; 7],
}

// Replies are structs rather than `json!` maps so that the keys come out
// in the documented order.
#[derive(Serialize)]
#[serde(untagged)]
enum Reply {
    Solved {
        status: &'static str,
        cost: f64,
        u: Vec<f64>,
    },
    Decision {
        change: bool,
        cost_current: f64,
        cost_target: Option<f64>,
        accel: f64,
    },
    Error {
        error: String,
        #[serde(skip_serializing_if = "Option::is_none")]
        status: Option<&'static str>,
        #[serde(skip_serializing_if = "Option::is_none")]
        fallback_accel: Option<f64>,
    },
}

fn error(message: String) -> Reply {
    Reply::Error {
        error: message,
        status: None,
        fallback_accel: None,
    }
}

fn error_reply(err: &MpcError) -> Reply {
    Reply::Error {
        error: err.to_string(),
        status: err.solve_status().map(|s| s.as_str()),
        fallback_accel: err.fallback_accel(),
    }
}

fn handle(tlacc: &mut Tlacc, line: &str) -> Reply {
    let value: Value = match serde_json::from_str(line) {
        Ok(v) => v,
        Err(e) => return error(format!("invalid JSON: {e}")),
    };
    // Dispatch on the keys first, so that a malformed request of either
    // kind gets an error naming what is wrong with it, not serde's
    // "did not match any variant".
    let has = |key: &str| value.get(key).is_some();
    if has("lane") || has("x0") {
        let req: SolveRequest = match serde_json::from_value(value) {
            Ok(r) => r,
            Err(e) => return error(format!("bad solve request: {e}")),
        };
        let mpc = match req.lane {
            LaneKind::Current => tlacc.current_lane(),
            LaneKind::Target => tlacc.target_lane(),
        };
        match mpc.solve(&State::from_array(req.x0)) {
            Ok(plan) => Reply::Solved {
                status: "solved",
                cost: plan.cost,
                u: plan.u,
            },
            Err(e) => error_reply(&e),
        }
    } else if has("x_current") || has("x_target") {
        let req: DecideRequest = match serde_json::from_value(value) {
            Ok(r) => r,
            Err(e) => return error(format!("bad decision request: {e}")),
        };
        let (xc, xt) = (
            State::from_array(req.x_current),
            State::from_array(req.x_target),
        );
        match tlacc.decide(&xc, &xt) {
            Ok(d) => Reply::Decision {
                change: d.change,
                cost_current: d.cost_current,
                cost_target: d.cost_target,
                accel: d.accel,
            },
            Err(e) => error_reply(&e),
        }
    } else {
        error(r#"expected {"lane","x0"} or {"x_current","x_target"}"#.to_string())
    }
}

fn main() -> io::Result<()> {
    let mut tlacc = match Tlacc::new(&TlaccConfig::default()) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("mpc_solve: cannot build the controller: {e}");
            std::process::exit(1);
        }
    };
    let stdin = io::stdin();
    let mut out = io::stdout().lock();
    for line in stdin.lock().lines() {
        let reply = match line {
            Ok(line) => handle(&mut tlacc, &line),
            // Not UTF-8: answer this line and keep going.
            Err(e) if e.kind() == io::ErrorKind::InvalidData => {
                error(format!("unreadable line: {e}"))
            }
            Err(e) => return Err(e),
        };
        // Serialising these structs cannot fail: every float is finite
        // (the crate rejects non-finite costs) and all keys are strings.
        let text = serde_json::to_string(&reply)
            .unwrap_or_else(|e| format!(r#"{{"error":"cannot encode reply: {e}"}}"#));
        writeln!(out, "{text}")?;
        out.flush()?;
    }
    Ok(())
}
