//! Stand-alone runner of the tactile commands (the same ones `gesturec`
//! exposes), so the crate can be exercised and measured on its own.
//!
//! Takes: the command line. Gives: what [`gesturec_tactile::cli::run`] gives
//! (events, diagnostics, the exit code). Must never: do anything but parse
//! the arguments and dispatch.
use clap::Parser;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "gesturec-tactile",
    about = "Tactile nudges: multi-agent interpretation of force impulses"
)]
struct Cli {
    #[command(subcommand)]
    command: gesturec_tactile::cli::Command,
}

fn main() -> ExitCode {
    gesturec_tactile::cli::run(Cli::parse().command)
}
