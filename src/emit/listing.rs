//! The listing: readable pseudo-code of the resolved program, for the person at the robot.
//!
//! Takes: an [`ir::Program`].
//! Gives: numbered lines in plain words with the resolved object ids and
//! positions (metres, millimetre precision) and where each came from in the
//! input, so that someone can confirm the robot will do what they gestured.
//! Must never: show anything that is not in the IR.

use super::m;
use crate::ir::{self, Cond, Node, Pick, Subject, Via};
use std::fmt::Write as _;

fn p2(p: [f64; 2]) -> String {
    format!("({}, {})", m(p[0]), m(p[1]))
}

fn via(v: Via) -> &'static str {
    match v {
        Via::Ray => "pointed at",
        Via::NearMiss => "near miss",
        Via::Object => "named",
        Via::Table => "table point",
    }
}

fn subject(s: &Subject) -> String {
    match s {
        Subject::At { position, object } if object.is_empty() => {
            format!("the object at {} (now nothing)", p2(*position))
        }
        Subject::At { position, object } => {
            format!("the object at {} (now {object})", p2(*position))
        }
        Subject::Element { var } => var.clone(),
    }
}

fn cond(c: &Cond) -> String {
    match c {
        Cond::Present { .. } => "is there".into(),
        Cond::Absent { .. } => "is not there".into(),
        Cond::WidthWithin {
            pinch, min, max, ..
        } => format!("is {}-{} m wide (pinch {pinch})", m(*min), m(*max)),
    }
}

fn conds(cs: &[Cond], s: Option<&Subject>) -> String {
    let s = s.map(subject).unwrap_or_else(|| "it".into());
    format!(
        "{s} {}",
        cs.iter().map(cond).collect::<Vec<_>>().join(" and ")
    )
}

struct L {
    lines: Vec<(String, String)>,
    table_z: f64,
}

impl L {
    fn push(&mut self, depth: usize, text: String, span: &ir::IrSpan) {
        self.lines
            .push((format!("{}{}", "    ".repeat(depth), text), span.describe()));
    }

    fn block(&mut self, nodes: &[Node], depth: usize) {
        for n in nodes {
            self.node(n, depth);
        }
    }

    fn node(&mut self, n: &Node, depth: usize) {
        match n {
            Node::Move { pick, place, span } => {
                let what = match pick {
                    Pick::At {
                        position,
                        object,
                        pointed: Some(p),
                        via: v,
                        ..
                    } => {
                        format!(
                            "pick {object}, the top of the pile at {p}, at {} ({})",
                            p2(*position),
                            via(*v)
                        )
                    }
                    Pick::At {
                        position,
                        object,
                        via: v,
                        ..
                    } => format!("pick {object} at {} ({})", p2(*position), via(*v)),
                    Pick::Element { var, .. } => format!("pick {var}"),
                };
                let to = match &place.on {
                    Some(o) if place.via == Via::NearMiss => format!("place it on top of {o} (near miss), wherever it is then (in the scene at {})", p2(place.position)),
                    Some(o) => format!("place it on top of {o}, wherever it is then (in the scene at {})", p2(place.position)),
                    None if place.surface_z > self.table_z + 1e-9 => {
                        format!("place it at {} (on what is there, top z = {})", p2(place.position), m(place.surface_z))
                    }
                    None => format!("place it on the table at {}", p2(place.position)),
                };
                self.push(depth, format!("{what}, {to}"), span);
            }
            Node::Repeat { count, body, span } => {
                self.push(depth, format!("repeat {count} times:"), span);
                self.block(body, depth + 1);
            }
            Node::While {
                conds: cs,
                subject: s,
                body,
                span,
            } => {
                self.push(depth, format!("while {}:", conds(cs, Some(s))), span);
                self.block(body, depth + 1);
            }
            Node::ForEach {
                var,
                group,
                body,
                span,
            } => {
                let members: Vec<String> = group
                    .members
                    .iter()
                    .map(|mm| format!("{} {}", mm.id, p2(mm.position)))
                    .collect();
                self.push(
                    depth,
                    format!(
                        "for each {var} of the group under the palm at {} ({} objects: {}):",
                        p2(group.palm),
                        group.members.len(),
                        members.join(", ")
                    ),
                    span,
                );
                self.block(body, depth + 1);
            }
            Node::If { arms, .. } => {
                for (i, a) in arms.iter().enumerate() {
                    let head = match (i, a.conds.is_empty()) {
                        (0, true) => "always:".to_string(),
                        (_, true) => "otherwise:".to_string(),
                        (0, false) => format!("if {}:", conds(&a.conds, a.subject.as_ref())),
                        (_, false) => format!("else if {}:", conds(&a.conds, a.subject.as_ref())),
                    };
                    self.push(depth, head, &a.span);
                    self.block(&a.body, depth + 1);
                }
            }
        }
    }
}

/// The listing of a program.
pub fn emit(program: &ir::Program) -> String {
    let s = &program.scene;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# gesturec listing: check what the robot will do before it runs"
    );
    let _ = writeln!(
        out,
        "# scene: {} objects, table at z = {}, robot base ({}, {}, {}) reaching {} m",
        s.objects.len(),
        m(s.table_z),
        m(s.robot.base[0]),
        m(s.robot.base[1]),
        m(s.robot.base[2]),
        s.robot.reach
    );
    let mut l = L {
        lines: vec![],
        table_z: s.table_z,
    };
    l.block(&program.program, 0);
    if l.lines.is_empty() {
        let _ = writeln!(out, "(the program does nothing)");
    }
    let width = l
        .lines
        .iter()
        .map(|(t, _)| t.chars().count())
        .max()
        .unwrap_or(0);
    for (i, (text, at)) in l.lines.iter().enumerate() {
        let pad = width - text.chars().count();
        let _ = writeln!(out, "{:>3}  {text}{}   # {at}", i + 1, " ".repeat(pad));
    }
    out
}
