//! `gesturec simulate`: input → program → IR (on the scene) → simulated run → final scene.
//!
//! Takes: a `.gest` script (or a gesturec-ir JSON file, run as it is), a scene,
//! the while-loop guard, `--trace`.
//! Gives: the final scene (gesturec-scene JSON) on stdout or `-o`; with
//! `--trace`, one line per executed move on stderr; diagnostics on stderr.
//! Exit 1 on a compile or runtime error.
//! Must never: implement a stage itself; it only chains library calls.

use super::compile::{
    compile_input, program_from_input, read_scene, report, sniff, Input, InputKind, SessionArgs,
    Sniffed,
};
use clap::Args;
use gesturec::diagnostics::Source;
use gesturec::options::{write_output, Failure};
use gesturec::simulate::{self, SimOptions};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// The program: a `.gest` script, a gesturec-ir JSON file (`gesturec compile --emit ir`) or a
    /// landmark session, told apart by content (`-` for stdin).
    pub input: PathBuf,
    /// The start scene (gesturec-scene JSON, see docs/scene.md).
    #[arg(long)]
    pub scene: PathBuf,
    /// Write the final scene to this file instead of stdout (through a temporary file renamed at
    /// the end; an output that is one of the inputs is refused).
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

/// The program to run, read once: IR JSON as it is, else a script or session compiled on the scene.
fn read_program(
    args: &SimulateArgs,
    scene: &gesturec::world::scene::Scene,
) -> Result<(gesturec::ir::Program, Option<Input>), Failure> {
    let path = args.input.as_path();
    let name = gesturec::io::display_name(path);
    let (head, reader) =
        gesturec::io::open_sniffed(path).map_err(|e| Failure::from_plain(e, &name))?;
    let limits = args.session.model.limits.io();
    let whole = |reader| {
        gesturec::io::read_capped(reader, &name, &limits)
            .and_then(|b| gesturec::io::utf8(b, &name))
            .map_err(|e| Failure::from_plain(e, &name))
    };
    let input = match sniff(&head) {
        Sniffed::Other(f) if f == gesturec::ir::FORMAT => {
            let text = whole(reader)?;
            let ir = gesturec::ir::Program::from_json(&text).map_err(|ds| {
                let ds = gesturec::Diagnostics(
                    ds.0.into_iter()
                        .map(|mut d| {
                            if d.labels.is_empty() {
                                d.message = format!("{name}: {}", d.message);
                            }
                            d
                        })
                        .collect(),
                );
                report(
                    &ds,
                    Source::Script {
                        name: &name,
                        text: &text,
                    },
                );
                Failure::Rejected
            })?;
            return Ok((ir, None));
        }
        Sniffed::Other(f) => {
            let d = gesturec::Diagnostic::unlocated(
                "E0506",
                gesturec::diagnostics::Severity::Error,
                format!("{name} is a {f} file (JSON with \"format\": \"{f}\"), not a program: expected gesturec-ir, a .gest script or a landmark session"),
            )
            .with_help("the program comes first, the scene after --scene: `gesturec simulate PROGRAM --scene SCENE.json`");
            report(
                &gesturec::Diagnostics::one(d),
                Source::Session { name: &name },
            );
            return Err(Failure::Rejected);
        }
        Sniffed::Session => {
            let out = super::tokens::session_tokens_from(
                reader,
                &name,
                &args.session.model,
                &args.session.dwell,
                false,
            )?;
            Input {
                name: name.clone(),
                kind: InputKind::Session { tokens: out.tokens },
            }
        }
        Sniffed::Script | Sniffed::NotUtf8 => Input {
            name: name.clone(),
            kind: InputKind::Script {
                text: whole(reader)?,
            },
        },
    };
    let program = program_from_input(&input)?;
    Ok((compile_input(&input, &program, scene)?, Some(input)))
}

pub fn run(args: SimulateArgs) -> Result<(), Failure> {
    let mut inputs = vec![args.input.as_path(), args.scene.as_path()];
    inputs.extend(args.session.model.calibration.as_deref());
    gesturec::options::refuse_same_file(args.output.as_deref(), &inputs)?;
    if gesturec::io::is_stdin(&args.input) && gesturec::io::is_stdin(&args.scene) {
        return Err(Failure::usage(
            "only one input can be stdin (`-`): the program or the scene",
        ));
    }
    let scene = read_scene(&args.scene, &args.session.model.limits.io())?;
    let name = gesturec::io::display_name(&args.input);
    let (ir, input) = read_program(&args, &scene)?;
    let opts = SimOptions {
        max_iterations: args.max_iterations,
        ..SimOptions::default()
    };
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
            let source = input
                .as_ref()
                .map_or(Source::Session { name: &name }, Input::source);
            report(&ds, source);
            Err(Failure::Rejected)
        }
    }
}
