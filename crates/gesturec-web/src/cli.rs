//! CLI: the `report` and `serve` subcommands, flattened into the `gesturec` binary.
//!
//! Takes: command-line arguments and the files they name.
//! Gives: the report file (or stdout), diagnostics of rejected input on
//! stderr, exit codes 0 (ok), 1 (input rejected), 2 (usage or I/O error).
//! Must never: panic on outside input.

use clap::{Args, Subcommand, ValueEnum};
use gesturec::diagnostics::Error;
use gesturec::options::{
    load_classifier, read_scene, report as print_diagnostics, write_output, DwellArgs, Failure,
    ModelArgs,
};
use std::path::{Path, PathBuf};

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Write one self-contained HTML report of a landmark session: pose probabilities over time
    /// per hand (SVG, tokens and dwell windows marked), the scene from above with every ray,
    /// group and move, the program, its checked listing and its diagnostics.
    Report(ReportArgs),
    /// Serve the live teaching monitor: a page (assets built in, no internet needed) showing the
    /// hands, poses, tokens, what may come next, the program, the scene and the checked result,
    /// fed by the browser's camera (MediaPipe Hands in the page), landmarks pushed over the
    /// WebSocket, or --replay of a recorded session.
    Serve(ServeArgs),
}

#[derive(Args, Debug)]
pub struct ServeArgs {
    /// The scene (gesturec-scene JSON) the gestures point into.
    #[arg(long)]
    pub scene: PathBuf,
    /// The address to listen on. Anything but loopback lets other machines teach: a warning is printed.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// The port to listen on (0: any free port, printed on stderr).
    #[arg(long, default_value_t = 8000)]
    pub port: u16,
    /// A recorded landmark session that every connected page replays from its start.
    #[arg(long, value_name = "SESSION")]
    pub replay: Option<PathBuf>,
    /// Replay speed: 1 is real time, 2 twice as fast.
    #[arg(long, default_value_t = 1.0, requires = "replay")]
    pub speed: f64,
    /// The MediaPipe Hands landmark model the page runs on the camera: `full` (the model the
    /// real-hand figures are measured with), `lite` (smaller and faster, but its depth runs
    /// about 1.5 times deeper and its landmarks differ by about 4 % of the hand's size), or
    /// `auto`: full, unless the browser renders WebGL in software (no GPU), where the full
    /// model takes seconds a frame; the page then runs lite and says so (docs/monitor.md).
    #[arg(long, value_enum, default_value_t = LandmarkModelArg::Auto)]
    pub landmark_model: LandmarkModelArg,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub dwell: DwellArgs,
}

/// `--landmark-model`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LandmarkModelArg {
    Auto,
    Full,
    Lite,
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
        Command::Serve(a) => serve(a),
    }
}

fn serve(a: ServeArgs) -> Result<(), Failure> {
    if !(a.speed.is_finite() && a.speed > 0.0) {
        return Err(Failure::usage(format!(
            "--speed {} must be a positive number",
            a.speed
        )));
    }
    let scene = read_scene(&a.scene, &a.model.limits.io())?;
    let pipeline = a.dwell.options(&a.model)?;
    pipeline.dwell.validate().map_err(|d| {
        print_diagnostics(
            &gesturec::diagnostics::Diagnostics::one(d),
            "the dwell options",
        );
        Failure::Rejected
    })?;
    // Fail now, not in every session, when the model or the replay cannot be used.
    load_classifier(a.model.model.as_deref())?;
    if let Some(p) = &a.replay {
        let name = p.display().to_string();
        let r = open(p).and_then(|f| {
            gesturec::hands::session::SessionReader::open(f, &name, &pipeline.session).map(|_| ())
        });
        r.map_err(|e| failure(e, &name))?;
    }
    let cfg = crate::serve::ServeConfig {
        scene,
        scene_name: a.scene.display().to_string(),
        replay: a.replay,
        speed: a.speed,
        pipeline,
        model: a.model.model,
        landmark_model: match a.landmark_model {
            LandmarkModelArg::Auto => crate::serve::LandmarkModel::Auto,
            LandmarkModelArg::Full => crate::serve::LandmarkModel::Full,
            LandmarkModelArg::Lite => crate::serve::LandmarkModel::Lite,
        },
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| Failure::usage(format!("cannot start the server: {e}")))?;
    rt.block_on(crate::serve::serve(cfg, &a.host, a.port))
        .map_err(|e| Failure::usage(format!("cannot serve on {}:{}: {e}", a.host, a.port)))
}

fn report(a: ReportArgs) -> Result<(), Failure> {
    let name = a.session.display().to_string();
    let scene = read_scene(&a.scene, &a.model.limits.io())?;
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
