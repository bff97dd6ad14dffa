//! The incremental compiler over tokens: each decided token (or UNDO) updates
//! the program and gives `token` / `undo` / `unexpected`, then `expect`,
//! `program` and, with a scene, `resolved` events.
//!
//! Takes: tokens one at a time (from the dwell filter through `live::Live`, or
//! pushed by a caller), optionally a scene.
//! Gives: [`Event`]s. The parser is LALRPOP's (`language::parser::parse_prefix`):
//! the prefix is re-parsed on every change (a program is tens of tokens; this
//! costs microseconds) and what may come next is the parser's expected-terminal
//! list at the end of the prefix (`UnrecognizedEof`), or, for a complete
//! program, the terminals whose one-token extension the parser accepts.
//! Recovery: a token the parser rejects is reported (`unexpected`) and dropped
//! from the program; it stays on the undo stack, so an UNDO right after it
//! removes it, as the batch compiler's UNDO would (`docs/live.md`).
//! Must never: read frames, or decide what the batch compiler would decide
//! differently for a stream that parses.

use crate::diagnostics::Diagnostic;
use crate::emit;
use crate::language::ast::{Cond, Deictic};
use crate::language::parser::{build::mk_cond, parse_prefix, Prefix};
use crate::language::token::{Span, Terminal, Token};
use crate::live::event::*;
use crate::semantics;
use crate::world::scene::Scene;

#[derive(Clone, Debug)]
struct Entry {
    token: Token,
    /// Dropped as unexpected: on the undo stack, not in the program.
    dropped: bool,
}

/// The token-level incremental compiler (see the module docs).
#[derive(Debug)]
pub struct Teacher {
    stack: Vec<Entry>,
    scene: Option<Scene>,
    sem: semantics::Options,
    /// Tokens checked by the last `resolved` event and whether it was complete.
    last_checked: Option<(usize, bool)>,
}

/// Where the end of a viable prefix stands, from the outline scan.
#[derive(Clone, Copy, Debug, Default)]
struct Context {
    /// The innermost open loop or branch.
    innermost: Option<Terminal>,
    /// Whether its body (or the program, at top level) has no statement yet.
    body_empty: bool,
    /// Whether the last token is a condition.
    last_is_cond: bool,
    /// Tokens forming complete top-level statements.
    complete_prefix: usize,
}

impl Teacher {
    /// A teacher with no tokens; with a scene, `resolved` events are given.
    pub fn new(scene: Option<Scene>) -> Teacher {
        Teacher {
            stack: Vec::new(),
            scene,
            sem: semantics::Options::default(),
            last_checked: None,
        }
    }

    /// The program's tokens (dropped ones left out).
    pub fn tokens(&self) -> Vec<Token> {
        self.stack
            .iter()
            .filter(|e| !e.dropped)
            .map(|e| e.token.clone())
            .collect()
    }

    /// Tokens dropped as unexpected and not undone.
    pub fn dropped(&self) -> usize {
        self.stack.iter().filter(|e| e.dropped).count()
    }

    /// Whether the program parses as a whole.
    pub fn complete(&self) -> bool {
        matches!(parse_prefix(&self.tokens()), Prefix::Complete(_))
    }

    /// The program's `.gest` text when complete.
    pub fn gest(&self) -> Option<String> {
        match parse_prefix(&self.tokens()) {
            Prefix::Complete(p) => Some(p.to_gest()),
            _ => None,
        }
    }

    /// The events of the empty program (`expect`, `program`), for a start or a reset.
    pub fn state_events(&mut self) -> Vec<Event> {
        let mut out = Vec::new();
        self.changed(&mut out);
        out
    }

    /// Adds one token (UNDO removes the one before it) and returns the events.
    pub fn push(&mut self, token: Token, decided: Option<Decided>) -> Vec<Event> {
        let mut out = Vec::new();
        if token.terminal == Terminal::Undo {
            let removed = self.stack.pop();
            let was_dropped = removed.as_ref().is_some_and(|e| e.dropped);
            let nothing = removed.is_none();
            let span = token.span;
            out.push(Event::Undo(UndoEvent {
                undo: token,
                removed: removed.map(|e| e.token),
                removed_was_unexpected: was_dropped,
                decided,
            }));
            if nothing {
                out.push(Event::Diagnostic(DiagnosticEvent {
                    diagnostic: Diagnostic::warning(
                        "W0001",
                        "undo with nothing to undo",
                        span,
                        "ignored",
                    )
                    .with_help(
                        "undo (both fists) removes the gesture before it; here there is none",
                    ),
                }));
            }
            self.changed(&mut out);
            return out;
        }
        let mut trial = self.tokens();
        trial.push(token.clone());
        let n = trial.len();
        match parse_prefix(&trial) {
            Prefix::Rejected { at, diagnostic, .. } if at + 1 >= n => {
                trial.pop();
                let expected = self.expect(&trial);
                self.stack.push(Entry {
                    token: token.clone(),
                    dropped: true,
                });
                out.push(Event::Unexpected(Unexpected {
                    token,
                    decided,
                    diagnostic,
                    expected,
                    dropped: true,
                }));
                return out;
            }
            _ => {}
        }
        self.stack.push(Entry {
            token: token.clone(),
            dropped: false,
        });
        out.push(Event::Token(TokenEvent {
            index: n - 1,
            token,
            decided,
        }));
        self.changed(&mut out);
        out
    }

    /// Discards every token.
    pub fn reset(&mut self) -> Vec<Event> {
        let discarded = self.stack.len();
        self.stack.clear();
        self.last_checked = None;
        let mut out = vec![Event::Reset(ResetEvent { discarded })];
        self.changed(&mut out);
        out
    }

    /// `expect`, `program` and `resolved` after a change.
    fn changed(&mut self, out: &mut Vec<Event>) {
        let tokens = self.tokens();
        let prefix = parse_prefix(&tokens);
        let (outline, cx) = outline(&tokens);
        out.push(Event::Expect(self.expect_with(&tokens, &prefix, &cx)));
        let (complete, ast) = match &prefix {
            Prefix::Complete(p) => (true, Some(p.clone())),
            _ => (false, None),
        };
        let text = outline_text(&outline);
        out.push(Event::Program(ProgramEvent {
            tokens: tokens.len(),
            complete,
            ast: ast.clone(),
            outline,
            text,
        }));
        let Some(scene) = &self.scene else { return };
        // The whole program when complete, else its complete top-level statements.
        let (checked, program) = match ast {
            Some(p) => (tokens.len(), p),
            None => {
                let k = cx.complete_prefix;
                match parse_prefix(&tokens[..k]) {
                    Prefix::Complete(p) => (k, p),
                    _ => return,
                }
            }
        };
        // While incomplete, a statement is checked once, when it completes (and
        // again when an undo changes the complete part).
        let same = self.last_checked.map(|(k, _)| k) == Some(checked);
        if !complete && (same || (checked == 0 && self.last_checked.is_none())) {
            return;
        }
        self.last_checked = Some((checked, complete));
        let ev = match semantics::compile_with(&program, scene, &self.sem) {
            Ok((ir, warnings)) => {
                let listing = complete.then(|| emit::listing::emit(&ir));
                Resolved {
                    complete,
                    checked_tokens: checked,
                    ok: true,
                    ir: complete.then_some(ir),
                    listing,
                    diagnostics: warnings.0,
                }
            }
            Err(ds) => Resolved {
                complete,
                checked_tokens: checked,
                ok: false,
                ir: None,
                listing: None,
                diagnostics: ds.0,
            },
        };
        out.push(Event::Resolved(ev));
    }

    fn expect(&self, tokens: &[Token]) -> Expect {
        let prefix = parse_prefix(tokens);
        let (_, cx) = outline(tokens);
        self.expect_with(tokens, &prefix, &cx)
    }

    fn expect_with(&self, tokens: &[Token], prefix: &Prefix, cx: &Context) -> Expect {
        let (terminals, complete) = match prefix {
            Prefix::Incomplete { expected } => (expected.clone(), false),
            Prefix::Complete(_) => {
                // EOF is accepted: ask the parser which one-token extensions it accepts.
                let mut trial = tokens.to_vec();
                let mut ok = Vec::new();
                for t in Terminal::ALL.iter().filter(|t| **t != Terminal::Undo) {
                    trial.push(Token::new(*t, Span::default()));
                    if !matches!(parse_prefix(&trial), Prefix::Rejected { .. }) {
                        ok.push(*t);
                    }
                    trial.pop();
                }
                (ok, true)
            }
            Prefix::Rejected { .. } => (vec![], false),
        };
        let choices = choices(&terminals, cx, tokens.last().map(|t| t.terminal));
        let mut parts: Vec<String> = choices.iter().map(|c| c.text.clone()).collect();
        if complete {
            parts.push("stop here (the program is complete)".into());
        }
        let text = join_or(&parts);
        Expect {
            after: tokens.len(),
            terminals,
            choices,
            complete,
            text,
        }
    }
}

fn names(ts: &[Terminal]) -> String {
    ts.iter()
        .map(|t| t.keyword().to_uppercase())
        .collect::<Vec<_>>()
        .join(", ")
}

fn join_or(parts: &[String]) -> String {
    match parts.len() {
        0 => "nothing (the gestures so far cannot be continued)".into(),
        1 => parts[0].clone(),
        n => format!("{}, or {}", parts[..n - 1].join(", "), parts[n - 1]),
    }
}

const DIGITS: [Terminal; 5] = [
    Terminal::Point,
    Terminal::Two,
    Terminal::Three,
    Terminal::Four,
    Terminal::Palm,
];
const CONDS: [Terminal; 3] = [Terminal::Yes, Terminal::No, Terminal::Pinch];
const STMTS: [Terminal; 3] = [Terminal::Point, Terminal::Loop, Terminal::Branch];

/// Groups the expected terminals by grammar position, in a person's words.
fn choices(expected: &[Terminal], cx: &Context, last: Option<Terminal>) -> Vec<Choice> {
    let has = |t: Terminal| expected.contains(&t);
    let mut rest: Vec<Terminal> = expected.to_vec();
    let mut out = Vec::new();
    let take = |rest: &mut Vec<Terminal>, ts: &[Terminal]| -> Vec<Terminal> {
        let got: Vec<Terminal> = ts.iter().copied().filter(|t| rest.contains(t)).collect();
        rest.retain(|t| !ts.contains(t));
        got
    };
    let choice = |role: &str, text: String, terminals: Vec<Terminal>| Choice {
        role: role.into(),
        text,
        terminals,
    };
    let body = match cx.innermost {
        Some(Terminal::Branch) => "the branch body",
        Some(_) => "the loop body",
        None => "the program",
    };
    if has(Terminal::Two) {
        // After a repeat loop's `end`: the count.
        let mut ts = take(&mut rest, &[Terminal::Ten]);
        ts.extend(take(&mut rest, &DIGITS));
        let close = take(&mut rest, &[Terminal::Yes]);
        let text = if close.is_empty() {
            "the count: TEN, or a digit (POINT = 1, TWO, THREE, FOUR, PALM = 5)".to_string()
        } else {
            "the count: TEN, a digit, or YES".to_string()
        };
        let mut all = ts;
        all.extend(close);
        out.push(choice("count", text, all));
    } else if expected == [Terminal::Yes] {
        rest.clear();
        out.push(choice(
            "count_close",
            "YES to close the count".into(),
            vec![Terminal::Yes],
        ));
    } else if expected == [Terminal::Point] && last == Some(Terminal::Point) {
        rest.clear();
        out.push(choice(
            "place",
            "the place to put it (POINT)".into(),
            vec![Terminal::Point],
        ));
    } else {
        if has(Terminal::End) {
            let what = match cx.innermost {
                Some(Terminal::Branch) => "END (closes the branch)",
                _ => "END (closes the loop)",
            };
            out.push(choice(
                "end",
                what.into(),
                take(&mut rest, &[Terminal::End]),
            ));
        }
        if has(Terminal::Palm) {
            out.push(choice(
                "group",
                "the group to repeat for (PALM over it)".into(),
                take(&mut rest, &[Terminal::Palm]),
            ));
        }
        if CONDS.iter().any(|t| has(*t)) {
            let ts = take(&mut rest, &CONDS);
            let text = if cx.last_is_cond {
                format!("another condition ({})", names(&ts))
            } else {
                format!("a condition ({})", names(&ts))
            };
            out.push(choice("condition", text, ts));
        }
        if STMTS.iter().any(|t| has(*t)) {
            let ts = take(&mut rest, &STMTS);
            let (role, text) = if cx.body_empty && cx.innermost.is_some() {
                (
                    "first_statement",
                    format!("the first statement of {body} ({})", names(&ts)),
                )
            } else if cx.body_empty {
                ("statement", format!("a statement ({})", names(&ts)))
            } else {
                ("statement", format!("another statement ({})", names(&ts)))
            };
            out.push(choice(role, text, ts));
        }
    }
    for t in rest {
        out.push(choice("other", t.keyword().to_uppercase(), vec![t]));
    }
    out
}

enum Open {
    Loop {
        form: LoopForm,
        group: Option<Deictic>,
        conds: Vec<Cond>,
        body: Vec<Node>,
        ended: bool,
        count: Option<CountSoFar>,
        span: Span,
    },
    Branch {
        conds: Vec<Cond>,
        body: Vec<Node>,
        span: Span,
    },
}

impl Open {
    fn body(&mut self) -> &mut Vec<Node> {
        match self {
            Open::Loop { body, .. } | Open::Branch { body, .. } => body,
        }
    }
    fn extend(&mut self, s: Span) {
        match self {
            Open::Loop { span, .. } | Open::Branch { span, .. } => *span = span.to(s),
        }
    }
    fn into_node(self, complete: bool) -> Node {
        match self {
            Open::Loop {
                form,
                group,
                conds,
                body,
                ended,
                count,
                span,
            } => Node::Loop {
                form,
                group,
                conds,
                body,
                ended,
                count,
                complete,
                span,
            },
            Open::Branch { conds, body, span } => Node::Branch {
                conds,
                body,
                complete,
                span,
            },
        }
    }
}

fn deictic(t: &Token) -> Deictic {
    Deictic {
        deixis: t.payload.deixis().cloned(),
        span: t.span,
    }
}

fn digit(t: Terminal) -> Option<u8> {
    DIGITS.iter().position(|d| *d == t).map(|i| i as u8 + 1)
}

/// The outline of a viable prefix, and where its end stands. The tokens must
/// be a prefix the parser accepts (this mirrors the grammar for display only;
/// the authority is the parser).
fn outline(tokens: &[Token]) -> (Vec<Node>, Context) {
    let mut top: Vec<Node> = Vec::new();
    let mut stack: Vec<Open> = Vec::new();
    let mut complete_prefix = 0;
    for (i, t) in tokens.iter().enumerate() {
        for o in stack.iter_mut() {
            o.extend(t.span);
        }
        // A repeat loop after its `end`: the count.
        if let Some(Open::Loop {
            ended: true, count, ..
        }) = stack.last_mut()
        {
            let c = count.get_or_insert(CountSoFar {
                tens: 0,
                digit: None,
                closed: false,
            });
            match t.terminal {
                Terminal::Ten => c.tens += 1,
                Terminal::Yes => c.closed = true,
                other => c.digit = digit(other),
            }
            if c.closed {
                let node = stack.pop().map(|o| o.into_node(true));
                push_node(&mut stack, &mut top, node);
            }
        } else {
            match t.terminal {
                Terminal::Point => {
                    let body = match stack.last_mut() {
                        Some(o) => o.body(),
                        None => &mut top,
                    };
                    match body.last_mut() {
                        Some(Node::Move {
                            place: place @ None,
                            complete,
                            span,
                            ..
                        }) => {
                            *place = Some(deictic(t));
                            *complete = true;
                            *span = span.to(t.span);
                        }
                        _ => {
                            mark_repeat(&mut stack);
                            let body = match stack.last_mut() {
                                Some(o) => o.body(),
                                None => &mut top,
                            };
                            body.push(Node::Move {
                                pick: deictic(t),
                                place: None,
                                complete: false,
                                span: t.span,
                            });
                        }
                    }
                }
                Terminal::Loop | Terminal::Branch => {
                    mark_repeat(&mut stack);
                    stack.push(if t.terminal == Terminal::Loop {
                        Open::Loop {
                            form: LoopForm::Open,
                            group: None,
                            conds: vec![],
                            body: vec![],
                            ended: false,
                            count: None,
                            span: t.span,
                        }
                    } else {
                        Open::Branch {
                            conds: vec![],
                            body: vec![],
                            span: t.span,
                        }
                    });
                }
                Terminal::Palm => {
                    if let Some(Open::Loop { form, group, .. }) = stack.last_mut() {
                        *form = LoopForm::ForEach;
                        *group = Some(deictic(t));
                    }
                }
                Terminal::Yes | Terminal::No | Terminal::Pinch => match stack.last_mut() {
                    Some(Open::Loop { form, conds, .. }) => {
                        *form = LoopForm::While;
                        conds.push(mk_cond(t.clone()));
                    }
                    Some(Open::Branch { conds, .. }) => conds.push(mk_cond(t.clone())),
                    None => {}
                },
                Terminal::End => match stack.pop() {
                    Some(Open::Loop {
                        form: LoopForm::Repeat | LoopForm::Open,
                        group,
                        conds,
                        body,
                        span,
                        ..
                    }) => {
                        stack.push(Open::Loop {
                            form: LoopForm::Repeat,
                            group,
                            conds,
                            body,
                            ended: true,
                            count: None,
                            span,
                        });
                    }
                    Some(Open::Loop {
                        form,
                        group,
                        conds,
                        body,
                        span,
                        ..
                    }) => {
                        let node = Some(Node::Loop {
                            form,
                            group,
                            conds,
                            body,
                            ended: true,
                            count: None,
                            complete: true,
                            span,
                        });
                        push_node(&mut stack, &mut top, node);
                    }
                    Some(b @ Open::Branch { .. }) => {
                        let node = Some(b.into_node(true));
                        push_node(&mut stack, &mut top, node);
                    }
                    None => {}
                },
                _ => {}
            }
        }
        if stack.is_empty()
            && !matches!(
                top.last(),
                Some(Node::Move {
                    complete: false,
                    ..
                })
            )
        {
            complete_prefix = i + 1;
        }
    }
    let (innermost, body_empty) = match stack.last() {
        Some(Open::Loop { body, .. }) => (Some(Terminal::Loop), body.is_empty()),
        Some(Open::Branch { body, .. }) => (Some(Terminal::Branch), body.is_empty()),
        None => (None, top.is_empty()),
    };
    let last_is_cond = tokens.last().is_some_and(|t| CONDS.contains(&t.terminal))
        && !matches!(stack.last(), Some(Open::Loop { ended: true, .. }));
    while let Some(o) = stack.pop() {
        let node = Some(o.into_node(false));
        push_node(&mut stack, &mut top, node);
    }
    (
        top,
        Context {
            innermost,
            body_empty,
            last_is_cond,
            complete_prefix,
        },
    )
}

/// The first statement of a loop with no group and no conditions makes it a repeat loop.
fn mark_repeat(stack: &mut [Open]) {
    if let Some(Open::Loop {
        form: form @ LoopForm::Open,
        ..
    }) = stack.last_mut()
    {
        *form = LoopForm::Repeat;
    }
}

fn push_node(stack: &mut [Open], top: &mut Vec<Node>, node: Option<Node>) {
    let Some(node) = node else { return };
    match stack.last_mut() {
        Some(o) => o.body().push(node),
        None => top.push(node),
    }
}

fn deixis_text(d: &Deictic) -> String {
    match &d.deixis {
        Some(x) => x.to_string(),
        None => "<bare>".into(),
    }
}

fn conds_text(conds: &[Cond]) -> String {
    conds
        .iter()
        .map(|c| match c.kind {
            crate::language::ast::CondKind::Present => "yes".to_string(),
            crate::language::ast::CondKind::Absent => "no".to_string(),
            crate::language::ast::CondKind::Width { metres } => format!("pinch {metres}"),
        })
        .collect::<Vec<_>>()
        .join(" and ")
}

/// The outline as indented text; `…` marks what is still missing.
pub fn outline_text(nodes: &[Node]) -> String {
    let mut s = String::new();
    write_nodes(nodes, 0, &mut s);
    if s.is_empty() {
        s.push_str("(empty)\n");
    }
    s
}

fn write_nodes(nodes: &[Node], depth: usize, s: &mut String) {
    let pad = "  ".repeat(depth);
    for n in nodes {
        match n {
            Node::Move { pick, place, .. } => {
                let place = place
                    .as_ref()
                    .map(deixis_text)
                    .unwrap_or_else(|| "…".into());
                s.push_str(&format!("{pad}move {} -> {place}\n", deixis_text(pick)));
            }
            Node::Loop {
                form,
                group,
                conds,
                body,
                ended,
                count,
                complete,
                ..
            } => {
                let head = match form {
                    LoopForm::Open => "loop …".to_string(),
                    LoopForm::ForEach => format!(
                        "for each in group {}",
                        group.as_ref().map(deixis_text).unwrap_or_default()
                    ),
                    LoopForm::While => format!("while {}", conds_text(conds)),
                    LoopForm::Repeat => match count {
                        Some(c) => {
                            let n = 10 * c.tens + u32::from(c.digit.unwrap_or(0));
                            format!("repeat {n}{} times", if c.closed { "" } else { "…" })
                        }
                        None => "repeat … times".to_string(),
                    },
                };
                s.push_str(&format!("{pad}{head}\n"));
                write_nodes(body, depth + 1, s);
                if !ended || (!complete && body.is_empty()) {
                    s.push_str(&format!("{pad}  …\n"));
                }
            }
            Node::Branch {
                conds,
                body,
                complete,
                ..
            } => {
                let head = if conds.is_empty() {
                    "if (else)".to_string()
                } else {
                    format!("if {}", conds_text(conds))
                };
                s.push_str(&format!("{pad}{head}\n"));
                write_nodes(body, depth + 1, s);
                if !complete {
                    s.push_str(&format!("{pad}  …\n"));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(x: Terminal) -> Token {
        Token::new(x, Span::default())
    }

    fn expect_after(ts: &[Terminal]) -> Expect {
        let mut teacher = Teacher::new(None);
        let mut last = None;
        for x in ts {
            for e in teacher.push(t(*x), None) {
                if let Event::Expect(x) = e {
                    last = Some(x);
                }
            }
        }
        last.unwrap_or_else(|| teacher.expect(&[]))
    }

    use Terminal as T;

    #[test]
    fn phrases_follow_the_grammar_position() {
        assert_eq!(
            expect_after(&[T::Point]).text,
            "the place to put it (POINT)"
        );
        assert_eq!(
            expect_after(&[T::Loop]).text,
            "the group to repeat for (PALM over it), a condition (YES, NO, PINCH), or the first statement of the loop body (POINT, LOOP, BRANCH)"
        );
        assert_eq!(
            expect_after(&[T::Branch, T::Yes]).text,
            "another condition (YES, NO, PINCH), or the first statement of the branch body (POINT, LOOP, BRANCH)"
        );
        assert_eq!(
            expect_after(&[T::Loop, T::Palm, T::Point, T::Point]).text,
            "END (closes the loop), or another statement (POINT, LOOP, BRANCH)"
        );
        assert_eq!(
            expect_after(&[T::Loop, T::Point, T::Point, T::End]).text,
            "the count: TEN, or a digit (POINT = 1, TWO, THREE, FOUR, PALM = 5)"
        );
        assert_eq!(
            expect_after(&[T::Loop, T::Point, T::Point, T::End, T::Ten]).text,
            "the count: TEN, a digit, or YES"
        );
        assert_eq!(
            expect_after(&[T::Loop, T::Point, T::Point, T::End, T::Three]).text,
            "YES to close the count"
        );
        let e = expect_after(&[T::Point, T::Point]);
        assert!(e.complete);
        assert_eq!(
            e.text,
            "another statement (POINT, LOOP, BRANCH), or stop here (the program is complete)"
        );
        assert_eq!(
            expect_after(&[]).text,
            "a statement (POINT, LOOP, BRANCH), or stop here (the program is complete)"
        );
    }

    #[test]
    fn outline_marks_open_parts() {
        let ts: Vec<Token> = [T::Loop, T::Palm, T::Point].iter().map(|x| t(*x)).collect();
        let (o, cx) = outline(&ts);
        assert_eq!(cx.complete_prefix, 0);
        match &o[..] {
            [Node::Loop {
                form: LoopForm::ForEach,
                body,
                complete: false,
                ..
            }] => {
                assert!(matches!(
                    &body[..],
                    [Node::Move {
                        place: None,
                        complete: false,
                        ..
                    }]
                ))
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(
            outline_text(&o),
            "for each in group <bare>\n  move <bare> -> …\n  …\n"
        );
    }
}
