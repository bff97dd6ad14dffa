//! `gesturec tokens SESSION`: a landmark session's gesture tokens as `.gest` text.
//!
//! Takes: a session file (or `-` for stdin), the model and dwell options.
//! Gives: the token stream on stdout (or `-o`), times and frames in comments;
//! warnings, skipped-frame diagnostics and the reading summary on stderr.
//! Must never: implement a stage (it chains `pipeline` calls), or read the
//! session into memory.

use gesturec::options::{load_classifier, report, write_output, DwellArgs, Failure, ModelArgs};
use clap::Args;
use gesturec::diagnostics::Error;
use gesturec::hands::pipeline::SessionTokens;
use gesturec::language::token::tokens_to_gest;
use std::io::BufRead;
use std::path::{Path, PathBuf};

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
}

/// Opens a session file (or stdin for `-`) once, for streaming.
pub fn open_session(path: &Path) -> Result<Box<dyn BufRead>, Failure> {
    gesturec::io::open(path).map_err(|e| Failure::from_plain(e, &gesturec::io::display_name(path)))
}

/// Runs the pipeline on a session file; diagnostics of a rejected session are printed.
pub fn session_tokens(path: &Path, model: &ModelArgs, dwell: &DwellArgs, quiet: bool) -> Result<SessionTokens, Failure> {
    let name = gesturec::io::display_name(path);
    let reader = open_session(path)?;
    session_tokens_from(reader, &name, model, dwell, quiet)
}

/// Runs the pipeline on an opened session; diagnostics of a rejected session are printed.
pub fn session_tokens_from(
    reader: Box<dyn BufRead>,
    name: &str,
    model: &ModelArgs,
    dwell: &DwellArgs,
    quiet: bool,
) -> Result<SessionTokens, Failure> {
    let mut clf = load_classifier(model.model.as_deref())?;
    match gesturec::hands::pipeline::tokens_from_reader(reader, name, clf.as_mut(), &dwell.options(model)?) {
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
    let out = session_tokens(&a.session, &a.model, &a.dwell, a.quiet)?;
    write_output(a.output.as_deref(), &tokens_to_gest(&out.tokens, true))
}
