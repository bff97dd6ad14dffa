//! gesturec: a compiler from hand gestures to checked, executable robot programs.
//!
//! The pipeline, one module per stage (see `docs/architecture.md`):
//! `.gest` text → [`lexer`] → [`token`]s → [`parser`] (LALRPOP grammar,
//! UNDO applied) → [`ast`] → semantics → IR → emitters / simulator.
//! Landmark sessions enter through the session, normalise, classify and dwell
//! stages, which produce the same [`token::Token`]s.
//!
//! ```
//! let program = gesturec::parse_script("loop palm (0.42, 0.10)\n  point @a point @box\nend").unwrap();
//! assert_eq!(program.body.len(), 1);
//! ```

pub mod ast;
pub mod classify;
pub mod diagnostics;
pub mod emit;
pub mod ir;
pub mod dwell;
pub mod handmodel;
pub mod landmarks;
pub mod lexer;
pub mod normalise;
pub mod parser;
pub mod pipeline;
pub mod pose;
pub mod scene;
pub mod semantics;
pub mod simulate;
pub mod session;
pub mod synth;
pub mod token;
pub mod track;

pub use diagnostics::{Diagnostic, Diagnostics};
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
pub fn parse_script(src: &str) -> Result<ast::Program, Diagnostics> {
    let tokens = lexer::lex(src)?;
    parser::parse_tokens(tokens)
}

/// Parses a token stream from any front end (UNDO is applied first).
///
/// ```
/// use gesturec::token::{Token, Terminal, Span};
/// let t = |x| Token::new(x, Span::default());
/// let p = gesturec::parse_tokens(vec![t(Terminal::Loop), t(Terminal::Point), t(Terminal::Point),
///     t(Terminal::End), t(Terminal::Two), t(Terminal::Yes)]).unwrap();
/// assert_eq!(p.pretty(), "program\n  repeat 2 times\n    move pick <bare> place <bare>\n");
/// ```
pub fn parse_tokens(tokens: impl IntoIterator<Item = token::Token>) -> Result<ast::Program, Diagnostics> {
    parser::parse_tokens(tokens)
}
