//! Replays a Krauss platoon in the embedded simulator, the way SUMO's reference run was made.
//!
//! ```text
//! cargo run --release --example replay_platoon -- --input IN.csv --output OUT.csv
//! ```
//!
//! `IN.csv` has the columns of `sumo_krauss_platoon.csv` (see
//! `crates/traffic-sim/tests/data/sumo_krauss_platoon.README.md`); it may hold only the leader's
//! rows and each follower's first row. The leader replays its speeds; the followers are simulated
//! (one lane, 3000 m, 16.67 m/s, SUMO passenger vType with sigma 0). `OUT.csv` gets one row per
//! vehicle per step, ordered by step and then by vehicle as in the input, with 10 decimals.

use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use lanechange::traffic_sim::platoon;

#[derive(Parser)]
#[command(about = "Replay a Krauss platoon (SUMO reference format) in the embedded simulator")]
struct Args {
    /// Input CSV: the leader's rows and at least each follower's first row.
    #[arg(long)]
    input: PathBuf,
    /// Output CSV: every vehicle at every step.
    #[arg(long)]
    output: PathBuf,
}

fn run(args: &Args) -> Result<usize, String> {
    let file = File::open(&args.input)
        .map_err(|e| format!("cannot open {}: {e}", args.input.display()))?;
    let rows = platoon::read_rows(file).map_err(|e| format!("{}: {e}", args.input.display()))?;
    let out = platoon::replay(&rows).map_err(|e| e.to_string())?;
    let file = File::create(&args.output)
        .map_err(|e| format!("cannot create {}: {e}", args.output.display()))?;
    platoon::write_rows(BufWriter::new(file), &out).map_err(|e| e.to_string())?;
    Ok(out.len())
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(n) => {
            eprintln!("wrote {n} rows to {}", args.output.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
