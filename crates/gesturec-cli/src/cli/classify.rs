//! `gesturec classify SESSION`: per-frame, per-hand pose probabilities as JSON lines.
//!
//! Takes: a session file (or `-`), the model options.
//! Gives: one line per frame and hand, `{"t":…,"frame":…,"hand":i,"index":k,"label":"…","p":{label:prob,…}}`,
//! where `hand` is the tracked hand index (stable across frames, not
//! MediaPipe's arbitrary order) and `index` the hand's place in its input line (so
//! lines trace back to hands; a duplicate hand MediaPipe reported twice is merged); the reading summary on stderr. Works on
//! image-frame sessions with no calibration (shape needs no metric scale).
//! Must never: buffer the session or its output beyond one classifier batch.

use super::tokens::open_session;
use clap::Args;
use gesturec::diagnostics::Error;
use gesturec::hands::pipeline::{classify_reader, PipelineOptions};
use gesturec::hands::pose::PoseLabel;
use gesturec::options::Failure;
use gesturec::options::{load_classifier, report, ModelArgs};
use std::io::Write;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct ClassifyArgs {
    /// The landmark session: gesturec-session or MediaPipe JSONL (`-` for stdin).
    pub session: PathBuf,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Tracking gate, palm lengths between frames.
    #[arg(long, default_value_t = gesturec::hands::track::TrackConfig::default().gate)]
    pub track_gate: f64,
    /// Seconds after which an unseen hand's track ends.
    #[arg(long, default_value_t = gesturec::hands::track::TrackConfig::default().timeout)]
    pub track_timeout: f64,
    /// Write the lines to this file instead of stdout (through a temporary file renamed at the end).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Print no reading summary on stderr.
    #[arg(long)]
    pub quiet: bool,
}

fn line(out: &mut String, t: f64, frame: u64, hand: usize, index: usize, p: &[f32]) {
    use std::fmt::Write as _;
    let best = PoseLabel::ALL
        .iter()
        .copied()
        .max_by(|a, b| p[a.index()].total_cmp(&p[b.index()]))
        .unwrap_or(PoseLabel::None);
    let _ = write!(out, "{{\"t\":{t:.4},\"frame\":{frame},\"hand\":{hand},\"index\":{index},\"label\":\"{}\",\"p\":{{", best.name());
    for (k, l) in PoseLabel::ALL.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        let v = p[l.index()];
        let v = if v.is_finite() { v } else { 0.0 };
        let _ = write!(out, "\"{}\":{:.4}", l.name(), v);
    }
    out.push_str("}}\n");
}

pub fn run(a: ClassifyArgs) -> Result<(), Failure> {
    let mut inputs = vec![a.session.as_path()];
    inputs.extend(a.model.calibration.as_deref());
    gesturec::options::refuse_same_file(a.output.as_deref(), &inputs)?;
    let name = gesturec::io::display_name(&a.session);
    let mut clf = load_classifier(a.model.model.as_deref())?;
    let reader = open_session(&a.session)?;
    let opts = PipelineOptions {
        session: a.model.session_options()?,
        track: gesturec::hands::track::TrackConfig {
            gate: a.track_gate,
            timeout: a.track_timeout,
        },
        batch: a.model.batch,
        ..PipelineOptions::default()
    };
    // A file output goes through a temporary file, renamed only when the run succeeds.
    let mut file = match a.output.as_deref().filter(|p| !gesturec::io::is_stdin(p)) {
        Some(p) => {
            Some(gesturec::io::AtomicFile::create(p).map_err(|e| Failure::from_plain(e, &name))?)
        }
        None => None,
    };
    let sink: Box<dyn Write + '_> = match &mut file {
        Some(f) => Box::new(f),
        None => Box::new(std::io::stdout().lock()),
    };
    let mut w = std::io::BufWriter::with_capacity(1 << 16, sink);
    let mut buf = String::with_capacity(512);
    let mut write_err: Option<std::io::Error> = None;
    let r = classify_reader(reader, &name, clf.as_mut(), &opts, |c| {
        if write_err.is_some() {
            return;
        }
        for (k, tr) in c.tracks.iter().enumerate() {
            buf.clear();
            line(
                &mut buf,
                c.frame.t,
                c.frame.index,
                tr.id,
                c.frame.input_index(k),
                &c.probs[k],
            );
            if let Err(e) = w.write_all(buf.as_bytes()) {
                write_err = Some(e);
                return;
            }
        }
    });
    if let Some(e) = write_err.or_else(|| w.flush().err()) {
        return Err(Failure::usage(format!("cannot write the output: {e}")));
    }
    drop(w);
    match r {
        Ok((rep, degenerate, _kind, ds)) => {
            if let Some(f) = file {
                f.commit().map_err(|e| Failure::from_plain(e, &name))?;
            }
            report(&ds, &name);
            if !a.quiet {
                eprintln!(
                    "{}; {degenerate} degenerate hands taken as `none`",
                    rep.summary(&name)
                );
            }
            Ok(())
        }
        Err(Error::Rejected(ds)) => {
            report(&ds, &name);
            Err(Failure::Rejected)
        }
        Err(Error::Io(d)) => Err(Failure::Io(d)),
    }
}
