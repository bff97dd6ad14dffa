//! Checks: reach, pinch widths, conditions that can never hold, while loops that cannot stop.
//!
//! Takes: resolved picks, places and conditions (and the compiled loop bodies).
//! Gives: IR conditions, and errors or warnings with the span of the gestures
//! they are about: E0406 (out of reach), E0410 (a pinch measured without a
//! width), E0411 (an implausible width), W0402 (a while loop whose body cannot
//! change its condition), W0404 (conditions that can never all hold).
//! Must never: resolve deixis (that is `pointing`) or reject a program for a warning.

use super::Options;
use crate::diagnostics::Diagnostic;
use crate::ir::{self, Node};
use crate::language::ast::{Cond, CondKind};
use crate::language::token::Span;
use crate::world::geometry::{self, dist2, dist3};
use crate::world::scene::Scene;

/// The IR form of the conditions, or None if one is invalid (errors pushed).
pub fn conds(cs: &[Cond], opts: &Options, errors: &mut Vec<Diagnostic>) -> Option<Vec<ir::Cond>> {
    let mut out = Vec::new();
    let mut ok = true;
    for c in cs {
        let span = c.span.into();
        match c.kind {
            CondKind::Present => out.push(ir::Cond::Present { span }),
            CondKind::Absent => out.push(ir::Cond::Absent { span }),
            CondKind::Width { metres } if metres.is_nan() => {
                ok = false;
                errors.push(
                    Diagnostic::error("E0410", "this pinch carries no width", c.span, "pinch without a measured width")
                        .with_help("the pinch's width (thumb tip to index tip) could not be measured; repeat the pinch in view of the camera, or write `pinch W` in metres"),
                );
            }
            CondKind::Width { metres } => {
                let (lo, hi) = opts.pinch_range;
                if !(lo..=hi).contains(&metres) {
                    ok = false;
                    errors.push(
                        Diagnostic::error("E0411", format!("a pinch of {metres} m is not a plausible object width"), c.span, "implausible width")
                            .with_help(format!("pinch widths are between {lo} and {hi} m (the gripper's range); give the width in metres, e.g. `pinch 0.04`")),
                    );
                } else {
                    let t = opts.width_tolerance;
                    out.push(ir::Cond::WidthWithin {
                        pinch: metres,
                        min: (metres - t).max(0.0),
                        max: metres + t,
                        span,
                    });
                }
            }
        }
    }
    ok.then_some(out)
}

/// W0404 when the conditions can never all hold at once.
pub fn contradictions(cs: &[ir::Cond], opener: Span, what: &str, warnings: &mut Vec<Diagnostic>) {
    let present = cs.iter().find(|c| matches!(c, ir::Cond::Present { .. }));
    let absent = cs.iter().find(|c| matches!(c, ir::Cond::Absent { .. }));
    let widths: Vec<(f64, f64, Span)> = cs
        .iter()
        .filter_map(|c| match c {
            ir::Cond::WidthWithin { min, max, span, .. } => Some((*min, *max, span.span)),
            _ => None,
        })
        .collect();
    let mut why: Option<(String, Span, Span)> = None;
    if let (Some(p), Some(a)) = (present, absent) {
        why = Some((
            "the subject cannot be there and not there at once".into(),
            p.span().span,
            a.span().span,
        ));
    } else if let (Some(a), Some(w)) = (absent, widths.first()) {
        why = Some((
            "a subject that is not there has no width".into(),
            a.span().span,
            w.2,
        ));
    } else {
        let lo = widths.iter().map(|w| w.0).fold(f64::NEG_INFINITY, f64::max);
        let hi = widths.iter().map(|w| w.1).fold(f64::INFINITY, f64::min);
        if widths.len() > 1 && lo > hi {
            why = Some((
                "the pinch widths' intervals do not overlap".into(),
                widths[0].2,
                widths[widths.len() - 1].2,
            ));
        }
    }
    if let Some((reason, a, b)) = why {
        warnings.push(
            Diagnostic::warning("W0404", format!("{what}: its conditions can never all hold ({reason})"), a, "this condition")
                .with_label(b, "contradicts this one")
                .with_label(opener, "opened here")
                .with_help("conditions in one loop or branch are joined by `and`; for `or`, use successive branches"),
        );
    }
}

/// W0402 when nothing in the body can change the while loop's condition.
pub fn while_can_change(
    cs: &[ir::Cond],
    subject: &ir::Subject,
    body: &[Node],
    opener: Span,
    warnings: &mut Vec<Diagnostic>,
) {
    let mut can_change = false;
    match subject {
        ir::Subject::Element { var } => {
            // Only presence can change (an element's width never does), and
            // only by moving the element itself.
            let presence = cs
                .iter()
                .any(|c| !matches!(c, ir::Cond::WidthWithin { .. }));
            if presence {
                ir::walk(body, &mut |n| {
                    if let Node::Move {
                        pick: ir::Pick::Element { var: v, .. },
                        ..
                    } = n
                    {
                        can_change |= v == var;
                    }
                });
            }
        }
        ir::Subject::At { position, object } => {
            // The subject changes when a move takes from its place and puts
            // elsewhere, or puts something onto it from elsewhere.
            const SAME: f64 = 0.02;
            ir::walk(body, &mut |n| {
                if let Node::Move { pick, place, .. } = n {
                    let places_here = dist2(place.position, *position) < SAME;
                    let picks_here = match pick {
                        ir::Pick::At {
                            position: p,
                            object: o,
                            ..
                        } => dist2(*p, *position) < SAME || o == object,
                        ir::Pick::Element { .. } => true,
                    };
                    can_change |= picks_here != places_here;
                }
            });
        }
    }
    if !can_change {
        warnings.push(
            Diagnostic::warning("W0402", "this while loop's body cannot change its condition: once it runs, it never stops", opener, "while loop")
                .with_help("the body should move the subject away (for thumb-up) or onto its place (for thumb-down); a pinch width never changes. The simulator stops such a loop at its iteration guard"),
        );
    }
}

/// E0406 when the object to pick is out of the robot's reach.
pub fn reach_pick(scene: &Scene, i: usize, span: Span, errors: &mut Vec<Diagnostic>) {
    let o = &scene.objects[i];
    let p = [o.center[0], o.center[1], geometry::top(o)];
    let d = dist3(scene.robot.base, p);
    if d > scene.robot.reach {
        errors.push(
            Diagnostic::error(
                "E0406",
                format!(
                    "`{}` is out of reach: {d:.3} m from the robot's base, which reaches {} m",
                    o.id, scene.robot.reach
                ),
                span,
                "out of reach",
            )
            .with_help("move the object closer to the robot, or pick another"),
        );
    }
}

/// E0406 when the target is out of the robot's reach.
pub fn reach_place(
    scene: &Scene,
    pos: [f64; 2],
    surface_z: f64,
    span: Span,
    errors: &mut Vec<Diagnostic>,
) {
    let d = dist3(scene.robot.base, [pos[0], pos[1], surface_z]);
    if d > scene.robot.reach {
        errors.push(
            Diagnostic::error(
                "E0406",
                format!("the target ({:.3}, {:.3}) is out of reach: {d:.3} m from the robot's base, which reaches {} m", pos[0], pos[1], scene.robot.reach),
                span,
                "out of reach",
            )
            .with_help("point at a place closer to the robot"),
        );
    }
}
