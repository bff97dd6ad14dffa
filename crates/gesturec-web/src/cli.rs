//! CLI: the `report` subcommand, flattened into the `gesturec` binary.
//!
//! Takes: command-line arguments and the files they name.
//! Gives: the report file (or stdout), diagnostics of rejected input on
//! stderr, exit codes 0 (ok), 1 (input rejected), 2 (usage or I/O error).
//! Must never: panic on outside input.

use clap::{Args, Subcommand};
use gesturec::diagnostics::{render_all, Error, Source};
use gesturec::options::{
    load_classifier, report as print_diagnostics, write_output, DwellArgs, Failure, ModelArgs,
};
use gesturec::world::scene::Scene;
use std::path::{Path, PathBuf};

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Write one self-contained HTML report of a landmark session: pose probabilities over time
    /// per hand (SVG, tokens and dwell windows marked), the scene from above with every ray,
    /// group and move, the program, its checked listing and its diagnostics.
    Report(ReportArgs),
}

#[derive(Args, Debug)]
pub struct ReportArgs {
    /// The landmark session: gesturec-session or MediaPipe JSONL.
    pub session: PathBuf,
    /// The scene (gesturec-scene JSON) the gestures point into.
    #[arg(long)]
    pub scene: PathBuf,
    /// Write the HTML to this file instead of stdout.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub dwell: DwellArgs,
}

/// Reads a scene file: exit 2 if it cannot be read, 1 (diagnostics printed) if it is invalid.
pub fn read_scene(path: &Path) -> Result<Scene, Failure> {
    let text = std::fs::read_to_string(path).map_err(|e| Failure::io(path, e))?;
    Scene::from_json(&text).map_err(|ds| {
        let name = path.display().to_string();
        eprint!(
            "{}",
            render_all(
                &ds,
                Source::Script {
                    name: &name,
                    text: &text
                }
            )
        );
        Failure::Rejected
    })
}

fn open(path: &Path) -> Result<std::io::BufReader<std::fs::File>, Error> {
    std::fs::File::open(path)
        .map(|f| std::io::BufReader::with_capacity(1 << 16, f))
        .map_err(|e| Error::io(&path.display().to_string(), &e))
}

/// A library error as the command line's failure (rejected input's diagnostics printed).
fn failure(e: Error, name: &str) -> Failure {
    match e {
        Error::Rejected(ds) => {
            print_diagnostics(&ds, name);
            Failure::Rejected
        }
        Error::Io(d) => Failure::Io(d),
    }
}

pub fn run(c: Command) -> Result<(), Failure> {
    match c {
        Command::Report(a) => report(a),
    }
}

fn report(a: ReportArgs) -> Result<(), Failure> {
    let name = a.session.display().to_string();
    let scene = read_scene(&a.scene)?;
    let mut clf = load_classifier(a.model.model.as_deref())?;
    let opts = a.dwell.options(&a.model)?;
    let data = crate::report::analyse(
        || open(&a.session),
        &name,
        &scene,
        &a.scene.display().to_string(),
        clf.as_mut(),
        &opts,
    )
    .map_err(|e| failure(e, &name))?;
    print_diagnostics(&data.diagnostics, &name);
    write_output(a.output.as_deref(), &crate::report::html(&data))
}
