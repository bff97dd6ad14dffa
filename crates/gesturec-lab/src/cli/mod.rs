//! The lab's subcommands, flattened into the `gesturec` binary: synthesis
//! (`synth`, `synth-poses`, `synth-idle`), evaluation (`eval-classifier`,
//! `eval-tokens`, `eval-real`) and benchmarking (`bench-session`).
//!
//! Takes: parsed arguments.
//! Gives: one subcommand run, its [`Failure`] mapped to the exit code by the binary.
//! Must never: hold synthesis or evaluation logic (that is the lab's library modules).

mod bench_session;
mod eval_classifier;
mod eval_real;
mod eval_tokens;
pub mod synth;

use clap::Subcommand;
use gesturec::options::Failure;

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Write a labelled synthetic training set of hand poses (features, optionally landmarks).
    SynthPoses(synth::SynthPosesArgs),
    /// Turn a `.gest` script into a realistic synthetic landmark session (gesturec-session JSONL).
    Synth(synth::SynthArgs),
    /// Write a synthetic session of idle and thinking motion with no intended gesture.
    SynthIdle(synth::SynthIdleArgs),
    /// Measure the pose classifier on held-out synthetic hands: accuracy, latency, throughput.
    EvalClassifier(eval_classifier::EvalClassifierArgs),
    /// Measure token accuracy, latency and false tokens on synthesized sessions.
    EvalTokens(eval_tokens::EvalTokensArgs),
    /// Measure the pose classifier on real people's hands (labelled MediaPipe hands, sessions with expected tokens).
    EvalReal(eval_real::EvalRealArgs),
    /// Measure the landmark pipeline's throughput and memory on a long synthesized session.
    BenchSession(bench_session::BenchSessionArgs),
}

/// Runs one lab subcommand.
pub fn run(cmd: Command) -> Result<(), Failure> {
    match cmd {
        Command::SynthPoses(a) => synth::run_poses(a),
        Command::Synth(a) => synth::run_session(a),
        Command::SynthIdle(a) => synth::run_idle(a),
        Command::EvalClassifier(a) => eval_classifier::run(a),
        Command::EvalTokens(a) => eval_tokens::run(a),
        Command::EvalReal(a) => eval_real::run(a),
        Command::BenchSession(a) => bench_session::run(a),
    }
}
