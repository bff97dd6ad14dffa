//! The robot-program IR: versioned JSON that a robot integrator implements.
//!
//! Takes: nodes built by `semantics::compile` from a checked AST and a scene.
//! Gives: [`Program`] (`{"format":"gesturec-ir","version":1,"scene":…,"program":[…]}`),
//! its JSON form (described by `docs/ir.schema.json`, explained in `docs/ir.md`),
//! and reading it back with a version check.
//! Must never: refer to AST types or scene geometry; hold anything that is not
//! plain data (the emitters and the simulator work from this alone).
//!
//! Every deixis is resolved: a pick is a table position plus the object seen
//! there at compile time (at run time the robot takes the topmost object whose
//! footprint contains the position) or the current element of a for-each; a
//! place is a table position (the object is set down on whatever is under its
//! footprint there). Every node keeps the span of the gestures it came from.

use crate::diagnostics::{Diagnostic, Diagnostics, Severity};
use crate::language::lines::LineIndex;
use crate::language::token::Span;
use serde::{Deserialize, Serialize};

pub const FORMAT: &str = "gesturec-ir";
pub const VERSION: u32 = 1;

/// A whole robot program.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Program {
    pub format: String,
    pub version: u32,
    /// The scene the program was compiled against (a summary).
    pub scene: SceneSummary,
    pub program: Vec<Node>,
}

/// What the compiler knew of the world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneSummary {
    pub table_z: f64,
    pub robot: RobotSummary,
    pub objects: Vec<ObjectSummary>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotSummary {
    pub base: [f64; 3],
    pub reach: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectSummary {
    pub id: String,
    pub label: String,
    pub center: [f64; 3],
    pub size: [f64; 3],
    /// Width across the gripper (the smaller horizontal extent), metres.
    pub width: f64,
}

/// Where a node came from: the span of its gestures (script bytes or session
/// frames and times), plus line and column for scripts when the text was known.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct IrSpan {
    #[serde(flatten)]
    pub span: Span,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<usize>,
}

impl From<Span> for IrSpan {
    fn from(span: Span) -> Self {
        IrSpan {
            span,
            line: None,
            column: None,
        }
    }
}

impl IrSpan {
    /// `line 3, column 5`, or the span's own description.
    pub fn describe(&self) -> String {
        match (self.line, self.column) {
            (Some(l), Some(c)) => format!("line {l}, column {c}"),
            _ => self.span.describe(),
        }
    }

    /// A short form for node names: `L3:5`, or `f120-164` for sessions.
    pub fn short(&self) -> String {
        match (self.line, self.column, self.span) {
            (Some(l), Some(c), _) => format!("L{l}:{c}"),
            (
                _,
                _,
                Span::Session {
                    frame_start,
                    frame_end,
                    ..
                },
            ) => format!("f{frame_start}-{frame_end}"),
            (_, _, Span::Script { start, end }) => format!("b{start}-{end}"),
        }
    }
}

/// One statement of the robot program.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum Node {
    /// Pick an object and place it.
    Move {
        pick: Pick,
        place: Place,
        span: IrSpan,
    },
    /// Run the body `count` times.
    Repeat {
        count: u64,
        body: Vec<Node>,
        span: IrSpan,
    },
    /// While every condition holds for the subject, run the body.
    While {
        conds: Vec<Cond>,
        subject: Subject,
        body: Vec<Node>,
        span: IrSpan,
    },
    /// Run the body once for each member of the group, bound to `var`.
    ForEach {
        var: String,
        group: Group,
        body: Vec<Node>,
        span: IrSpan,
    },
    /// An if / else-if chain: the first arm whose conditions all hold runs.
    If { arms: Vec<Arm>, span: IrSpan },
}

impl Node {
    pub fn span(&self) -> &IrSpan {
        match self {
            Node::Move { span, .. }
            | Node::Repeat { span, .. }
            | Node::While { span, .. }
            | Node::ForEach { span, .. }
            | Node::If { span, .. } => span,
        }
    }
}

/// How a deixis was given.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Via {
    /// A pointing ray cast against the scene.
    Ray,
    /// A ray that missed but passed close to the object (a warning was given).
    NearMiss,
    /// An object named by id (`@ID`).
    Object,
    /// A table point (`(x, y)`).
    Table,
}

/// What to pick.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Pick {
    /// The topmost object whose footprint contains `position` when the pick runs;
    /// `object` is the one the checker found taken there the first time the
    /// step runs (on the taught scene, as the program leaves it); `pointed`
    /// the object the gesture designated, when that is another one (the top
    /// of a pile is taken, not the disc pointed at).
    At {
        position: [f64; 2],
        object: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pointed: Option<String>,
        via: Via,
        span: IrSpan,
    },
    /// The current element of the enclosing for-each that binds `var`.
    Element { var: String, span: IrSpan },
}

impl Pick {
    pub fn span(&self) -> &IrSpan {
        match self {
            Pick::At { span, .. } | Pick::Element { span, .. } => span,
        }
    }
}

/// Where to place: the object's centre goes above `position` (its orientation
/// kept) and it is set down on whatever is under its footprint there. When
/// `on` names an object, the object is placed on top of that one, wherever it
/// stands when the place runs (`position` is where it stood at compile time).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Place {
    pub position: [f64; 2],
    /// The object pointed at as the target (place on top of it, followed), if any.
    pub on: Option<String>,
    /// The height of the surface under `position` at compile time (informational).
    pub surface_z: f64,
    pub via: Via,
    pub span: IrSpan,
}

/// What a condition is about.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Subject {
    /// The topmost object whose footprint contains `position`, looked up each
    /// time the condition is evaluated (`object`: the one there at compile time).
    At { position: [f64; 2], object: String },
    /// The current element of the enclosing for-each that binds `var`.
    Element { var: String },
}

/// One condition on the subject.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "test", rename_all = "snake_case")]
pub enum Cond {
    /// Thumb up: the subject is there.
    Present { span: IrSpan },
    /// Thumb down: the subject is not there.
    Absent { span: IrSpan },
    /// Pinch: the subject is there and its width lies in `[min, max]`
    /// (`pinch` ± the tolerance).
    WidthWithin {
        pinch: f64,
        min: f64,
        max: f64,
        span: IrSpan,
    },
}

impl Cond {
    pub fn span(&self) -> &IrSpan {
        match self {
            Cond::Present { span } | Cond::Absent { span } | Cond::WidthWithin { span, .. } => span,
        }
    }
}

/// The group a for-each runs over, resolved at compile time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Group {
    /// The palm point on the table.
    pub palm: [f64; 2],
    /// The centre of the selected cluster.
    pub centre: [f64; 2],
    /// The members, in the order the loop visits them.
    pub members: Vec<Member>,
    pub via: Via,
    pub span: IrSpan,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Member {
    pub id: String,
    /// Its table position at compile time.
    pub position: [f64; 2],
}

/// One arm of an if / else-if chain; no conditions = always holds (the else).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Arm {
    pub conds: Vec<Cond>,
    /// What the conditions are about (None for an arm without conditions).
    pub subject: Option<Subject>,
    pub body: Vec<Node>,
    pub span: IrSpan,
}

impl Program {
    /// Pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_value(self)
            .map(|v| crate::world::scene::pretty_json(&v))
            .unwrap_or_default()
            + "\n"
    }

    /// Reads IR JSON, checking the format and version, repeat counts (at
    /// least 1) and the nesting (at most the parser's `MAX_DEPTH`). Duplicate
    /// keys are rejected as in every JSON reader; the compiler's deepest output
    /// reads back (no serde_json recursion limit).
    pub fn from_json(text: &str) -> Result<Program, Diagnostics> {
        let p: Program = crate::io::json_typed(text).map_err(|e| {
            let at = crate::world::scene::offset_of(text, e.line(), e.column());
            Diagnostics::one(
                Diagnostic::error(
                    "E0506",
                    format!(
                        "not valid gesturec-ir JSON at line {}, column {}: {e}",
                        e.line(),
                        e.column()
                    ),
                    Span::Script {
                        start: at,
                        end: (at + 1).min(text.len()),
                    },
                    "here",
                )
                .with_help("see docs/ir.md and docs/ir.schema.json"),
            )
        })?;
        if p.format != FORMAT || p.version != VERSION {
            return Err(Diagnostics::one(
                Diagnostic::unlocated(
                    "E0506",
                    Severity::Error,
                    format!(
                        "this is {} version {}; this gesturec runs {FORMAT} version {VERSION}",
                        p.format, p.version
                    ),
                )
                .with_help("recompile the program with this gesturec"),
            ));
        }
        fn check(nodes: &[Node], depth: usize) -> Result<(), Diagnostic> {
            let max = 2 * crate::language::parser::MAX_DEPTH;
            for n in nodes {
                let body = match n {
                    Node::Move { .. } => continue,
                    Node::Repeat { count: 0, span, .. } => {
                        return Err(Diagnostic::error(
                            "E0506",
                            "a repeat has count 0; docs/ir.md says at least 1",
                            span.span,
                            "this repeat",
                        )
                        .with_help(
                            "recompile the program with gesturec, or write a count of at least 1",
                        ));
                    }
                    Node::Repeat { body, .. }
                    | Node::While { body, .. }
                    | Node::ForEach { body, .. } => vec![body.as_slice()],
                    Node::If { arms, .. } => arms.iter().map(|a| a.body.as_slice()).collect(),
                };
                if depth + 1 > max {
                    return Err(Diagnostic::error(
                        "E0506",
                        format!("the program nests blocks deeper than {max}"),
                        n.span().span,
                        "too deep",
                    )
                    .with_help(
                        "scripts may nest at most this deep; recompile the program with gesturec",
                    ));
                }
                for b in body {
                    check(b, depth + 1)?;
                }
            }
            Ok(())
        }
        check(&p.program, 0).map_err(Diagnostics::one)?;
        Ok(p)
    }

    /// Fills in line and column of every script span from the script's text
    /// (one line index for the whole program: linear in the text and the program).
    pub fn annotate_lines(&mut self, text: &str) {
        let index = LineIndex::new(text);
        let text = &index;
        fn fix(s: &mut IrSpan, text: &LineIndex) {
            if let Span::Script { start, .. } = s.span {
                let (l, c) = text.line_col(start);
                s.line = Some(l);
                s.column = Some(c);
            }
        }
        fn conds(cs: &mut [Cond], text: &LineIndex) {
            for c in cs {
                match c {
                    Cond::Present { span }
                    | Cond::Absent { span }
                    | Cond::WidthWithin { span, .. } => fix(span, text),
                }
            }
        }
        fn block(nodes: &mut [Node], text: &LineIndex) {
            for n in nodes {
                match n {
                    Node::Move { pick, place, span } => {
                        fix(span, text);
                        match pick {
                            Pick::At { span, .. } | Pick::Element { span, .. } => fix(span, text),
                        }
                        fix(&mut place.span, text);
                    }
                    Node::Repeat { body, span, .. } => {
                        fix(span, text);
                        block(body, text);
                    }
                    Node::While {
                        conds: cs,
                        body,
                        span,
                        ..
                    } => {
                        fix(span, text);
                        conds(cs, text);
                        block(body, text);
                    }
                    Node::ForEach {
                        group, body, span, ..
                    } => {
                        fix(span, text);
                        fix(&mut group.span, text);
                        block(body, text);
                    }
                    Node::If { arms, span } => {
                        fix(span, text);
                        for a in arms {
                            fix(&mut a.span, text);
                            conds(&mut a.conds, text);
                            block(&mut a.body, text);
                        }
                    }
                }
            }
        }
        block(&mut self.program, text);
    }
}

/// Visits every node of a block, depth first, pre-order.
pub fn walk<'a>(nodes: &'a [Node], f: &mut dyn FnMut(&'a Node)) {
    for n in nodes {
        f(n);
        match n {
            Node::Move { .. } => {}
            Node::Repeat { body, .. } | Node::While { body, .. } | Node::ForEach { body, .. } => {
                walk(body, f)
            }
            Node::If { arms, .. } => {
                for a in arms {
                    walk(&a.body, f);
                }
            }
        }
    }
}
