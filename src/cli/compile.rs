//! `gesturec compile`: input (script or session) → tokens → AST → (scene) IR → emitters.
//!
//! Takes: a path to a `.gest` script or a landmark session, the emit choice.
//! Gives: the chosen form on stdout or `-o`, diagnostics on stderr.
//! Must never: implement a stage itself; it only chains library calls.

use super::{write_output, Failure};
use clap::{Args, ValueEnum};
use gesturec::diagnostics::{render_all, Diagnostics, Source};
use gesturec::token::{tokens_to_gest, Token};
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct CompileArgs {
    /// The input: a `.gest` script, or a landmark session (gesturec-session or MediaPipe JSONL),
    /// told apart by content.
    pub input: PathBuf,
    /// What to print: `tokens` (re-parseable `.gest`), `ast` (the control-flow tree).
    #[arg(long, value_enum, default_value_t = Emit::Ast)]
    pub emit: Emit,
    /// Output format for `ast`: `text` (stable pretty form) or `json`.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Write the output to this file instead of stdout.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Emit {
    /// The token stream, as `.gest` text that parses back to the same tokens.
    Tokens,
    /// The control-flow AST.
    Ast,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Text,
    Json,
}

/// The input's text and how to render diagnostics about it.
pub struct Input {
    pub name: String,
    pub text: String,
}

impl Input {
    pub fn source(&self) -> Source<'_> {
        Source::Script { name: &self.name, text: &self.text }
    }
}

pub fn read_input(path: &Path) -> Result<Input, Failure> {
    let text = std::fs::read_to_string(path).map_err(|e| Failure::io(path, e))?;
    Ok(Input { name: path.display().to_string(), text })
}

/// Prints diagnostics to stderr.
pub fn report(ds: &Diagnostics, source: Source<'_>) {
    if !ds.is_empty() {
        eprint!("{}", render_all(ds, source));
    }
}

pub fn run(args: CompileArgs) -> Result<(), Failure> {
    let input = read_input(&args.input)?;
    let tokens: Vec<Token> = match gesturec::lexer::lex(&input.text) {
        Ok(t) => t,
        Err(ds) => {
            report(&ds, input.source());
            return Err(Failure::Rejected);
        }
    };
    if args.emit == Emit::Tokens {
        return write_output(args.output.as_deref(), &tokens_to_gest(&tokens, true));
    }
    let parsed = gesturec::parser::parse(tokens);
    report(&parsed.diagnostics, input.source());
    let Some(program) = parsed.program else { return Err(Failure::Rejected) };
    let text = match args.format {
        Format::Text => program.pretty(),
        Format::Json => serde_json::to_string_pretty(&program).map_err(|e| Failure::Usage(e.to_string()))? + "\n",
    };
    write_output(args.output.as_deref(), &text)
}
