use clap::Parser;

/// gesturec: hand-gesture landmark streams to robot programs.
#[derive(Parser, Debug)]
#[command(name = "gesturec", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(clap::Subcommand, Debug)]
enum Cmd {
    #[command(flatten)]
    Circle(gesturec_circle::cli::Command),
}

fn main() -> std::process::ExitCode {
    match Cli::parse().command {
        Cmd::Circle(c) => gesturec_circle::cli::run(c),
    }
}
