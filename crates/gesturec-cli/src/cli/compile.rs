//! `gesturec compile`: input (script or session) → tokens → AST → (scene) IR → emitters.
//!
//! Takes: a path to a `.gest` script or a landmark session, the emit choice, a scene.
//! Gives: the chosen form on stdout or `-o`, diagnostics on stderr.
//! Must never: implement a stage itself; it only chains library calls.

use super::tokens::session_tokens_from;
use clap::{Args, ValueEnum};
use gesturec::diagnostics::{render_all, Diagnostics, Source};
use gesturec::language::ast::Program;
use gesturec::language::token::{tokens_to_gest, Token};
use gesturec::options::{write_output, Failure};
use gesturec::options::{DwellArgs, ModelArgs};
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct CompileArgs {
    /// The input: a `.gest` script, or a landmark session (gesturec-session or MediaPipe JSONL),
    /// told apart by content (`-` for stdin).
    pub input: PathBuf,
    /// The scene (gesturec-scene JSON, see docs/scene.md) to resolve pointing and palm gestures
    /// against. Needed for `--emit ir|bt|listing`.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// What to print: `tokens` (re-parseable `.gest`), `ast` (the control-flow tree), `ir` (the
    /// checked robot program as gesturec-ir JSON, docs/ir.md), `bt` (BehaviorTree.CPP v4 XML,
    /// docs/bt.md), `listing` (readable pseudo-code with the resolved objects and positions).
    /// Default: `ir` when `--scene` is given, else `ast`.
    #[arg(long, value_enum)]
    pub emit: Option<Emit>,
    /// Output format for `ast`: `text` (stable pretty form) or `json`.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// The while-loop iteration guard written into `bt` output.
    #[arg(long, default_value_t = 100)]
    pub max_iterations: u64,
    /// Write the output to this file instead of stdout (through a temporary file renamed at the
    /// end; an output that is one of the inputs is refused).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub session: SessionArgs,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Emit {
    /// The token stream, as `.gest` text that parses back to the same tokens.
    Tokens,
    /// The control-flow AST.
    Ast,
    /// The checked robot program, gesturec-ir JSON (needs --scene).
    Ir,
    /// BehaviorTree.CPP v4 XML (needs --scene).
    Bt,
    /// Readable pseudo-code with resolved objects and positions (needs --scene).
    Listing,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Text,
    Json,
}

/// A program's input: a `.gest` script (its text), or a landmark session
/// (already turned into tokens by the streaming pipeline).
pub struct Input {
    pub name: String,
    pub kind: InputKind,
}

pub enum InputKind {
    Script { text: String },
    Session { tokens: Vec<Token> },
}

impl Input {
    /// How to render diagnostics about this input (line and column, or frames and times).
    pub fn source(&self) -> Source<'_> {
        match &self.kind {
            InputKind::Script { text } => Source::Script {
                name: &self.name,
                text,
            },
            InputKind::Session { .. } => Source::Session { name: &self.name },
        }
    }

    /// The script text (empty for a session).
    pub fn text(&self) -> &str {
        match &self.kind {
            InputKind::Script { text } => text,
            InputKind::Session { .. } => "",
        }
    }

    /// The input's tokens; lexer errors of a script are printed and reject it.
    pub fn tokens(&self) -> Result<Vec<Token>, Failure> {
        match &self.kind {
            InputKind::Script { text } => gesturec::language::lexer::lex(text).map_err(|ds| {
                report(&ds, self.source());
                Failure::Rejected
            }),
            InputKind::Session { tokens } => Ok(tokens.clone()),
        }
    }
}

/// Options for landmark-session inputs (the model and the dwell filter).
#[derive(Args, Debug, Clone)]
#[command(next_help_heading = "Landmark sessions")]
pub struct SessionArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub dwell: DwellArgs,
}

/// What an input is, from its first bytes (read once; see [`read_input`]).
pub enum Sniffed {
    /// A `.gest` script (anything that does not start a JSON object).
    Script,
    /// A landmark session (a JSON object with no `format`, or format gesturec-session).
    Session,
    /// Another gesturec JSON file: its `format` value (e.g. gesturec-ir, gesturec-scene).
    Other(String),
    /// Not UTF-8 text: read it whole to report where (E0904).
    NotUtf8,
}

/// Tells a script, a session and another gesturec JSON file apart from the first bytes.
pub fn sniff(head: &[u8]) -> Sniffed {
    // An invalid byte (not a character cut at the end of the head) is reported with its position.
    if std::str::from_utf8(head).is_err_and(|e| e.error_len().is_some()) {
        return Sniffed::NotUtf8;
    }
    let text = String::from_utf8_lossy(head);
    if !gesturec::hands::pipeline::looks_like_session(&text) {
        return Sniffed::Script;
    }
    match json_format(&text) {
        Some(f) if f != gesturec::hands::session::FORMAT => Sniffed::Other(f),
        _ => Sniffed::Session,
    }
}

/// The string value of a top-level `"format"` key among the first bytes, if any.
fn json_format(head: &str) -> Option<String> {
    let i = head.find("\"format\"")?;
    let rest = head[i + 8..]
        .trim_start()
        .strip_prefix(':')?
        .trim_start()
        .strip_prefix('"')?;
    Some(rest[..rest.find('"')?].to_string())
}

/// Reads an input once (a file, or stdin for `-`): a landmark session (told by
/// content) is streamed through the pipeline into tokens; a `.gest` script is
/// read whole (capped at `--max-input-bytes`, UTF-8 checked).
pub fn read_input(path: &Path, session: &SessionArgs) -> Result<Input, Failure> {
    let name = gesturec::io::display_name(path);
    let (head, reader) =
        gesturec::io::open_sniffed(path).map_err(|e| Failure::from_plain(e, &name))?;
    match sniff(&head) {
        Sniffed::Session => {
            let out = session_tokens_from(reader, &name, &session.model, &session.dwell, false)?;
            Ok(Input {
                name,
                kind: InputKind::Session { tokens: out.tokens },
            })
        }
        Sniffed::Other(f) => {
            let d = gesturec::Diagnostic::unlocated(
                "E0200",
                gesturec::diagnostics::Severity::Error,
                format!("{name} is a {f} file (JSON with \"format\": \"{f}\"), not a .gest script or a landmark session"),
            )
            .with_help("give a .gest script or a gesturec-session / MediaPipe session; `gesturec simulate` runs gesturec-ir files");
            report(&Diagnostics::one(d), Source::Session { name: &name });
            Err(Failure::Rejected)
        }
        Sniffed::Script | Sniffed::NotUtf8 => {
            let limits = session.model.limits.io();
            let text = gesturec::io::read_capped(reader, &name, &limits)
                .and_then(|b| gesturec::io::utf8(b, &name))
                .map_err(|e| Failure::from_plain(e, &name))?;
            Ok(Input {
                name,
                kind: InputKind::Script { text },
            })
        }
    }
}

/// Prints diagnostics to stderr.
pub fn report(ds: &Diagnostics, source: Source<'_>) {
    if !ds.is_empty() {
        eprint!("{}", render_all(ds, source));
    }
}

pub use gesturec::options::read_scene;

/// The program of an input (script or session), with its diagnostics printed.
/// Warnings are printed, errors reject the input.
pub fn program_from_input(input: &Input) -> Result<Program, Failure> {
    let parsed = gesturec::language::parser::parse(input.tokens()?);
    report(&parsed.diagnostics, input.source());
    match parsed.program {
        Some(p) if !parsed.diagnostics.has_errors() => {
            if p.body.is_empty() {
                // Valid, but never what was meant (the live compiler starts from an empty
                // program, so only the commands warn).
                report(&Diagnostics::one(empty_program()), input.source());
            }
            Ok(p)
        }
        _ => Err(Failure::Rejected),
    }
}

/// W0409: the input holds no statement (an empty script, a session in which no gesture
/// was recognised); the run goes on (exit 0).
fn empty_program() -> gesturec::diagnostics::Diagnostic {
    gesturec::diagnostics::Diagnostic::unlocated(
        "W0409",
        gesturec::diagnostics::Severity::Warning,
        "the program is empty: no move was taught, so the robot would do nothing",
    )
    .with_help("a program needs at least one move (`point` at an object, then `point` where it goes); check that the right file was given")
}

/// Compiles against the scene, printing warnings; the IR has line numbers for scripts.
pub fn compile_input(
    input: &Input,
    program: &Program,
    scene: &gesturec::world::scene::Scene,
) -> Result<gesturec::ir::Program, Failure> {
    match gesturec::compile(program, scene) {
        Ok((mut ir, warnings)) => {
            report(&warnings, input.source());
            ir.annotate_lines(input.text());
            Ok(ir)
        }
        Err(ds) => {
            report(&ds, input.source());
            Err(Failure::Rejected)
        }
    }
}

pub fn run(args: CompileArgs) -> Result<(), Failure> {
    let emit = args.emit.unwrap_or(if args.scene.is_some() {
        Emit::Ir
    } else {
        Emit::Ast
    });
    if matches!(emit, Emit::Ir | Emit::Bt | Emit::Listing) && args.scene.is_none() {
        return Err(Failure::usage(
            "`--emit ir`, `bt` and `listing` need the scene the gestures point into: add `--scene SCENE.json`",
        ));
    }
    let mut inputs = vec![args.input.as_path()];
    inputs.extend(args.scene.as_deref());
    inputs.extend(args.session.model.calibration.as_deref());
    gesturec::options::refuse_same_file(args.output.as_deref(), &inputs)?;
    if args.scene.as_deref().is_some_and(gesturec::io::is_stdin)
        && gesturec::io::is_stdin(&args.input)
    {
        return Err(Failure::usage(
            "only one input can be stdin (`-`): the script or the scene",
        ));
    }
    let input = read_input(&args.input, &args.session)?;
    if emit == Emit::Tokens {
        return write_output(
            args.output.as_deref(),
            &tokens_to_gest(&input.tokens()?, true),
        );
    }
    let scene = match &args.scene {
        Some(p) => Some(read_scene(p, &args.session.model.limits.io())?),
        None => None,
    };
    let program = program_from_input(&input)?;
    let text = match (emit, &scene) {
        (Emit::Ast, _) | (Emit::Tokens, _) => match args.format {
            Format::Text => program.pretty(),
            Format::Json => {
                serde_json::to_string_pretty(&program).map_err(|e| Failure::usage(e.to_string()))?
                    + "\n"
            }
        },
        (_, None) => return Err(Failure::usage("this output needs --scene")),
        (e, Some(scene)) => {
            let ir = compile_input(&input, &program, scene)?;
            match e {
                Emit::Bt => gesturec::emit::bt::emit(
                    &ir,
                    &gesturec::emit::bt::BtOptions {
                        max_iterations: args.max_iterations,
                        ..Default::default()
                    },
                ),
                Emit::Listing => gesturec::emit::listing::emit(&ir),
                _ => ir.to_json(),
            }
        }
    };
    write_output(args.output.as_deref(), &text)
}
