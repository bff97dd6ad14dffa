//! gesturec: a compiler from hand gestures to checked, executable robot programs.
//!
//! The stages, one folder each (the code map is `docs/architecture.md`):
//!
//! ```text
//! landmark session ─ hands/ ─┐  session → normalise → classify → track → dwell → tokens
//! .gest script ──────────────┤  language/: lexer → tokens → parser (LALRPOP, UNDO applied) → ast
//!                            ├─ semantics/ (over world/: scene + geometry) → ir
//!                            └─ emit/ (BehaviorTree.CPP XML, listing), simulate
//! ```
//!
//! Every stage reports problems as [`Diagnostic`]s (codes live only there), rendered
//! in one place ([`diagnostics`]). The embedding API: [`parse_script`], [`parse_tokens`],
//! [`session_tokens`], [`compile`] / [`compile_with`], [`simulate::run`].
//!
//! ```
//! let program = gesturec::parse_script("loop palm (0.42, 0.10)\n  point @a point @box\nend")?;
//! assert_eq!(program.body.len(), 1);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod diagnostics;
pub mod emit;
pub mod hands;
pub mod io;
pub mod ir;
pub mod language;
pub mod live;
#[cfg(feature = "clap")]
pub mod options;
pub mod semantics;
pub mod simulate;
pub mod util;
pub mod world;

pub use diagnostics::{Diagnostic, Diagnostics, Error};
pub use semantics::{compile, compile_with};

/// Parses `.gest` script text into a program.
///
/// Errors carry byte spans into `src`; render them with
/// [`diagnostics::render_all`] and [`diagnostics::Source::Script`].
///
/// ```
/// let err = gesturec::parse_script("loop end").unwrap_err();
/// assert_eq!(err.0[0].code, "E0101");
/// ```
pub fn parse_script(src: &str) -> Result<language::ast::Program, Diagnostics> {
    let tokens = language::lexer::lex(src)?;
    language::parser::parse_tokens(tokens)
}

/// Parses a token stream from any front end (UNDO is applied first).
///
/// ```
/// use gesturec::language::token::{Token, Terminal, Span};
/// let t = |x| Token::new(x, Span::default());
/// let p = gesturec::parse_tokens(vec![t(Terminal::Loop), t(Terminal::Point), t(Terminal::Point),
///     t(Terminal::End), t(Terminal::Two), t(Terminal::Yes)])?;
/// assert_eq!(p.pretty(), "program\n  repeat 2 times\n    move pick <bare> place <bare>\n");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn parse_tokens(
    tokens: impl IntoIterator<Item = language::token::Token>,
) -> Result<language::ast::Program, Diagnostics> {
    language::parser::parse_tokens(tokens)
}

/// Reads a landmark session (gesturec-session or MediaPipe lines) and returns its
/// gesture tokens, with the built-in pose model and the default dwell settings.
/// `name` names the input in diagnostics. For other settings use
/// [`hands::pipeline::tokens_from_reader`]. Cargo feature `classifier` (on by default).
///
/// ```
/// let session = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/sessions/task1.jsonl"))?;
/// let out = gesturec::session_tokens(session.as_bytes(), "task1.jsonl")?;
/// let program = gesturec::parse_tokens(out.tokens)?;
/// assert!(!program.body.is_empty());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg(feature = "classifier")]
pub fn session_tokens(
    reader: impl std::io::BufRead,
    name: &str,
) -> Result<hands::pipeline::SessionTokens, Error> {
    let mut clf = hands::classify::OnnxClassifier::embedded()?;
    hands::pipeline::tokens_from_reader(
        reader,
        name,
        &mut clf,
        &hands::pipeline::PipelineOptions::default(),
    )
}
