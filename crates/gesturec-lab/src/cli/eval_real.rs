//! `gesturec eval-real FILE...`: the pose classifier on real people's hands.
//!
//! Takes: files of labelled MediaPipe hands (JSON lines, `docs/model.md` "Real hands") and
//! session manifests (a landmark session with the tokens a person expects), a model.
//! Gives: per file the per-label accuracy, the confusion matrix, the macro accuracy, the
//! share of out-of-vocabulary (`oov:`) hands called a pose and the expected calibration
//! error; per session the tokens against the expected ones; as text or `--format json`.
//! Exit 1 when a file cannot be read as either (E0622, E0623) or a manifest is over
//! `--max-input-bytes` (E0902); every unreadable line is counted, the first five with their
//! reasons. Labelled hands are streamed: any number of them in bounded memory, and the
//! `--hands-out` lines go to their file as they are made (never onto an input, E0903).
//! Must never: hold evaluation logic (that is `crate::real_eval`), or look for data
//! anywhere but the files it is given.

use crate::real_eval::{
    check_session, evaluate_hands_with, parse_session_spec, ClassifiedHand, Expected, HandsError,
    LabelRow, RealReport, SessionCheck, MAX_FOLDERS, SESSION_MANIFEST,
};
use clap::{Args, ValueEnum};
use gesturec::diagnostics::{Diagnostic, Diagnostics, Severity, Source};
use gesturec::hands::pose::PoseLabel;
use gesturec::options::{load_classifier, Failure};
use serde_json::{json, Value};
use std::io::{BufRead, Write};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct EvalRealArgs {
    /// Labelled hands (JSON lines) or session manifests (`{"format":"gesturec-real-session",...}`).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// A model file instead of the embedded model.
    #[arg(long, value_name = "PATH")]
    pub model: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Rows per classifier call.
    #[arg(long, default_value_t = 512, value_parser = gesturec::options::parse_batch)]
    pub batch: usize,
    /// Also write every labelled hand's prediction, probabilities and feature row here
    /// (JSON lines `{"file","line","label","predicted","p","probabilities","features"}`),
    /// for an analysis of what the model sees (written through a temporary file).
    #[arg(long, value_name = "FILE")]
    pub hands_out: Option<PathBuf>,
    /// The largest session manifest, bytes; larger ones are refused (E0902). Labelled
    /// hands are read a line at a time, in bounded memory, whatever their number.
    #[arg(long, value_name = "BYTES", default_value_t = gesturec::io::DEFAULT_MAX_INPUT_BYTES)]
    pub max_input_bytes: u64,
    /// Image width and height for labelled hands whose line gives no `image_width` /
    /// `image_height` (landmarks exported without their image's size); lines that give
    /// theirs keep it. The hands that used it are counted in the report.
    #[arg(long, value_name = "WxH", value_parser = gesturec::options::parse_size)]
    pub image_size: Option<(f64, f64)>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Text,
    Json,
}

enum Outcome {
    Hands(RealReport),
    Session(SessionCheck),
}

/// What a labelled hand looks like, for the rejections (E0622).
const HANDS_HELP: &str = "a labelled hand is one JSON line {\"label\":POSE,\"image_width\":W,\"image_height\":H,\"landmarks\":[[x,y,z], ... 21]} (docs/model.md, \"Real hands\")";

/// Whether a file's first line names the session manifest format.
fn is_manifest(bytes: &[u8]) -> bool {
    let first = bytes.split(|b| *b == b'\n').next().unwrap_or_default();
    String::from_utf8_lossy(first).contains(SESSION_MANIFEST)
}

/// An input rejected with one coded diagnostic (printed now, exit 1).
fn rejected(name: &str, code: &'static str, message: String, help: &str) -> Failure {
    let d = Diagnostic::unlocated(code, Severity::Error, message).with_help(help.to_string());
    Failure::from_error(
        gesturec::Error::Rejected(Diagnostics::one(d)),
        Source::Session { name },
    )
}

pub fn run(a: EvalRealArgs) -> Result<(), Failure> {
    let inputs: Vec<&std::path::Path> = a.files.iter().map(|p| p.as_path()).collect();
    gesturec::options::refuse_same_file(a.hands_out.as_deref(), &inputs)?;
    let mut clf = load_classifier(a.model.as_deref())?;
    let mut outcomes = Vec::new();
    // The --hands-out lines go straight to their (temporary) file as the hands are read.
    let mut dump = match &a.hands_out {
        Some(p) => Some((
            std::io::BufWriter::new(
                gesturec::io::AtomicFile::create(p)
                    .map_err(|e| Failure::from_plain(e, "gesturec"))?,
            ),
            None::<std::io::Error>,
        )),
        None => None,
    };
    let limits = gesturec::io::Limits {
        max_input_bytes: a.max_input_bytes,
    };
    for path in &a.files {
        let name = gesturec::io::display_name(path);
        let mut reader = gesturec::io::open(path).map_err(|e| Failure::from_plain(e, &name))?;
        // The first line (within the reader's buffer) tells a manifest from labelled hands.
        let manifest = match reader.fill_buf() {
            Ok(head) => is_manifest(head),
            Err(e) => {
                return Err(Failure::from_plain(gesturec::Error::io(&name, &e), &name));
            }
        };
        if manifest {
            let bytes = gesturec::io::read_capped(reader, &name, &limits)
                .map_err(|e| Failure::from_plain(e, &name))?;
            let text =
                gesturec::io::utf8(bytes, &name).map_err(|e| Failure::from_plain(e, &name))?;
            let base = path.parent().map(|p| p.to_path_buf()).unwrap_or_default();
            let spec = parse_session_spec(&text, &base).map_err(|e| {
                rejected(
                    &name,
                    "E0623",
                    format!("{name}: not a session manifest: {e}"),
                    "a manifest is {\"format\":\"gesturec-real-session\",\"session\":PATH,\"expect\":[TOKENS]} (docs/model.md, \"Real hands\")",
                )
            })?;
            let session_name = spec.session.display().to_string();
            let check = check_session(&spec, &session_name, clf.as_mut()).map_err(|e| {
                Failure::from_error(
                    e,
                    Source::Session {
                        name: &session_name,
                    },
                )
            })?;
            outcomes.push(Outcome::Session(SessionCheck { name, ..check }));
        } else {
            // Labelled hands are read a line at a time: any number of them, in bounded memory.
            let mut observe = |h: &ClassifiedHand| {
                let Some((w, failed)) = dump.as_mut() else {
                    return;
                };
                if failed.is_some() {
                    return;
                }
                let v = json!({
                    "file": name,
                    "line": h.line,
                    "label": h.label.name(),
                    "predicted": h.predicted.name(),
                    "p": h.probabilities[h.predicted.index()],
                    "probabilities": h.probabilities,
                    "features": h.features,
                });
                if let Err(e) = writeln!(w, "{v}") {
                    *failed = Some(e);
                }
            };
            let rep = evaluate_hands_with(
                reader,
                &name,
                clf.as_mut(),
                a.batch,
                a.image_size,
                &mut observe,
            )
            .map_err(|e| match e {
                HandsError::NotHands(m) => rejected(&name, "E0622", m, HANDS_HELP),
                HandsError::Failed(m) => Failure::usage(m),
            })?;
            if rep.rows.is_empty() {
                let why = rep
                    .skipped_first
                    .first()
                    .map(|(l, e)| format!("line {l}: {e}"))
                    .unwrap_or_else(|| "it has no lines".into());
                return Err(rejected(
                    &name,
                    "E0622",
                    format!("{name}: no labelled hand could be read ({why})"),
                    HANDS_HELP,
                ));
            }
            outcomes.push(Outcome::Hands(rep));
        }
    }
    if let (Some((w, failed)), Some(out)) = (dump, &a.hands_out) {
        let name = gesturec::io::display_name(out);
        let io =
            |e: std::io::Error| Failure::from_plain(gesturec::Error::io(&name, &e), "gesturec");
        if let Some(e) = failed {
            return Err(io(e));
        }
        let file = w.into_inner().map_err(|e| io(e.into_error()))?;
        file.commit()
            .map_err(|e| Failure::from_plain(e, "gesturec"))?;
    }
    match a.format {
        Format::Json => {
            let files: Vec<Value> = outcomes.iter().map(to_json).collect();
            println!(
                "{}",
                serde_json::to_string_pretty(&json!({ "files": files })).unwrap_or_default()
            );
        }
        Format::Text => {
            for o in &outcomes {
                print!("{}", to_text(o));
            }
        }
    }
    Ok(())
}

fn round(x: f64) -> f64 {
    (x * 10000.0).round() / 10000.0
}

fn to_json(o: &Outcome) -> Value {
    match o {
        Outcome::Hands(r) => {
            let row_json = |l: &Expected, row: &LabelRow| {
                let mut pred = serde_json::Map::new();
                for p in PoseLabel::ALL {
                    if row.predicted[p.index()] > 0 {
                        pred.insert(p.name().to_string(), json!(row.predicted[p.index()]));
                    }
                }
                let mut e = json!({ "n": row.n, "predicted": pred });
                if !matches!(l, Expected::Mixed(_)) {
                    e["correct"] = json!(row.correct(l));
                    e["accuracy"] = json!(round(row.correct(l) as f64 / row.n.max(1) as f64));
                }
                e
            };
            let mut labels = serde_json::Map::new();
            for (l, row) in &r.rows {
                labels.insert(l.name(), row_json(l, row));
            }
            let folders: Vec<Value> = r
                .folders
                .iter()
                .map(|((l, f), row)| {
                    let mut e = row_json(l, row);
                    e["label"] = json!(l.name());
                    e["folder"] = json!(f);
                    e
                })
                .collect();
            let (oc, on) = r.oov_called_pose();
            json!({
                "file": r.name,
                "kind": "hands",
                "hands": r.rows.values().map(|x| x.n).sum::<u64>(),
                "macro_accuracy": r.macro_accuracy().map(round),
                "macro_interval_95": r.macro_interval().map(|(a, b)| [round(a), round(b)]),
                "oov": { "n": on, "called_pose": oc, "share": if on > 0 { Some(round(oc as f64 / on as f64)) } else { None },
                         "interval_95": r.oov_interval().map(|(a, b)| [round(a), round(b)]) },
                "ece": r.ece().map(round),
                "labels": labels,
                "folders": folders,
                "folders_dropped": r.folders_dropped,
                "degenerate": r.degenerate,
                "skipped_lines": r.skipped,
                "skipped_first": r.skipped_first.iter().map(|(l, e)| json!({ "line": l, "reason": e })).collect::<Vec<_>>(),
                "sized_by_option": r.sized_by_option,
                "aspect": r.aspect_check().map(|a| json!({ "hands": a.hands, "median_ratio": round(a.median_ratio), "disagrees": a.disagrees })),
                "aliases": r.aliases.iter().map(|((a, l), n)| json!({ "alias": a, "label": l, "n": n })).collect::<Vec<_>>(),
            })
        }
        Outcome::Session(s) => json!({
            "file": s.name,
            "kind": "session",
            "expect": s.expect,
            "tokens": s.got.iter().map(|(k, t)| json!({ "token": k, "t": round(*t) })).collect::<Vec<_>>(),
            "exact": s.exact(),
        }),
    }
}

fn to_text(o: &Outcome) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    match o {
        Outcome::Hands(r) => {
            let n: u64 = r.rows.values().map(|x| x.n).sum();
            let _ = writeln!(s, "{}: {n} hands", r.name);
            let cols: Vec<PoseLabel> = PoseLabel::ALL
                .iter()
                .copied()
                .filter(|p| r.rows.values().any(|x| x.predicted[p.index()] > 0))
                .collect();
            let _ = write!(s, "  {:<34} {:>5} {:>8}  |", "label", "n", "accuracy");
            for c in &cols {
                let _ = write!(s, " {:>6}", short(c.name()));
            }
            s.push('\n');
            for (l, row) in &r.rows {
                confusion_row(&mut s, &format!("  {:<34}", l.name()), l, row, &cols);
            }
            let (oc, on) = r.oov_called_pose();
            let interval = |i: Option<(f64, f64)>| {
                i.map(|(a, b)| format!(" (95 %: {a:.3}..{b:.3})"))
                    .unwrap_or_default()
            };
            let m = r
                .macro_accuracy()
                .map(|m| format!("{m:.3}{}", interval(r.macro_interval())))
                .unwrap_or("-".into());
            let oov = if on > 0 {
                format!(
                    "{oc}/{on} = {:.3}{}",
                    oc as f64 / on as f64,
                    interval(r.oov_interval())
                )
            } else {
                "-".into()
            };
            let ece = r.ece().map(|e| format!("{e:.3}")).unwrap_or("-".into());
            let _ = writeln!(
                s,
                "  macro accuracy {m}; oov called a pose {oov}; ECE {ece}"
            );
            let mut split = r.split_folders().peekable();
            if split.peek().is_some() {
                let _ = writeln!(
                    s,
                    "  by the folder of `image` (labels with hands from more than one):"
                );
                for (l, f, row) in split {
                    let name = format!("{}/{f}", l.name());
                    confusion_row(&mut s, &format!("    {name:<32}"), l, row, &cols);
                }
            }
            if r.folders_dropped > 0 {
                let _ = writeln!(
                    s,
                    "  {} hands beyond the first {} (label, folder) pairs are not broken down by folder",
                    r.folders_dropped,
                    MAX_FOLDERS
                );
            }
            if !r.aliases.is_empty() {
                let read: Vec<String> = r
                    .aliases
                    .iter()
                    .map(|((a, l), n)| format!("{a} as {l} ({n})"))
                    .collect();
                let _ = writeln!(s, "  labels read through aliases: {}", read.join(", "));
            }
            if let Some(a) = r.aspect_check().filter(|a| a.disagrees) {
                let _ = writeln!(
                    s,
                    "  warning: the world landmarks of {} hands put the images at {:.2} times the width / height they were read with (median): check `image_width` / `image_height` or `--image-size` (a wrong aspect ratio costs the thumbs most)",
                    a.hands, a.median_ratio
                );
            }
            if r.sized_by_option > 0 {
                let _ = writeln!(
                    s,
                    "  {} hands without an image size in their line read with --image-size",
                    r.sized_by_option
                );
            }
            if r.degenerate > 0 || r.skipped > 0 {
                let _ = writeln!(
                    s,
                    "  {} degenerate hands (as none), {} unreadable lines",
                    r.degenerate, r.skipped
                );
            }
            for (l, e) in &r.skipped_first {
                let _ = writeln!(s, "    line {l} skipped: {e}");
            }
            let more = r.skipped.saturating_sub(r.skipped_first.len() as u64);
            if more > 0 {
                let _ = writeln!(s, "    ... and {more} more");
            }
        }
        Outcome::Session(c) => {
            let got: Vec<String> = c
                .got
                .iter()
                .map(|(k, t)| format!("{k} ({t:.2} s)"))
                .collect();
            let _ = writeln!(
                s,
                "{}: tokens {} — expected {}: {}",
                c.name,
                if got.is_empty() {
                    "(none)".into()
                } else {
                    got.join(", ")
                },
                c.expect.join(", "),
                if c.exact() { "exact" } else { "DIFFERENT" }
            );
        }
    }
    s
}

/// One line of the confusion table: `head` (the row's name, padded), its hands, its
/// accuracy (`-` for a mixed label) and its count in each of `cols`.
fn confusion_row(s: &mut String, head: &str, l: &Expected, row: &LabelRow, cols: &[PoseLabel]) {
    use std::fmt::Write as _;
    let acc = match l {
        Expected::Mixed(_) => "-".to_string(),
        _ => format!("{:.3}", row.correct(l) as f64 / row.n.max(1) as f64),
    };
    let _ = write!(s, "{head} {:>5} {:>8}  |", row.n, acc);
    for c in cols {
        let _ = write!(s, " {:>6}", row.predicted[c.index()]);
    }
    s.push('\n');
}

fn short(n: &str) -> &str {
    match n {
        "thumb_up" => "t_up",
        "thumb_down" => "t_down",
        other => other,
    }
}
