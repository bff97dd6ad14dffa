//! The `gesturec` binary's integration tests, one binary: every subcommand through
//! the real executable, exit codes, and bundled sessions end to end.

mod bad_inputs;
mod circle_redis;
mod cli_compile;
mod e2e_sessions;
mod hands_classify;
mod live_cli;
mod photos;
mod semantics_cli;
mod session_cli;
