//! `gesturec simulate`: input → program → IR (on the scene) → simulated run → final scene.
//!
//! Takes: a `.gest` script (or a gesturec-ir JSON file, run as it is), a scene,
//! the while-loop guard, `--trace`.
//! Gives: the final scene (gesturec-scene JSON) on stdout or `-o`; with
//! `--trace`, one line per executed move on stderr; diagnostics on stderr.
//! Exit 1 on a compile or runtime error.
//! Must never: implement a stage itself; it only chains library calls.

use super::compile::{compile_input, program_from_input, read_input, read_scene, report};
use super::{write_output, Failure};
use clap::Args;
use gesturec::simulate::{self, SimOptions};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// The program: a `.gest` script, or a gesturec-ir JSON file (`gesturec compile --emit ir`).
    pub input: PathBuf,
    /// The start scene (gesturec-scene JSON, see docs/scene.md).
    #[arg(long)]
    pub scene: PathBuf,
    /// Write the final scene to this file instead of stdout.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Print every executed move (step, object, from, to, what it was set on) to stderr.
    #[arg(long)]
    pub trace: bool,
    /// Stop a while loop with a runtime error (E0502) after this many iterations.
    #[arg(long, default_value_t = 100)]
    pub max_iterations: u64,
}

pub fn run(args: SimulateArgs) -> Result<(), Failure> {
    let input = read_input(&args.input)?;
    let scene = read_scene(&args.scene)?;
    let is_ir = input.text.trim_start().starts_with('{') && input.text.contains("gesturec-ir");
    let ir = if is_ir {
        gesturec::ir::Program::from_json(&input.text).map_err(|ds| {
            report(&ds, input.source());
            Failure::Rejected
        })?
    } else {
        let program = program_from_input(&input)?;
        compile_input(&input, &program, &scene)?
    };
    let opts = SimOptions { max_iterations: args.max_iterations, ..SimOptions::default() };
    match simulate::run(&ir, &scene, &opts) {
        Ok(out) => {
            if args.trace {
                for e in &out.trace {
                    eprintln!("{}", e.describe());
                }
            }
            write_output(args.output.as_deref(), &(out.final_scene.to_json() + "\n"))
        }
        Err(ds) => {
            report(&ds, input.source());
            Err(Failure::Rejected)
        }
    }
}
