//! A small stand-alone driver for the circle subcommands, so this crate can be
//! exercised without building the whole `gesturec` binary (which compiles an
//! ONNX stack). Takes: the same arguments as `gesturec circle...`. Gives: the
//! same outputs and exit codes. Never: differs from the subcommands of
//! `gesturec` (it calls the same `cli::run`).

use clap::Parser;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(name = "gesturec-circle", about = "The circle subcommands of gesturec")]
struct Cli {
    #[command(subcommand)]
    cmd: gesturec_circle::cli::Command,
}

fn main() -> ExitCode {
    gesturec_circle::cli::run(Cli::parse().cmd)
}
