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
    /// Write the tokens to this file instead of stdout.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Print no reading summary on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Opens a session file (or stdin for `-`) for streaming.
pub fn open_session(path: &Path) -> Result<Box<dyn BufRead>, Failure> {
    if path.as_os_str() == "-" {
        return Ok(Box::new(std::io::BufReader::with_capacity(1 << 16, std::io::stdin())));
    }
    let f = std::fs::File::open(path).map_err(|e| Failure::io(path, e))?;
    Ok(Box::new(std::io::BufReader::with_capacity(1 << 16, f)))
}

/// Runs the pipeline on a session file; diagnostics of a rejected session are printed.
pub fn session_tokens(path: &Path, model: &ModelArgs, dwell: &DwellArgs, quiet: bool) -> Result<SessionTokens, Failure> {
    let name = path.display().to_string();
    let mut clf = load_classifier(model.model.as_deref())?;
    let reader = open_session(path)?;
    match gesturec::hands::pipeline::tokens_from_reader(reader, &name, clf.as_mut(), &dwell.options(model)?) {
        Ok(out) => {
            report(&out.warnings, &name);
            if !quiet {
                eprintln!("{}; {} tokens", out.report.summary(&name), out.tokens.len());
            }
            Ok(out)
        }
        Err(Error::Rejected(ds)) => {
            report(&ds, &name);
            Err(Failure::Rejected)
        }
        Err(Error::Io(d)) => Err(Failure::Io(d)),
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
    Ok(gesturec::hands::pipeline::looks_like_session(&String::from_utf8_lossy(&head[..n])))
}
