//! `gesturec tokens SESSION`: a landmark session's gesture tokens as `.gest` text.
//!
//! Takes: a session file (or `-` for stdin), the model and dwell options.
//! Gives: the token stream on stdout (or `-o`), times and frames in comments;
//! warnings, skipped-frame diagnostics and the reading summary on stderr.
//! Must never: implement a stage (it chains `pipeline` calls), or read the
//! session into memory.

use super::{write_output, Failure};
use clap::Args;
use gesturec::diagnostics::{render_all, Diagnostics, Source};
use gesturec::dwell::DwellConfig;
use gesturec::pipeline::{PipelineError, PipelineOptions, SessionTokens};
use gesturec::pose::PoseClassifier;
use gesturec::session::SessionOptions;
use gesturec::token::tokens_to_gest;
use gesturec::track::TrackConfig;
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// Model and input options shared by `tokens`, `classify` and the evaluations.
#[derive(Args, Debug, Clone)]
pub struct ModelArgs {
    /// The pose model (ONNX); default: the model built into gesturec (models/gesture_mlp.onnx).
    #[arg(long, value_name = "PATH")]
    pub model: Option<PathBuf>,
    /// Image size WIDTHxHEIGHT in pixels for image-normalised landmarks (aspect-ratio correction;
    /// overrides the header's image_width/image_height).
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub image_size: Option<(f64, f64)>,
    /// Camera calibration for MediaPipe input (JSON: camera_to_workspace, fx, fy, cx, cy,
    /// image_width, image_height): places hands in the workspace from landmarks + worldLandmarks,
    /// so tokens get metric payloads (docs/session.md).
    #[arg(long, value_name = "FILE")]
    pub calibration: Option<PathBuf>,
    /// Hand rows per classifier call.
    #[arg(long, default_value_t = 256)]
    pub batch: usize,
}

impl ModelArgs {
    /// The session reader's options (reads the calibration file).
    pub fn session_options(&self) -> Result<SessionOptions, Failure> {
        let calibration = match &self.calibration {
            Some(p) => {
                let text = std::fs::read_to_string(p).map_err(|e| Failure::io(p, e))?;
                match gesturec::session::Calibration::from_json(&text) {
                    Ok(c) => Some(c),
                    Err(d) => {
                        report(&Diagnostics::one(d), &p.display().to_string());
                        return Err(Failure::Rejected);
                    }
                }
            }
            None => None,
        };
        Ok(SessionOptions { image_size: self.image_size, calibration })
    }
}

/// The dwell filter's and the tracker's options (defaults in docs/session.md).
#[derive(Args, Debug, Clone)]
pub struct DwellArgs {
    /// Smoothing window, seconds (windowed probability = mean over it).
    #[arg(long, default_value_t = DwellConfig::default().window)]
    pub window: f64,
    /// Windowed probability at which a pose counts as stable (0.5 < threshold <= 1).
    #[arg(long, default_value_t = DwellConfig::default().threshold)]
    pub threshold: f64,
    /// Seconds a pose must stay stable before its token is emitted.
    #[arg(long, default_value_t = DwellConfig::default().dwell)]
    pub dwell: f64,
    /// Re-arm a hand for the same pose when its windowed probability falls below this.
    #[arg(long, default_value_t = DwellConfig::default().release)]
    pub release: f64,
    /// Fewest frames in a stable window.
    #[arg(long, default_value_t = DwellConfig::default().min_frames)]
    pub min_frames: usize,
    /// Seconds a stable palm or fist waits for a second hand (TEN / UNDO).
    #[arg(long, default_value_t = DwellConfig::default().pair_wait)]
    pub pair_wait: f64,
    /// Do not combine two hands into TEN / UNDO.
    #[arg(long)]
    pub no_two_hand: bool,
    /// Tracking gate, palm lengths between frames.
    #[arg(long, default_value_t = TrackConfig::default().gate)]
    pub track_gate: f64,
    /// Seconds after which an unseen hand's track ends.
    #[arg(long, default_value_t = TrackConfig::default().timeout)]
    pub track_timeout: f64,
}

impl DwellArgs {
    pub fn options(&self, m: &ModelArgs) -> Result<PipelineOptions, Failure> {
        Ok(PipelineOptions {
            session: m.session_options()?,
            track: TrackConfig { gate: self.track_gate, timeout: self.track_timeout },
            dwell: DwellConfig {
                window: self.window,
                threshold: self.threshold,
                dwell: self.dwell,
                release: self.release,
                min_frames: self.min_frames,
                two_hand: !self.no_two_hand,
                pair_wait: self.pair_wait,
            },
            batch: m.batch,
        })
    }
}

fn parse_size(s: &str) -> Result<(f64, f64), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("`{s}` is not WIDTHxHEIGHT, e.g. 1280x720"))?;
    let w: f64 = w.trim().parse().map_err(|_| format!("bad width in `{s}`"))?;
    let h: f64 = h.trim().parse().map_err(|_| format!("bad height in `{s}`"))?;
    if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0) {
        return Err(format!("`{s}`: width and height must be positive"));
    }
    Ok((w, h))
}

#[derive(Args, Debug)]
pub struct TokensArgs {
    /// The landmark session: gesturec-session or MediaPipe JSONL (`-` for stdin).
    pub session: PathBuf,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub dwell: DwellArgs,
    /// Write the tokens to this file instead of stdout.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Print no reading summary on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Loads the pose model: `--model PATH` or the built-in one.
pub fn load_classifier(model: Option<&Path>) -> Result<Box<dyn PoseClassifier>, Failure> {
    let r = match model {
        Some(p) => gesturec::classify::OnnxClassifier::load(p),
        None => gesturec::classify::OnnxClassifier::embedded(),
    };
    match r {
        Ok(c) => Ok(Box::new(c)),
        Err(e) => Err(Failure::Usage(e.to_string())),
    }
}

/// Opens a session file (or stdin for `-`) for streaming.
pub fn open_session(path: &Path) -> Result<Box<dyn BufRead>, Failure> {
    if path.as_os_str() == "-" {
        return Ok(Box::new(std::io::BufReader::with_capacity(1 << 16, std::io::stdin())));
    }
    let f = std::fs::File::open(path).map_err(|e| Failure::io(path, e))?;
    Ok(Box::new(std::io::BufReader::with_capacity(1 << 16, f)))
}

/// Prints diagnostics about a session to stderr.
pub fn report(ds: &Diagnostics, name: &str) {
    if !ds.is_empty() {
        eprint!("{}", render_all(ds, Source::Session { name }));
    }
}

/// Runs the pipeline on a session file; diagnostics of a rejected session are printed.
pub fn session_tokens(path: &Path, model: &ModelArgs, dwell: &DwellArgs, quiet: bool) -> Result<SessionTokens, Failure> {
    let name = path.display().to_string();
    let mut clf = load_classifier(model.model.as_deref())?;
    let reader = open_session(path)?;
    match gesturec::pipeline::tokens_from_reader(reader, &name, clf.as_mut(), &dwell.options(model)?) {
        Ok(out) => {
            report(&out.warnings, &name);
            if !quiet {
                eprintln!("{}; {} tokens", out.report.summary(&name), out.tokens.len());
            }
            Ok(out)
        }
        Err(PipelineError::Rejected(ds)) => {
            report(&ds, &name);
            Err(Failure::Rejected)
        }
        Err(PipelineError::Io(msg)) => Err(Failure::Usage(msg)),
    }
}

pub fn run(a: TokensArgs) -> Result<(), Failure> {
    let out = session_tokens(&a.session, &a.model, &a.dwell, a.quiet)?;
    write_output(a.output.as_deref(), &tokens_to_gest(&out.tokens, true))
}

/// For `gesturec compile`: true when the file at `path` is a landmark session
/// (its first bytes start a JSON object), false for a `.gest` script.
pub fn is_session_file(path: &Path) -> Result<bool, Failure> {
    use std::io::Read;
    let mut f = std::fs::File::open(path).map_err(|e| Failure::io(path, e))?;
    let mut head = [0u8; 512];
    let n = f.read(&mut head).map_err(|e| Failure::io(path, e))?;
    Ok(gesturec::pipeline::looks_like_session(&String::from_utf8_lossy(&head[..n])))
}
