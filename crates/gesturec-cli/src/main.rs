//! The `gesturec` command line: see `gesturec --help` and `src/cli/`.
mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
