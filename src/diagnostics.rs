//! Diagnostics: located, coded messages for people, rendered for scripts and sessions.
//!
//! Takes: [`Diagnostic`] values built by any stage (lexer, parser, semantics,
//! session input, simulator).
//! Gives: a terminal rendering with the source excerpt (scripts: line and
//! column; sessions: frame range and time) via miette, and a JSON form.
//! Must never: decide whether input is accepted (stages do), or print by itself.

use crate::language::token::Span;
use serde::Serialize;
use std::fmt;

/// How bad a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Severity {
    Error,
    Warning,
}

/// A span with a short message; the first label of a diagnostic is the primary one.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Label {
    pub span: Span,
    pub message: String,
}

/// One message for a person: a stable code, what is wrong, where, and how to fix it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Diagnostic {
    /// Stable error code such as `E0101`; the list is in `docs/errors.md`.
    pub code: &'static str,
    pub severity: Severity,
    pub message: String,
    pub labels: Vec<Label>,
    pub help: Option<String>,
}

impl Diagnostic {
    /// A new error with a primary label.
    pub fn error(
        code: &'static str,
        message: impl Into<String>,
        span: Span,
        label: impl Into<String>,
    ) -> Self {
        Diagnostic {
            code,
            severity: Severity::Error,
            message: message.into(),
            labels: vec![Label {
                span,
                message: label.into(),
            }],
            help: None,
        }
    }

    /// A new warning with a primary label.
    pub fn warning(
        code: &'static str,
        message: impl Into<String>,
        span: Span,
        label: impl Into<String>,
    ) -> Self {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(code, message, span, label)
        }
    }

    /// A diagnostic with no location (whole-input problems).
    pub fn unlocated(code: &'static str, severity: Severity, message: impl Into<String>) -> Self {
        Diagnostic {
            code,
            severity,
            message: message.into(),
            labels: vec![],
            help: None,
        }
    }

    /// Adds a hint saying how to fix the problem.
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// Adds a secondary label.
    pub fn with_label(mut self, span: Span, message: impl Into<String>) -> Self {
        self.labels.push(Label {
            span,
            message: message.into(),
        });
        self
    }

    /// The primary span, if any.
    pub fn span(&self) -> Option<Span> {
        self.labels.first().map(|l| l.span)
    }

    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}] {}", self.code, self.message)
    }
}

/// A list of diagnostics; the error type of every stage.
#[derive(Clone, Debug, PartialEq, Serialize, Default)]
#[serde(transparent)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl Diagnostics {
    pub fn one(d: Diagnostic) -> Self {
        Diagnostics(vec![d])
    }
    pub fn has_errors(&self) -> bool {
        self.0.iter().any(Diagnostic::is_error)
    }
    pub fn push(&mut self, d: Diagnostic) {
        self.0.push(d)
    }
    pub fn extend(&mut self, other: Diagnostics) {
        self.0.extend(other.0)
    }
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
    pub fn iter(&self) -> impl Iterator<Item = &Diagnostic> {
        self.0.iter()
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{d}")?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

/// Diagnostics kept up to a cap per code (the rest only counted), so bad input
/// with a million mistakes costs memory and output for a few.
#[derive(Clone, Debug, Default)]
pub struct CappedSink {
    kept: Diagnostics,
    counts: std::collections::BTreeMap<&'static str, usize>,
}

/// Diagnostics kept per code by [`CappedSink`], as in the session reader.
pub const MAX_PER_CODE: usize = 10;

impl CappedSink {
    pub fn push(&mut self, d: Diagnostic) {
        let n = self.counts.entry(d.code).or_insert(0);
        *n += 1;
        if *n <= MAX_PER_CODE {
            self.kept.push(d);
        }
    }

    /// Counts one diagnostic of `code` and builds it (calls `make`) only when it is kept:
    /// past the cap a hostile input's thousands of errors cost a count each, not a message
    /// and a did-you-mean search.
    pub fn push_with(&mut self, code: &'static str, make: impl FnOnce() -> Diagnostic) {
        let n = self.counts.entry(code).or_insert(0);
        *n += 1;
        if *n <= MAX_PER_CODE {
            let d = make();
            debug_assert_eq!(
                d.code, code,
                "push_with: the code and the diagnostic's code differ"
            );
            self.kept.push(d);
        }
    }

    pub fn is_empty(&self) -> bool {
        self.kept.is_empty()
    }

    /// The kept diagnostics plus, per code over the cap, a note (W0900) of how many were not kept.
    pub fn finish(mut self) -> Diagnostics {
        for (code, n) in &self.counts {
            if *n > MAX_PER_CODE {
                let more = n - MAX_PER_CODE;
                self.kept.push(
                    Diagnostic::unlocated(
                        "W0900",
                        Severity::Warning,
                        format!("{more} more {code} diagnostics not shown ({n} in all)"),
                    )
                    .with_help("fix the ones shown above first"),
                );
            }
        }
        self.kept
    }
}

/// The error of every stage that reads outside input: the input was rejected
/// (exit 1), or it could not be read or written (exit 2). Both are coded
/// diagnostics; codes live only in [`Diagnostic`], never in message strings.
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// The input was read and rejected: located, coded diagnostics (exit 1).
    Rejected(Diagnostics),
    /// A file or stream could not be read or written (exit 2), e.g. E0901.
    Io(Diagnostic),
}

impl Error {
    /// An I/O failure on `what` (a file name or "stdin").
    pub fn io(what: &str, e: &std::io::Error) -> Error {
        Error::Io(Diagnostic::unlocated(
            "E0901",
            Severity::Error,
            format!("cannot read or write {what}: {e}"),
        ))
    }

    /// The diagnostics of the error.
    pub fn diagnostics(&self) -> Vec<Diagnostic> {
        match self {
            Error::Rejected(ds) => ds.0.clone(),
            Error::Io(d) => vec![d.clone()],
        }
    }

    /// The exit code a command ends with: 1 rejected, 2 I/O.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Rejected(_) => 1,
            Error::Io(_) => 2,
        }
    }
}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Error::Io(Diagnostic::unlocated(
            "E0901",
            Severity::Error,
            format!("input/output error: {e}"),
        ))
    }
}

impl From<Diagnostics> for Error {
    fn from(ds: Diagnostics) -> Self {
        Error::Rejected(ds)
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Rejected(ds) => write!(f, "{ds}"),
            Error::Io(d) => write!(f, "{d}"),
        }
    }
}

impl std::error::Error for Error {}

/// What the spans of a diagnostic point into, for rendering.
#[derive(Clone, Copy, Debug)]
pub enum Source<'a> {
    /// A `.gest` script: its name and full text.
    Script { name: &'a str, text: &'a str },
    /// A landmark session: its name (spans carry frames and times).
    Session { name: &'a str },
}

/// 1-based line and column of a byte offset in `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..floor_char_boundary(text, offset)];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rsplit('\n')
        .next()
        .map(|l| l.chars().count())
        .unwrap_or(0)
        + 1;
    (line, col)
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Renders one diagnostic as text without colours (stable, for golden files and logs).
pub fn render(d: &Diagnostic, source: Source<'_>) -> String {
    let script_labels = d
        .labels
        .iter()
        .all(|l| matches!(l.span, Span::Script { .. }));
    match source {
        Source::Script { name, text } if script_labels => render_miette(d, name, text),
        Source::Script { name, .. } | Source::Session { name } => render_plain(d, name, None),
    }
}

/// Renders every diagnostic, separated by blank lines. A script line is shown
/// (as an excerpt) once: later diagnostics on the same line get the short form.
pub fn render_all(ds: &Diagnostics, source: Source<'_>) -> String {
    let mut shown = std::collections::HashSet::new();
    ds.iter()
        .map(|d| match (source, d.span()) {
            (Source::Script { name, text }, Some(Span::Script { start, .. })) => {
                let line = text.as_bytes()[..start.min(text.len())]
                    .iter()
                    .filter(|b| **b == b'\n')
                    .count();
                if shown.insert(line) {
                    render(d, source)
                } else {
                    render_short(d, name, text)
                }
            }
            _ => render(d, source),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Lines longer than this are not quoted in an excerpt (the position is given):
/// the excerpt renderer cannot go past column 65,535, and a minified file's
/// one line would be printed once per diagnostic.
pub const MAX_EXCERPT_LINE: usize = 400;

/// `name:line:col: error[CODE]: message` and the plain labels, without an excerpt.
fn render_short(d: &Diagnostic, name: &str, text: &str) -> String {
    let mut out = String::new();
    if let Some(Span::Script { start, .. }) = d.span() {
        let (l, c) = line_col(text, start);
        out = format!(
            "{name}:{l}:{c}: {}[{}]: {}\n",
            sev_word(d.severity),
            d.code,
            d.message
        );
    }
    let plain = render_plain(d, name, Some(text));
    // The plain form's first line repeats the message; keep its labels and help.
    out.push_str(plain.split_once('\n').map_or("", |(_, rest)| rest));
    out
}

fn render_miette(d: &Diagnostic, name: &str, text: &str) -> String {
    // Long lines (and spans past column 65,535, where miette panics) get the short form.
    let long = d.labels.iter().any(|l| match l.span {
        Span::Script { start, end } => {
            let s = floor_char_boundary(text, start.min(text.len()));
            let e = floor_char_boundary(text, end.clamp(s, text.len()));
            let line_start = text[..s].rfind('\n').map_or(0, |i| i + 1);
            let line_end = text[e..].find('\n').map_or(text.len(), |i| e + i);
            line_end - line_start > MAX_EXCERPT_LINE
        }
        Span::Session { .. } => false,
    });
    if long {
        return render_short(d, name, text);
    }
    use miette::{
        GraphicalReportHandler, GraphicalTheme, LabeledSpan, MietteDiagnostic, NamedSource,
    };
    let len = text.len();
    let labels: Vec<LabeledSpan> = d
        .labels
        .iter()
        .enumerate()
        .filter_map(|(i, l)| match l.span {
            Span::Script { start, end } => {
                let s = start.min(len);
                let e = end.clamp(s, len);
                let msg = Some(l.message.clone());
                Some(if i == 0 {
                    LabeledSpan::new_primary_with_span(msg, (s, e - s))
                } else {
                    LabeledSpan::new_with_span(msg, (s, e - s))
                })
            }
            Span::Session { .. } => None,
        })
        .collect();
    let mut md = MietteDiagnostic::new(d.message.clone())
        .with_code(d.code)
        .with_severity(match d.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
        })
        .with_labels(labels);
    if let Some(h) = &d.help {
        md = md.with_help(h.clone());
    }
    let report = miette::Report::new(md).with_source_code(NamedSource::new(name, text.to_string()));
    let mut out = String::new();
    let handler = GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
        .with_width(100)
        .with_links(false);
    if handler.render_report(&mut out, report.as_ref()).is_err() {
        return render_plain(d, name, Some(text));
    }
    // Position summary line that tools can grep: name:line:col.
    if let Some(Span::Script { start, .. }) = d.span() {
        let (l, c) = line_col(text, start);
        out = format!(
            "{name}:{l}:{c}: {}[{}]: {}\n{out}",
            sev_word(d.severity),
            d.code,
            d.message
        );
    }
    out
}

fn sev_word(s: Severity) -> &'static str {
    match s {
        Severity::Error => "error",
        Severity::Warning => "warning",
    }
}

fn render_plain(d: &Diagnostic, name: &str, text: Option<&str>) -> String {
    let mut out = format!("{}[{}]: {}\n", sev_word(d.severity), d.code, d.message);
    for (i, l) in d.labels.iter().enumerate() {
        let arrow = if i == 0 { "-->" } else { "..." };
        let at = match (l.span, text) {
            (Span::Script { start, .. }, Some(t)) => {
                let (line, col) = line_col(t, start);
                format!("line {line}, column {col}")
            }
            (span, _) => span.describe(),
        };
        out.push_str(&format!("  {arrow} {name}: {at}: {}\n", l.message));
    }
    if let Some(h) = &d.help {
        out.push_str(&format!("  help: {h}\n"));
    }
    out
}
