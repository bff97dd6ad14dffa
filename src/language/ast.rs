//! The control-flow AST of a gesture program.
//!
//! Takes: nodes built by `parser` from tokens.
//! Gives: [`Program`] and its statements, each carrying the [`Span`] of the
//! tokens it was made of; a stable pretty form ([`Program::pretty`]), the
//! `.gest` form ([`Program::to_gest`], which parses back to the same AST) and
//! serde JSON.
//! Must never: look at a scene or resolve a deixis (that is `semantics`);
//! recurse deeper than [`crate::language::parser::MAX_DEPTH`] levels (the parser rejects
//! deeper programs, so printing and dropping are safe).

use crate::language::token::{Deixis, Span};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// A whole program: a sequence of statements.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Program {
    pub body: Vec<Stmt>,
}

/// One statement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "stmt", rename_all = "snake_case")]
pub enum Stmt {
    /// `point point`: pick what the first ray designates, place where the second does.
    Move(Move),
    /// `loop palm stmt+ end`: for each object of the group under the palm.
    ForEach(ForEach),
    /// `loop cond+ stmt+ end`: while every condition holds.
    While(While),
    /// `loop stmt+ end count`: repeat n times.
    Repeat(Repeat),
    /// One or more consecutive `branch cond* stmt+ end`: an if / else-if chain.
    If(IfChain),
}

impl Stmt {
    /// The span of the whole statement.
    pub fn span(&self) -> Span {
        match self {
            Stmt::Move(m) => m.span,
            Stmt::ForEach(f) => f.span,
            Stmt::While(w) => w.span,
            Stmt::Repeat(r) => r.span,
            Stmt::If(i) => i.span,
        }
    }
}

/// A pointing or palm gesture as written: its deixis (None when bare) and span.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Deictic {
    pub deixis: Option<Deixis>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Move {
    pub pick: Deictic,
    pub place: Deictic,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForEach {
    /// The palm gesture that selects the group.
    pub group: Deictic,
    pub body: Vec<Stmt>,
    /// The `loop` opener.
    pub opener: Span,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct While {
    pub conds: Vec<Cond>,
    pub body: Vec<Stmt>,
    pub opener: Span,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Repeat {
    pub body: Vec<Stmt>,
    pub count: Count,
    pub opener: Span,
    pub span: Span,
}

/// A count `ten* digit? yes`: n = 10 x tens + digit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Count {
    pub tens: u32,
    pub digit: Option<u8>,
    pub span: Span,
}

impl Count {
    /// The number of repetitions.
    pub fn value(&self) -> u64 {
        10 * u64::from(self.tens) + u64::from(self.digit.unwrap_or(0))
    }
}

/// An if / else-if chain: the first arm whose conditions all hold runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IfChain {
    pub arms: Vec<Arm>,
    pub span: Span,
}

/// One `branch cond* stmt+ end`. An arm with no conditions always holds (an else).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Arm {
    pub conds: Vec<Cond>,
    pub body: Vec<Stmt>,
    pub opener: Span,
    pub span: Span,
}

/// A condition on the subject (see `docs/language.md`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cond {
    pub kind: CondKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "cond", rename_all = "snake_case")]
pub enum CondKind {
    /// Thumb up: the subject is there.
    Present,
    /// Thumb down: the subject is not there.
    Absent,
    /// Pinch: the subject's width across the gripper is within `metres` ± tolerance.
    Width { metres: f64 },
}

fn deictic_text(keyword: &str, d: &Deictic) -> String {
    match &d.deixis {
        Some(x) => format!("{keyword} {x}"),
        None => keyword.to_string(),
    }
}

fn cond_text(c: &Cond) -> String {
    match c.kind {
        CondKind::Present => "yes".into(),
        CondKind::Absent => "no".into(),
        CondKind::Width { metres } => format!("pinch {metres}"),
    }
}

fn count_text(c: &Count) -> String {
    let mut parts: Vec<String> = std::iter::repeat_n("ten".to_string(), c.tens as usize).collect();
    if let Some(d) = c.digit {
        parts.push(
            match d {
                1 => "point",
                2 => "two",
                3 => "three",
                4 => "four",
                _ => "palm",
            }
            .to_string(),
        );
    }
    parts.push("yes".into());
    parts.join(" ")
}

impl Program {
    /// A stable, indented, human-readable form of the AST (no spans).
    ///
    /// ```
    /// let p = gesturec::parse_script("loop point @a point @b end three yes")?;
    /// assert_eq!(p.pretty(), "program\n  repeat 3 times\n    move pick @a place @b\n");
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn pretty(&self) -> String {
        let mut out = String::from("program\n");
        pretty_block(&self.body, 1, &mut out);
        out
    }

    /// The program as `.gest` text; parsing it gives back the same AST (spans aside).
    ///
    /// ```
    /// let src = "branch pinch 0.04 point @a point (0.5, -0.2) end";
    /// let p = gesturec::parse_script(src)?;
    /// let again = gesturec::parse_script(&p.to_gest())?;
    /// assert_eq!(p.pretty(), again.pretty());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn to_gest(&self) -> String {
        let mut out = String::new();
        gest_block(&self.body, 0, &mut out);
        out
    }
}

fn pretty_block(body: &[Stmt], depth: usize, out: &mut String) {
    for s in body {
        pretty_stmt(s, depth, out);
    }
}

fn pretty_stmt(s: &Stmt, depth: usize, out: &mut String) {
    let pad = "  ".repeat(depth);
    match s {
        Stmt::Move(m) => {
            let _ = writeln!(
                out,
                "{pad}move pick {} place {}",
                deixis_or_bare(&m.pick),
                deixis_or_bare(&m.place)
            );
        }
        Stmt::ForEach(f) => {
            let _ = writeln!(
                out,
                "{pad}for-each group {}",
                deictic_text("palm", &f.group)
            );
            pretty_block(&f.body, depth + 1, out);
        }
        Stmt::While(w) => {
            let conds: Vec<String> = w.conds.iter().map(cond_text).collect();
            let _ = writeln!(out, "{pad}while {}", conds.join(" and "));
            pretty_block(&w.body, depth + 1, out);
        }
        Stmt::Repeat(r) => {
            let _ = writeln!(out, "{pad}repeat {} times", r.count.value());
            pretty_block(&r.body, depth + 1, out);
        }
        Stmt::If(chain) => {
            for (i, arm) in chain.arms.iter().enumerate() {
                let head = if i == 0 { "if" } else { "else-if" };
                if arm.conds.is_empty() {
                    let word = if i == 0 { "always" } else { "else" };
                    let _ = writeln!(out, "{pad}{word}");
                } else {
                    let conds: Vec<String> = arm.conds.iter().map(cond_text).collect();
                    let _ = writeln!(out, "{pad}{head} {}", conds.join(" and "));
                }
                pretty_block(&arm.body, depth + 1, out);
            }
        }
    }
}

fn deixis_or_bare(d: &Deictic) -> String {
    match &d.deixis {
        Some(x) => x.to_string(),
        None => "<bare>".to_string(),
    }
}

fn gest_block(body: &[Stmt], depth: usize, out: &mut String) {
    for s in body {
        gest_stmt(s, depth, out);
    }
}

fn gest_stmt(s: &Stmt, depth: usize, out: &mut String) {
    let pad = "  ".repeat(depth);
    match s {
        Stmt::Move(m) => {
            let _ = writeln!(
                out,
                "{pad}{} {}",
                deictic_text("point", &m.pick),
                deictic_text("point", &m.place)
            );
        }
        Stmt::ForEach(f) => {
            let _ = writeln!(out, "{pad}loop {}", deictic_text("palm", &f.group));
            gest_block(&f.body, depth + 1, out);
            let _ = writeln!(out, "{pad}end");
        }
        Stmt::While(w) => {
            let conds: Vec<String> = w.conds.iter().map(cond_text).collect();
            let _ = writeln!(out, "{pad}loop {}", conds.join(" "));
            gest_block(&w.body, depth + 1, out);
            let _ = writeln!(out, "{pad}end");
        }
        Stmt::Repeat(r) => {
            let _ = writeln!(out, "{pad}loop");
            gest_block(&r.body, depth + 1, out);
            let _ = writeln!(out, "{pad}end {}", count_text(&r.count));
        }
        Stmt::If(chain) => {
            for arm in &chain.arms {
                let conds: Vec<String> = arm.conds.iter().map(cond_text).collect();
                if conds.is_empty() {
                    let _ = writeln!(out, "{pad}branch");
                } else {
                    let _ = writeln!(out, "{pad}branch {}", conds.join(" "));
                }
                gest_block(&arm.body, depth + 1, out);
                let _ = writeln!(out, "{pad}end");
            }
        }
    }
}
