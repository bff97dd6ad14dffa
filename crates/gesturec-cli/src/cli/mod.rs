//! The command line: argument parsing, dispatch, exit codes.
//!
//! Takes: the process arguments.
//! Gives: one subcommand run, its output on stdout (or `-o`), diagnostics on
//! stderr, and the exit code: 0 ok, 1 the input was rejected, 2 usage or I/O error.
//! Must never: hold pipeline logic (that lives in the library's stage folders)
//! or panic on bad input.

mod check_session;
mod classify;
mod compile;
mod live;
mod simulate;
mod tokens;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// gesturec: compile hand gestures (landmark streams or `.gest` scripts) into robot programs.
#[derive(Parser, Debug)]
#[command(name = "gesturec", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Compile a `.gest` script or a landmark session: print its tokens, AST, IR, BehaviorTree XML or listing.
    Compile(compile::CompileArgs),
    /// Run a program on a scene and write the final scene (gesturec-scene JSON).
    Simulate(simulate::SimulateArgs),
    #[command(flatten)]
    Tactile(gesturec_tactile::cli::Command),
    #[command(flatten)]
    Circle(gesturec_circle::cli::Command),
    #[command(flatten)]
    Lab(gesturec_lab::cli::Command),
    #[command(flatten)]
    Web(gesturec_web::cli::Command),
    /// Print a landmark session's gesture tokens as `.gest` text (times in comments).
    Tokens(tokens::TokensArgs),
    /// Write per-frame, per-hand pose probabilities of a landmark session as JSON lines.
    Classify(classify::ClassifyArgs),
    /// Check that a landmark session performs a known `.gest` script (same program: exit 0).
    CheckSession(check_session::CheckSessionArgs),
    /// Live teaching: read a landmark stream as it arrives and write events (pose, token, expect, program, ...).
    Live(live::LiveArgs),
}

/// On SIGINT (Ctrl-C), SIGTERM or SIGHUP: delete the temporary files of the outputs
/// still being written (their destinations stay as they were, `gesturec_fsio`), say
/// so, and exit with 128 + the signal's number, as a shell reports a killed command.
/// Without this an interrupted `-o FILE` run left a hidden `.FILE.PID.0.tmp` of
/// whatever it had written (hundreds of megabytes for a long `synth`).
fn on_interrupt_remove_temporaries() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        // No handler (an exotic platform): the default action, as before.
        return;
    };
    let spawned = std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            if let Some(sig) = signals.forever().next() {
                let n = gesturec_fsio::remove_temporaries();
                let name = match sig {
                    SIGINT => "SIGINT",
                    SIGTERM => "SIGTERM",
                    _ => "SIGHUP",
                };
                let outputs = if n == 0 {
                    String::new()
                } else {
                    format!(
                        "; {n} unfinished output{} not written (the files stay as they were)",
                        if n == 1 { "" } else { "s" }
                    )
                };
                eprintln!("gesturec: interrupted ({name}){outputs}");
                std::process::exit(128 + sig);
            }
        });
    drop(spawned);
}

pub fn main() -> ExitCode {
    on_interrupt_remove_temporaries();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.command {
        Command::Compile(a) => compile::run(a),
        Command::Simulate(a) => simulate::run(a),
        // The member crates map their own failures to exit codes.
        Command::Tactile(c) => return gesturec_tactile::cli::run(c),
        Command::Circle(c) => return gesturec_circle::cli::run(c),
        Command::Lab(c) => gesturec_lab::cli::run(c),
        Command::Web(c) => gesturec_web::cli::run(c),
        Command::Tokens(a) => tokens::run(a),
        Command::Classify(a) => classify::run(a),
        Command::CheckSession(a) => check_session::run(a),
        Command::Live(a) => live::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            f.print();
            ExitCode::from(f.exit_code())
        }
    }
}
