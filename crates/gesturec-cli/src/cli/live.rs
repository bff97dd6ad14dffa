//! `gesturec live [--scene S] [--format json|text] [INPUT|-]`: live teaching.
//!
//! Takes: a landmark session stream (gesturec-session or MediaPipe lines) from a
//! file, a pipe or stdin, read as it arrives; the model and dwell options; a scene.
//! Gives: the live events (`docs/live.md`) as they happen: `json`, one event a
//! line, flushed per event; `text`, a compact live view on a terminal (redrawn
//! in place) or one line per event otherwise.
//! Must never: implement a stage (it drives `gesturec::live::Live`), or wait for
//! the end of the input before writing.

use super::tokens::open_session;
use clap::{Args, ValueEnum};
use gesturec::diagnostics::Error;
use gesturec::live::{Event, Live, LiveOptions};
use gesturec::options::{load_classifier, report, DwellArgs, Failure, ModelArgs};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct LiveArgs {
    /// The landmark stream: gesturec-session or MediaPipe JSONL; `-` (the default) for stdin.
    #[arg(default_value = "-")]
    pub input: PathBuf,
    /// The scene (gesturec-scene JSON): adds `resolved` events (checks, IR, listing).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// `json`: one event per line (docs/live.md); `text`: a live view for people.
    #[arg(long, value_enum, default_value_t = LiveFormat::Json)]
    pub format: LiveFormat,
    /// Least seconds between two `pose` events of one hand when nothing changes.
    #[arg(long, default_value_t = 0.1)]
    pub pose_interval: f64,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub dwell: DwellArgs,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LiveFormat {
    Json,
    Text,
}

pub fn run(a: LiveArgs) -> Result<(), Failure> {
    let scene = match &a.scene {
        Some(p) => Some(gesturec::options::read_scene(p, &a.model.limits.io())?),
        None => None,
    };
    let pipeline = a.dwell.options(&a.model)?;
    let clf = load_classifier(a.model.model.as_deref())?;
    let name = a.input.display().to_string();
    let mut live = match Live::new(
        clf,
        &LiveOptions {
            pipeline,
            pose_interval: a.pose_interval,
        },
        scene,
    ) {
        Ok(l) => l,
        Err(e) => return Err(fail(e, &name)),
    };
    let reader = open_session(&a.input)?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let result = match a.format {
        LiveFormat::Json => live.run(reader, &name, |e| {
            out.write_all(e.to_json().as_bytes())?;
            out.write_all(b"\n")?;
            out.flush()
        }),
        LiveFormat::Text => {
            let mut view = View::new(std::io::stdout().is_terminal());
            live.run(reader, &name, |e| view.show(e, &mut out))
        }
    };
    match result {
        Ok(r) => {
            eprintln!("{}", r.summary(&name));
            Ok(())
        }
        Err(e) => Err(fail(e, &name)),
    }
}

fn fail(e: Error, name: &str) -> Failure {
    match e {
        Error::Rejected(ds) => {
            report(&ds, name);
            Failure::Rejected
        }
        Error::Io(d) => Failure::Io(d),
    }
}

/// The text form: a redrawn view on a terminal, else one line per event.
struct View {
    terminal: bool,
    poses: Vec<(u64, String)>,
    tokens: Vec<String>,
    expect: String,
    program: String,
    notes: Vec<String>,
}

impl View {
    fn new(terminal: bool) -> View {
        View {
            terminal,
            poses: vec![],
            tokens: vec![],
            expect: String::new(),
            program: String::new(),
            notes: vec![],
        }
    }

    fn note(&mut self, s: String) {
        self.notes.push(s);
        if self.notes.len() > 4 {
            self.notes.remove(0);
        }
    }

    /// The event as one line (for a pipe), and the view's state updated.
    fn line(&mut self, e: &Event) -> Option<String> {
        match e {
            Event::Started(s) => Some(format!("started: {}", s.input)),
            Event::Pose(p) => {
                let s = format!(
                    "hand {}: {} {:.2}  {:?}{} {:.0}%",
                    p.hand,
                    p.label,
                    p.probability,
                    p.dwell,
                    p.dwell_label
                        .as_ref()
                        .map(|l| format!(" {l}"))
                        .unwrap_or_default(),
                    100.0 * p.progress
                )
                .to_lowercase();
                match self.poses.iter_mut().find(|(h, _)| *h == p.hand) {
                    Some(slot) => slot.1 = s.clone(),
                    None => self.poses.push((p.hand, s.clone())),
                }
                Some(format!("pose  {s}"))
            }
            Event::HandLost(h) => {
                self.poses.retain(|(id, _)| *id != h.hand);
                Some(format!("hand {} lost", h.hand))
            }
            Event::Token(t) => {
                self.tokens.push(t.token.terminal.keyword().to_string());
                Some(format!(
                    "token {}  ({})",
                    t.token.to_gest(),
                    t.token.span.describe()
                ))
            }
            Event::Undo(u) => {
                let what = u
                    .removed
                    .as_ref()
                    .map(|t| t.to_gest())
                    .unwrap_or_else(|| "nothing".into());
                if u.removed.is_some() && !u.removed_was_unexpected {
                    self.tokens.pop();
                }
                let s = format!("undo: removed {what}");
                self.note(s.clone());
                Some(s)
            }
            Event::Unexpected(u) => {
                let s = format!(
                    "not here: {} (dropped); expected {}",
                    u.token.terminal.keyword(),
                    u.expected.text
                );
                self.note(s.clone());
                Some(s)
            }
            Event::Expect(x) => {
                self.expect = x.text.clone();
                Some(format!("next: {}", x.text))
            }
            Event::Program(p) => {
                self.program = p.text.clone();
                let head = if p.complete {
                    "program (complete):"
                } else {
                    "program so far:"
                };
                Some(format!("{head}\n{}", indent(&p.text)))
            }
            Event::Resolved(r) => {
                let mut s = format!(
                    "checked {} tokens: {}",
                    r.checked_tokens,
                    if r.ok { "ok" } else { "errors" }
                );
                for d in &r.diagnostics {
                    s.push_str(&format!(
                        "\n  {} {}: {}",
                        d.code,
                        d.span().map(|s| s.describe()).unwrap_or_default(),
                        d.message
                    ));
                }
                if let Some(l) = &r.listing {
                    s.push_str(&format!("\n{}", indent(l)));
                }
                self.note(s.lines().next().unwrap_or_default().to_string());
                for d in &r.diagnostics {
                    self.note(format!("{} {}", d.code, d.message));
                }
                Some(s)
            }
            Event::Diagnostic(d) => {
                let s = format!("{} {}", d.diagnostic.code, d.diagnostic.message);
                self.note(s.clone());
                Some(s)
            }
            Event::Reset(_) => {
                self.tokens.clear();
                Some("reset".into())
            }
            Event::Finished(f) => Some(format!(
                "finished: {} tokens, {}{}",
                f.tokens,
                if f.complete { "complete" } else { "incomplete" },
                f.gest
                    .as_ref()
                    .map(|g| format!("\n{}", indent(g)))
                    .unwrap_or_default()
            )),
        }
    }

    fn show(&mut self, e: &Event, out: &mut impl Write) -> std::io::Result<()> {
        let line = self.line(e);
        if !self.terminal {
            if let Some(l) = line {
                writeln!(out, "{l}")?;
            }
            return out.flush();
        }
        if let Event::Finished(_) = e {
            if let Some(l) = line {
                writeln!(out, "{l}")?;
            }
            return out.flush();
        }
        // Home, clear, redraw.
        let mut s = String::from("\x1b[H\x1b[J");
        s.push_str("gesturec live\n\n");
        if self.poses.is_empty() {
            s.push_str("pose:    (no hand)\n");
        }
        for (_, p) in &self.poses {
            s.push_str(&format!("pose:    {p}\n"));
        }
        s.push_str(&format!(
            "tokens:  {}\n",
            if self.tokens.is_empty() {
                "(none)".to_string()
            } else {
                self.tokens.join(" ")
            }
        ));
        s.push_str(&format!(
            "next:    {}\n\nprogram:\n{}",
            self.expect,
            indent(&self.program)
        ));
        if !self.notes.is_empty() {
            s.push('\n');
            for n in &self.notes {
                s.push_str(&format!("! {n}\n"));
            }
        }
        out.write_all(s.as_bytes())?;
        out.flush()
    }
}

fn indent(s: &str) -> String {
    s.lines().map(|l| format!("  {l}\n")).collect()
}
