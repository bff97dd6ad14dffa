//! `gesturec simulate`: input → program → IR (on the scene) → simulated run → final scene.
//!
//! Takes: a `.gest` script (or a gesturec-ir JSON file, run as it is), a scene,
//! the while-loop guard, `--trace`.
//! Gives: the final scene (gesturec-scene JSON) on stdout or `-o`; with
//! `--trace`, one line per executed move on stderr; diagnostics on stderr.
//! Exit 1 on a compile or runtime error.
//! Must never: implement a stage itself; it only chains library calls.

use super::compile::{compile_input, program_from_input, read_input, read_scene, report, Input, SessionArgs};
use gesturec::diagnostics::Source;
use gesturec::options::{write_output, Failure};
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
    #[command(flatten)]
    pub session: SessionArgs,
}

/// The text of `path` when it is a gesturec-ir file (run as it is), else None.
fn read_ir_file(path: &std::path::Path) -> Result<Option<String>, Failure> {
    use std::io::Read;
    let mut f = std::fs::File::open(path).map_err(|e| Failure::io(path, e))?;
    let mut head = [0u8; 256];
    let n = f.read(&mut head).map_err(|e| Failure::io(path, e))?;
    let head = String::from_utf8_lossy(&head[..n]);
    if !(head.trim_start().starts_with('{') && head.contains("gesturec-ir")) {
        return Ok(None);
    }
    std::fs::read_to_string(path).map(Some).map_err(|e| Failure::io(path, e))
}

pub fn run(args: SimulateArgs) -> Result<(), Failure> {
    let scene = read_scene(&args.scene)?;
    let name = args.input.display().to_string();
    let (ir, input) = match read_ir_file(&args.input)? {
        Some(text) => {
            let ir = gesturec::ir::Program::from_json(&text).map_err(|ds| {
                report(&ds, Source::Script { name: &name, text: &text });
                Failure::Rejected
            })?;
            (ir, None)
        }
        None => {
            let input = read_input(&args.input, &args.session)?;
            let program = program_from_input(&input)?;
            (compile_input(&input, &program, &scene)?, Some(input))
        }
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
            // Spans of an IR file point into the script it was compiled from, which is not here.
            let source = input.as_ref().map_or(Source::Session { name: &name }, Input::source);
            report(&ds, source);
            Err(Failure::Rejected)
        }
    }
}
