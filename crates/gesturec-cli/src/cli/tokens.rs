//! `gesturec tokens SESSION`: a landmark session's gesture tokens as `.gest` text.
//!
//! Takes: a session file (or `-` for stdin), the model and dwell options.
//! Gives: the token stream on stdout (or `-o`), times and frames in comments;
//! warnings, skipped-frame diagnostics and the reading summary on stderr. With
//! `--threads N` (default: the available cores) parsing, features and the model run
//! on N threads (`hands::parallel`); the tokens are the same for every N.
//! Must never: implement a stage (it chains `pipeline` calls), or read the
//! session into memory.

use clap::Args;
use gesturec::diagnostics::Error;
use gesturec::hands::classify::OnnxClassifier;
use gesturec::hands::pipeline::SessionTokens;
use gesturec::hands::pose::PoseClassifier;
use gesturec::language::token::tokens_to_gest;
use gesturec::options::{load_classifier, report, write_output, DwellArgs, Failure, ModelArgs};
use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

#[derive(Args, Debug)]
pub struct TokensArgs {
    /// The landmark session: gesturec-session or MediaPipe JSONL (`-` for stdin).
    pub session: PathBuf,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub dwell: DwellArgs,
    /// Write the tokens to this file instead of stdout (through a temporary file renamed at the end).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Print no reading summary on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Threads for parsing, features and the model (default: the available cores; 1: all on
    /// one thread). The tokens do not depend on it.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=256))]
    pub threads: Option<u64>,
}

/// The default thread count: the cores this process may use.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Loads the pose model as [`OnnxClassifier`] (so it can be copied for other threads),
/// with the errors of `options::load_classifier`.
fn load_onnx(model: Option<&Path>) -> Result<OnnxClassifier, Failure> {
    let r = match model {
        Some(p) => OnnxClassifier::load(p),
        None => OnnxClassifier::embedded(),
    };
    r.map_err(|e| {
        Failure::from_error(
            e.into(),
            gesturec::diagnostics::Source::Session {
                name: "the pose model",
            },
        )
    })
}

/// Opens a session file (or stdin for `-`) once, for streaming.
pub fn open_session(path: &Path) -> Result<Box<dyn BufRead>, Failure> {
    gesturec::io::open(path).map_err(|e| Failure::from_plain(e, &gesturec::io::display_name(path)))
}

/// Runs the pipeline on a session file; diagnostics of a rejected session are printed.
pub fn session_tokens(
    path: &Path,
    model: &ModelArgs,
    dwell: &DwellArgs,
    quiet: bool,
) -> Result<SessionTokens, Failure> {
    session_tokens_threads(path, model, dwell, quiet, default_threads())
}

/// [`session_tokens`] on `threads` threads.
pub fn session_tokens_threads(
    path: &Path,
    model: &ModelArgs,
    dwell: &DwellArgs,
    quiet: bool,
    threads: usize,
) -> Result<SessionTokens, Failure> {
    let name = gesturec::io::display_name(path);
    let reader = open_session(path)?;
    session_tokens_from_threads(reader, &name, model, dwell, quiet, threads)
}

/// Runs the pipeline on an opened session; diagnostics of a rejected session are printed.
pub fn session_tokens_from(
    reader: Box<dyn BufRead>,
    name: &str,
    model: &ModelArgs,
    dwell: &DwellArgs,
    quiet: bool,
) -> Result<SessionTokens, Failure> {
    session_tokens_from_threads(reader, name, model, dwell, quiet, default_threads())
}

/// [`session_tokens_from`] on `threads` threads.
pub fn session_tokens_from_threads(
    reader: Box<dyn BufRead>,
    name: &str,
    model: &ModelArgs,
    dwell: &DwellArgs,
    quiet: bool,
    threads: usize,
) -> Result<SessionTokens, Failure> {
    let opts = dwell.options(model)?;
    let mut clf = load_onnx(model.model.as_deref())?;
    let base = Mutex::new(clf.try_clone().map_err(|e| {
        Failure::from_error(
            e.into(),
            gesturec::diagnostics::Source::Session {
                name: "the pose model",
            },
        )
    })?);
    let make =
        || -> Result<Box<dyn PoseClassifier + Send>, gesturec::hands::pose::ClassifyError> {
            let c = base
                .lock()
                .map_err(|_| gesturec::hands::pose::ClassifyError::Inference("poisoned".into()))?
                .try_clone()?;
            Ok(Box::new(c))
        };
    match gesturec::hands::parallel::tokens_threaded(reader, name, &mut clf, &make, threads, &opts)
    {
        Ok(out) => {
            report(&out.warnings, name);
            if !quiet {
                eprintln!("{}; {} tokens", out.report.summary(name), out.tokens.len());
            }
            Ok(out)
        }
        Err(Error::Rejected(ds)) => {
            report(&ds, name);
            Err(Failure::Rejected)
        }
        Err(Error::Io(d)) => Err(Failure::Io(d)),
    }
}

pub fn run(a: TokensArgs) -> Result<(), Failure> {
    let mut inputs = vec![a.session.as_path()];
    inputs.extend(a.model.calibration.as_deref());
    gesturec::options::refuse_same_file(a.output.as_deref(), &inputs)?;
    if a.session.as_os_str() == "-" && a.output.is_none() {
        return stream_stdin(&a);
    }
    let threads = a.threads.map_or_else(default_threads, |n| n as usize);
    let out = session_tokens_threads(&a.session, &a.model, &a.dwell, a.quiet, threads)?;
    write_output(a.output.as_deref(), &tokens_to_gest(&out.tokens, true))
}

/// `tokens -` to stdout: each token is written (and flushed) as soon as the
/// frame that decides it was read, and the reader's diagnostics go to stderr as soon as
/// their line was read; the same lines as the batch run.
fn stream_stdin(a: &TokensArgs) -> Result<(), Failure> {
    use gesturec::hands::pipeline::FramePipeline;
    use gesturec::hands::session::{ReadStep, SessionReader};
    use std::io::Write;
    let name = "-".to_string();
    let opts = a.dwell.options(&a.model)?;
    let mut clf = load_classifier(a.model.model.as_deref())?;
    let rejected = |e: Error| match e {
        Error::Rejected(ds) => {
            report(&ds, &name);
            Failure::Rejected
        }
        Error::Io(d) => Failure::Io(d),
    };
    let mut frames = FramePipeline::new(clf.as_ref(), &opts).map_err(rejected)?;
    let mut reader =
        SessionReader::open(open_session(&a.session)?, &name, &opts.session).map_err(rejected)?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut emitted = Vec::new();
    let mut count = 0usize;
    let mut write = |emitted: &mut Vec<gesturec::hands::dwell::Emitted>| -> Result<(), Failure> {
        if emitted.is_empty() {
            return Ok(());
        }
        let toks: Vec<_> = emitted.drain(..).map(|e| e.token).collect();
        count += toks.len();
        out.write_all(tokens_to_gest(&toks, true).as_bytes())
            .and_then(|_| out.flush())
            .map_err(|e| Failure::io(Path::new("stdout"), e))
    };
    while let Some(read) = reader.next_read() {
        if let ReadStep::Frame(frame) = read {
            frames
                .push(clf.as_mut(), frame, &mut emitted, |_, _| {})
                .map_err(rejected)?;
            write(&mut emitted)?;
        }
        // A live stream's broken line is said when it is read, not kept for the end.
        report(&reader.take_diagnostics(), &name);
    }
    let warnings = frames.finish(&mut emitted);
    write(&mut emitted)?;
    let (rep, mut diags) = reader.finish().map_err(rejected)?;
    diags.extend(warnings);
    report(&diags, &name);
    if !a.quiet {
        eprintln!("{}; {count} tokens", rep.summary(&name));
    }
    Ok(())
}
