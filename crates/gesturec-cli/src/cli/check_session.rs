//! `gesturec check-session SESSION SCRIPT [--scene SCENE]`: does a recorded (or
//! synthesized) landmark session perform a known script?
//!
//! Takes: a landmark session, the `.gest` script it was meant to perform, the scene
//! its `@ID`s refer to, and the model and dwell options.
//! Gives: a token-by-token comparison on stdout (terminals exactly; payloads within the
//! evaluation's tolerances, `hands::check::Tolerance`: a ray must hit the scripted
//! object or pass within 2 cm of it, or meet the table within 4 cm of the scripted
//! point; a palm within 4 cm; a pinch width within 12 mm), and exit 0 when the session
//! gives the script's program (same terminals, hence the same AST shape, and every
//! payload within tolerance), 1 when it does not or an input was rejected, 2 on usage or
//! I/O errors. For checking a camera set-up against scripted performances.
//! Must never: implement a stage (it chains `pipeline` and `pipeline::eval` calls).

use super::compile::{read_scene, report};
use super::tokens::session_tokens;
use clap::Args;
use gesturec::diagnostics::Source;
use gesturec::hands::check::{payload_deviation, payload_mismatch, Tolerance};
use gesturec::language::token::{Payload, Token};
use gesturec::options::Failure;
use gesturec::options::{DwellArgs, ModelArgs};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct CheckSessionArgs {
    /// The landmark session: gesturec-session or MediaPipe JSONL (`-` for stdin).
    pub session: PathBuf,
    /// The `.gest` script the session was meant to perform (`-` for stdin).
    pub script: PathBuf,
    /// The scene the script's `@ID`s refer to (needed to check pointing at objects).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub dwell: DwellArgs,
}

fn describe_time(t: &Token) -> String {
    match t.span {
        gesturec::language::token::Span::Session { t_start, t_end, .. } => {
            format!("t {t_start:.2}-{t_end:.2} s")
        }
        s => s.describe(),
    }
}

pub fn run(a: CheckSessionArgs) -> Result<(), Failure> {
    if gesturec::io::is_stdin(&a.session) && gesturec::io::is_stdin(&a.script) {
        return Err(Failure::usage(
            "only one input can be stdin (`-`): the session or the script",
        ));
    }
    let name = gesturec::io::display_name(&a.script);
    let text = gesturec::io::read_text(&a.script, &a.model.limits.io())
        .map_err(|e| Failure::from_plain(e, &name))?;
    let expected = gesturec::language::lexer::lex(&text).map_err(|ds| {
        report(
            &ds,
            Source::Script {
                name: &name,
                text: &text,
            },
        );
        Failure::Rejected
    })?;
    // The script must itself be a program (so "the same program" means something).
    if let Err(ds) = gesturec::language::parser::parse_tokens(expected.clone()) {
        report(
            &ds,
            Source::Script {
                name: &name,
                text: &text,
            },
        );
        return Err(Failure::Rejected);
    }
    let limits = a.model.limits.io();
    let scene = a
        .scene
        .as_deref()
        .map(|p| read_scene(p, &limits))
        .transpose()?;
    let got = session_tokens(&a.session, &a.model, &a.dwell, true)?.tokens;
    let tol = Tolerance::default();
    let terms = |v: &[Token]| {
        v.iter()
            .map(|t| t.terminal.keyword())
            .collect::<Vec<_>>()
            .join(" ")
    };
    println!("script  ({} tokens): {}", expected.len(), terms(&expected));
    println!("session ({} tokens): {}", got.len(), terms(&got));
    if expected
        .iter()
        .map(|t| t.terminal)
        .ne(got.iter().map(|t| t.terminal))
    {
        let k = expected
            .iter()
            .zip(&got)
            .position(|(e, g)| e.terminal != g.terminal)
            .unwrap_or(expected.len().min(got.len()));
        let at = got
            .get(k)
            .map(|t| format!(" at {}", describe_time(t)))
            .unwrap_or_default();
        let want = expected
            .get(k)
            .map(|t| format!("`{}`", t.terminal.keyword()))
            .unwrap_or_else(|| "the end".into());
        let seen = got
            .get(k)
            .map(|t| format!("`{}`", t.terminal.keyword()))
            .unwrap_or_else(|| "the end".into());
        println!("DIFFERENT: token {k}: the script has {want}, the session gives {seen}{at}");
        println!("help: `gesturec tokens {}` shows the session's tokens with times; hold each pose still for about half a second", a.session.display());
        return Err(Failure::Rejected);
    }
    let mut bad = 0;
    let mut unchecked = 0;
    for (k, (e, g)) in expected.iter().zip(&got).enumerate() {
        let verdict = match (&e.payload, &scene) {
            (Payload::None, _) => "ok".to_string(),
            (_, _) if g.payload == Payload::None => {
                unchecked += 1;
                "not checked (the session carries no payloads: image frame)".to_string()
            }
            (
                Payload::Deixis {
                    deixis: gesturec::language::token::Deixis::Object { .. },
                },
                None,
            ) => {
                unchecked += 1;
                "not checked (give --scene)".to_string()
            }
            (_, sc) => {
                // Without a scene, table points and widths are still checked (table z = 0).
                let sc = sc
                    .clone()
                    .unwrap_or_else(gesturec::world::scene::Scene::empty_table);
                let dev = payload_deviation(e, g, &sc)
                    .map(|(kind, d)| format!(", {} {:.1} mm", kind.name(), d * 1000.0))
                    .unwrap_or_default();
                match payload_mismatch(e, g, &sc, &tol) {
                    None => format!("ok{dev}"),
                    Some(why) => {
                        bad += 1;
                        format!("OUTSIDE TOLERANCE: {why}")
                    }
                }
            }
        };
        println!(
            "{k:>4}  {:<28} {:<10} {verdict}",
            e.to_gest(),
            describe_time(g)
        );
    }
    if bad > 0 {
        println!("DIFFERENT: {bad} payloads outside tolerance");
        return Err(Failure::Rejected);
    }
    println!(
        "SAME PROGRAM: {} tokens, the same terminals (so the same tree), payloads within tolerance{}",
        expected.len(),
        if unchecked > 0 { format!(" ({unchecked} not checked)") } else { String::new() }
    );
    Ok(())
}
