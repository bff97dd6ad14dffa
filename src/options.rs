//! Command-line flag groups and exit handling shared by the `gesturec` binary and
//! the lab's subcommands (feature `clap`).
//!
//! Takes: parsed flags (`--model`, `--image-size`, `--calibration`, dwell and tracking
//! settings) and subcommand results.
//! Gives: [`ModelArgs`], [`DwellArgs`] → [`PipelineOptions`], [`load_classifier`],
//! [`Failure`] (what a subcommand ends with: exit 1 rejected input, exit 2 usage or
//! I/O, with a coded diagnostic), [`read_scene`], [`write_output`], [`report`].
//! Must never: hold a stage's logic (the stages are the library's folders).

use crate::diagnostics::{render_all, Diagnostic, Diagnostics, Severity, Source};
use crate::hands::dwell::DwellConfig;
use crate::hands::pipeline::PipelineOptions;
use crate::hands::pose::PoseClassifier;
use crate::hands::session::SessionOptions;
use crate::hands::track::TrackConfig;
use clap::Args;
use std::path::{Path, PathBuf};

/// How a subcommand failed, mapped to its exit code.
#[derive(Debug)]
pub enum Failure {
    /// The input was read but rejected (its diagnostics were already printed): exit 1.
    Rejected,
    /// Usage or I/O error, as a coded diagnostic (printed by the binary): exit 2.
    Io(Diagnostic),
}

impl Failure {
    /// A file could not be read or written (E0901).
    pub fn io(path: &Path, e: std::io::Error) -> Failure {
        Failure::Io(Diagnostic::unlocated(
            "E0901",
            Severity::Error,
            format!("cannot read or write {}: {e}", path.display()),
        ))
    }

    /// The command was used wrongly, or output could not be produced (E0900).
    pub fn usage(msg: impl Into<String>) -> Failure {
        Failure::Io(Diagnostic::unlocated("E0900", Severity::Error, msg))
    }

    /// A library error that is not about a rendered source (I/O, caps, UTF-8):
    /// a rejection is printed as it is (exit 1), an I/O error kept (exit 2).
    pub fn from_plain(e: crate::Error, name: &str) -> Failure {
        Failure::from_error(e, Source::Session { name })
    }

    /// Maps a stage's error: rejected input is printed here against `source`.
    pub fn from_error(e: crate::Error, source: Source<'_>) -> Failure {
        match e {
            crate::Error::Rejected(ds) => {
                eprint!("{}", render_all(&ds, source));
                Failure::Rejected
            }
            crate::Error::Io(d) => Failure::Io(d),
        }
    }

    /// The process exit code: 1 rejected, 2 usage or I/O.
    pub fn exit_code(&self) -> u8 {
        match self {
            Failure::Rejected => 1,
            Failure::Io(_) => 2,
        }
    }

    /// Prints an I/O failure's diagnostic on stderr (rejections were printed already).
    pub fn print(&self) {
        if let Failure::Io(d) = self {
            eprint!(
                "{}",
                crate::diagnostics::render(d, Source::Session { name: "gesturec" })
            );
        }
    }
}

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
    /// Frame rate for MediaPipe result lines without timestamps (image mode, a legacy
    /// `mp.solutions.hands` dump): line k is at k / FPS seconds.
    #[arg(long, value_name = "FPS", value_parser = parse_fps)]
    pub fps: Option<f64>,
    /// Hand rows per classifier call.
    #[arg(long, default_value_t = 256, value_parser = parse_batch)]
    pub batch: usize,
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// The caps on reading input (docs/errors.md, "Resource limits").
#[derive(Args, Debug, Clone)]
pub struct LimitArgs {
    /// The largest whole-file input (script, scene, IR, calibration), bytes.
    #[arg(long, value_name = "BYTES", default_value_t = crate::io::DEFAULT_MAX_INPUT_BYTES)]
    pub max_input_bytes: u64,
    /// The longest line of a landmark session, bytes (longer lines are skipped, E0208).
    #[arg(long, value_name = "BYTES", default_value_t = crate::hands::session::MAX_LINE, value_parser = parse_at_least_one)]
    pub max_line_bytes: usize,
    /// The most bytes of skipped session lines before reading stops (E0213).
    #[arg(long, value_name = "BYTES", default_value_t = crate::hands::session::MAX_SKIPPED_BYTES)]
    pub max_skipped_bytes: u64,
    /// The most distinct hands used per frame of a landmark session (further hands are dropped and counted, W0214).
    #[arg(long, value_name = "N", default_value_t = crate::hands::session::MAX_HANDS, value_parser = parse_at_least_one)]
    pub max_hands: usize,
}

impl LimitArgs {
    /// The cap on whole-file inputs.
    pub fn io(&self) -> crate::io::Limits {
        crate::io::Limits {
            max_input_bytes: self.max_input_bytes,
        }
    }

    /// The session reader's caps.
    pub fn session(&self) -> crate::hands::session::SessionLimits {
        crate::hands::session::SessionLimits {
            max_line_bytes: self.max_line_bytes.max(1),
            max_skipped_bytes: self.max_skipped_bytes,
            max_hands: self.max_hands.max(1),
        }
    }
}

/// A count or size flag: a whole number of at least 1 (0 would read nothing or
/// classify nothing, never what was meant).
fn parse_at_least_one(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(_) => Err(format!("`{s}` is not a whole number")),
    }
}

/// `--batch`: 1 to [`MAX_BATCH`](crate::hands::pipeline::MAX_BATCH) rows per classifier call.
pub fn parse_batch(s: &str) -> Result<usize, String> {
    let n = parse_at_least_one(s)?;
    let max = crate::hands::pipeline::MAX_BATCH;
    if n > max {
        return Err(format!("{n} is more than {max}, the largest batch"));
    }
    Ok(n)
}

fn parse_fps(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(f) if f.is_finite() && f > 0.0 => Ok(f),
        _ => Err(format!("`{s}` is not a positive frame rate")),
    }
}

impl ModelArgs {
    /// The session reader's options (reads the calibration file).
    pub fn session_options(&self) -> Result<SessionOptions, Failure> {
        let calibration = match &self.calibration {
            Some(p) => {
                let name = crate::io::display_name(p);
                let text = crate::io::read_text(p, &self.limits.io())
                    .map_err(|e| Failure::from_plain(e, &name))?;
                match crate::hands::session::Calibration::from_json(&text) {
                    Ok(c) => Some(c),
                    Err(mut d) => {
                        d.message = format!("{name}: {}", d.message);
                        report(&Diagnostics::one(d), &name);
                        return Err(Failure::Rejected);
                    }
                }
            }
            None => None,
        };
        Ok(SessionOptions {
            image_size: self.image_size,
            calibration,
            fps: self.fps,
            limits: self.limits.session(),
        })
    }
}

/// The dwell filter's and the tracker's options (defaults in docs/session.md).
#[derive(Args, Debug, Clone)]
pub struct DwellArgs {
    /// Smoothing window, seconds (windowed probability = mean over it).
    #[arg(long, default_value_t = DwellConfig::default().window)]
    pub window: f64,
    /// Windowed probability at which a pose counts as stable, workspace and camera frames (0.5 < threshold <= 1).
    #[arg(long, default_value_t = DwellConfig::default().threshold)]
    pub threshold: f64,
    /// The same for image-frame sessions (a webcam through MediaPipe; 0.5 < threshold <= 1).
    #[arg(long, default_value_t = DwellConfig::default().image_threshold)]
    pub image_threshold: f64,
    /// Seconds a pose must stay stable before its token is emitted.
    #[arg(long, default_value_t = DwellConfig::default().dwell)]
    pub dwell: f64,
    /// Re-arm a hand for the same pose when its windowed probability falls below this.
    #[arg(long, default_value_t = DwellConfig::default().release)]
    pub release: f64,
    /// Seconds a hand must show no pose (relaxed or in between; a flick to another pose that gives no token does not count) before holding the same pose again is a new token (0: any frame out of the pose re-arms).
    #[arg(long, default_value_t = DwellConfig::default().rearm)]
    pub rearm: f64,
    /// Fewest frames in a stable window.
    #[arg(long, default_value_t = DwellConfig::default().min_frames)]
    pub min_frames: usize,
    /// Seconds a stable palm or fist waits for a second hand (TEN / UNDO).
    #[arg(long, default_value_t = DwellConfig::default().pair_wait)]
    pub pair_wait: f64,
    /// Windowed probability at which a second hand showing the waiting hand's palm or fist (its largest, held for the dwell time) makes TEN / UNDO without becoming stable itself.
    #[arg(long, default_value_t = DwellConfig::default().pair_threshold)]
    pub pair_threshold: f64,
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
    /// The pipeline options of the flags; a dwell flag out of its range is a usage
    /// error (E0700, exit 2), found before the session is read.
    pub fn options(&self, m: &ModelArgs) -> Result<PipelineOptions, Failure> {
        let opts = PipelineOptions {
            session: m.session_options()?,
            track: TrackConfig {
                gate: self.track_gate,
                timeout: self.track_timeout,
            },
            dwell: DwellConfig {
                window: self.window,
                threshold: self.threshold,
                image_threshold: self.image_threshold,
                dwell: self.dwell,
                release: self.release,
                rearm: self.rearm,
                min_frames: self.min_frames,
                two_hand: !self.no_two_hand,
                pair_wait: self.pair_wait,
                pair_threshold: self.pair_threshold,
            },
            batch: m.batch,
        };
        opts.dwell.validate().map_err(Failure::Io)?;
        Ok(opts)
    }
}

pub fn parse_size(s: &str) -> Result<(f64, f64), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{s}` is not WIDTHxHEIGHT, e.g. 1280x720"))?;
    let w: f64 = w
        .trim()
        .parse()
        .map_err(|_| format!("bad width in `{s}`"))?;
    let h: f64 = h
        .trim()
        .parse()
        .map_err(|_| format!("bad height in `{s}`"))?;
    if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0) {
        return Err(format!("`{s}`: width and height must be positive"));
    }
    Ok((w, h))
}

/// Loads the pose model: `--model PATH` or the built-in one (feature `classifier`).
#[cfg(feature = "classifier")]
pub fn load_classifier(model: Option<&Path>) -> Result<Box<dyn PoseClassifier>, Failure> {
    let r = match model {
        Some(p) => crate::hands::classify::OnnxClassifier::load(p),
        None => crate::hands::classify::OnnxClassifier::embedded(),
    };
    match r {
        Ok(c) => Ok(Box::new(c)),
        Err(e) => Err(Failure::from_error(
            e.into(),
            Source::Session {
                name: "the pose model",
            },
        )),
    }
}

/// Prints diagnostics about a session to stderr.
pub fn report(ds: &Diagnostics, name: &str) {
    if !ds.is_empty() {
        eprint!("{}", render_all(ds, Source::Session { name }));
    }
}

/// Reads a scene file once (`-`: stdin) under the whole-file cap: exit 2 if it cannot be
/// read, 1 (diagnostics printed against the file) if it is too large, not UTF-8 or not a
/// valid scene. The one scene reader of every subcommand.
pub fn read_scene(
    path: &Path,
    limits: &crate::io::Limits,
) -> Result<crate::world::scene::Scene, Failure> {
    let name = crate::io::display_name(path);
    let text = crate::io::read_text(path, limits).map_err(|e| Failure::from_plain(e, &name))?;
    crate::world::scene::Scene::from_json(&text).map_err(|ds| {
        eprint!(
            "{}",
            render_all(
                &ds,
                Source::Script {
                    name: &name,
                    text: &text,
                },
            )
        );
        Failure::Rejected
    })
}

/// Writes `text` to `-o PATH` (through a temporary file renamed at the end, so a
/// failed run leaves no half-written output) or stdout (no `-o`, or `-o -`).
pub fn write_output(output: Option<&std::path::Path>, text: &str) -> Result<(), Failure> {
    let p = output.unwrap_or(Path::new("-"));
    crate::io::write_atomic(p, text.as_bytes()).map_err(|e| Failure::from_plain(e, "gesturec"))
}

/// Refuses (E0903, exit 2) an `-o` that is the same file as one of the inputs;
/// call before reading anything.
pub fn refuse_same_file(output: Option<&Path>, inputs: &[&Path]) -> Result<(), Failure> {
    crate::io::refuse_same_file(output, inputs).map_err(|e| Failure::from_plain(e, "gesturec"))
}
