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

/// `gesturec ARGS` (the binary under test), which must exit 0: its stdout.
pub(crate) fn gesturec_ok<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Vec<u8> {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gesturec"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "gesturec {:?}: {}",
        args.iter().map(|a| a.as_ref()).collect::<Vec<_>>(),
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}
