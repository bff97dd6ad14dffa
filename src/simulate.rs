//! The simulator: runs a robot-program IR on a scene and gives the final scene.
//!
//! Takes: an [`ir::Program`] (compiled, or read back from JSON), the start
//! [`Scene`] and [`SimOptions`] (the while-loop guard).
//! Gives: a [`SimOutcome`] with the final scene (the same `gesturec-scene`
//! format; moved objects keep their orientation) and a step-by-step trace, or
//! a runtime error E05xx naming the step and carrying the span of its gestures.
//! Must never: resolve deixis again (the IR is the contract, as for a real
//! robot), loop forever, or panic on an inconsistent IR.
//!
//! Semantics (as `docs/ir.md` states them for integrators):
//! - a pick `at` takes the topmost object whose footprint contains the
//!   position (error E0501 when there is none); a pick of an `element` takes
//!   the current element of its for-each wherever it is;
//! - an object with something resting on it cannot be picked (E0503);
//! - a place lowers the object, orientation kept, centred above the position
//!   (or above the target object `on`, where that stands now), until it rests
//!   on the table or on the highest object under its footprint (E0508 when
//!   the target object is the held one);
//! - conditions: see [`crate::ir::Cond`] and [`crate::ir::Subject`]; an
//!   element is "there" while its footprint still contains the position it
//!   had when its iteration began;
//! - a while loop whose conditions still hold after `max_iterations`
//!   iterations is stopped with E0502.

use crate::diagnostics::{Diagnostic, Diagnostics};
use crate::ir::{self, IrSpan, Node};
use crate::world::scene::Scene;
use crate::world::state::{MoveError, Take, Target, Test, Who, World};
use serde::Serialize;
use std::collections::HashMap;

/// Options of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOptions {
    /// The most iterations a while loop may run (default 100).
    pub max_iterations: u64,
    /// The most moves a whole run may make (default 100 000).
    pub max_moves: u64,
    /// The most nodes a whole run may execute, moves or not (default 10 000 000):
    /// a hand-written IR can repeat a branch that never holds 10^18 times.
    pub max_nodes: u64,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            max_iterations: 100,
            max_moves: 100_000,
            max_nodes: 10_000_000,
        }
    }
}

/// One executed move.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TraceEvent {
    /// 1-based number of the move in the run.
    pub step: u64,
    pub object: String,
    pub from: [f64; 3],
    pub to: [f64; 3],
    /// The object it was set down on (None: the table).
    pub on: Option<String>,
    pub span: IrSpan,
}

impl TraceEvent {
    /// `step 3 (line 4, column 5): cube_a (0.400, 0.100, 0.020) -> (0.300, -0.350, 0.120) on box`.
    pub fn describe(&self) -> String {
        let p = |v: [f64; 3]| format!("({:.3}, {:.3}, {:.3})", v[0], v[1], v[2]);
        format!(
            "step {} ({}): {} {} -> {} on {}",
            self.step,
            self.span.describe(),
            self.object,
            p(self.from),
            p(self.to),
            self.on.as_deref().unwrap_or("the table")
        )
    }
}

/// The result of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOutcome {
    pub final_scene: Scene,
    pub trace: Vec<TraceEvent>,
}

/// Runs the program on the scene.
///
/// ```
/// use gesturec::{world::scene::Scene, simulate};
/// let scene = Scene::from_json(r#"{"format":"gesturec-scene","version":1,"robot":{"base":[0,0,0],"reach":0.85},
///   "objects":[{"id":"a","center":[0.4,0.1,0.02],"size":[0.04,0.04,0.04]}]}"#)?;
/// // while something is at a's place, move it: one iteration, then a is gone
/// let program = gesturec::parse_script("loop yes point @a point (0.5, -0.2) end")?;
/// let (ir, _) = gesturec::compile(&program, &scene)?;
/// let out = simulate::run(&ir, &scene, &simulate::SimOptions::default())?;
/// assert_eq!(out.trace.len(), 1);
/// assert_eq!(out.final_scene.objects[0].center, [0.5, -0.2, 0.02]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn run(
    program: &ir::Program,
    scene: &Scene,
    opts: &SimOptions,
) -> Result<SimOutcome, Diagnostics> {
    let mut m = Machine {
        world: World::new(scene),
        opts,
        trace: Vec::new(),
        vars: HashMap::new(),
        nodes: 0,
    };
    m.block(&program.program).map_err(Diagnostics::one)?;
    Ok(SimOutcome {
        final_scene: m.world.to_scene(scene),
        trace: m.trace,
    })
}

/// The IR's conditions as the world's tests.
pub fn tests(conds: &[ir::Cond]) -> Vec<Test> {
    conds
        .iter()
        .map(|c| match c {
            ir::Cond::Present { .. } => Test::Present,
            ir::Cond::Absent { .. } => Test::Absent,
            ir::Cond::WidthWithin { min, max, .. } => Test::WidthWithin {
                min: *min,
                max: *max,
            },
        })
        .collect()
}

struct Machine<'a> {
    world: World,
    opts: &'a SimOptions,
    trace: Vec<TraceEvent>,
    /// for-each variable -> (object index, where it stood when its iteration began)
    vars: HashMap<String, (usize, [f64; 2])>,
    /// Nodes executed so far.
    nodes: u64,
}

impl Machine<'_> {
    fn step_no(&self) -> u64 {
        self.trace.len() as u64 + 1
    }

    fn block(&mut self, nodes: &[Node]) -> Result<(), Diagnostic> {
        for n in nodes {
            self.node(n)?;
        }
        Ok(())
    }

    fn var(&self, var: &str, span: &IrSpan) -> Result<(usize, [f64; 2]), Diagnostic> {
        self.vars.get(var).copied().ok_or_else(|| {
            Diagnostic::error(
                "E0505",
                format!("the program uses the for-each element `{var}` outside its loop"),
                span.span,
                "unbound element",
            )
            .with_help("the IR is inconsistent; recompile it with gesturec")
        })
    }

    /// Counts one executed node or loop iteration (an empty body's too) against
    /// the run's guard, so no IR runs unbounded.
    fn tick(&mut self, n: &Node) -> Result<(), Diagnostic> {
        self.nodes += 1;
        if self.nodes > self.opts.max_nodes {
            return Err(Diagnostic::error(
                "E0507",
                format!("the run exceeds {} executed steps", self.opts.max_nodes),
                n.span().span,
                "stopped here",
            )
            .with_help("the program is too long to simulate; check its repeat counts"));
        }
        Ok(())
    }

    fn node(&mut self, n: &Node) -> Result<(), Diagnostic> {
        self.tick(n)?;
        match n {
            Node::Move { pick, place, span } => self.mv(pick, place, span),
            Node::Repeat { count, body, .. } => {
                for _ in 0..*count {
                    self.tick(n)?;
                    self.block(body)?;
                }
                Ok(())
            }
            Node::While {
                conds,
                subject,
                body,
                span,
            } => {
                let mut iterations = 0u64;
                while self.holds(conds, Some(subject), span)? {
                    if iterations >= self.opts.max_iterations {
                        return Err(Diagnostic::error(
                            "E0502",
                            format!("this while loop still runs after {iterations} iterations (step {})", self.step_no()),
                            span.span,
                            "stopped by the iteration guard",
                        )
                        .with_help("its condition never became false; check that the body moves the subject (the guard is --max-iterations)"));
                    }
                    iterations += 1;
                    self.tick(n)?;
                    self.block(body)?;
                }
                Ok(())
            }
            Node::ForEach {
                var,
                group,
                body,
                span,
            } => {
                for member in &group.members {
                    let Some(i) = self.world.index_of(&member.id) else {
                        return Err(Diagnostic::error(
                            "E0505",
                            format!("the group's member `{}` is not in the scene", member.id),
                            group.span.span,
                            "unknown object",
                        )
                        .with_label(span.span, "in this for-each")
                        .with_help("simulate on the scene the program was compiled against"));
                    };
                    self.tick(n)?;
                    let previous = self.vars.insert(var.clone(), (i, self.world.spot(i)));
                    let r = self.block(body);
                    match previous {
                        Some(p) => self.vars.insert(var.clone(), p),
                        None => self.vars.remove(var),
                    };
                    r?;
                }
                Ok(())
            }
            Node::If { arms, span } => {
                for a in arms {
                    if self.holds(&a.conds, a.subject.as_ref(), span)? {
                        return self.block(&a.body);
                    }
                }
                Ok(())
            }
        }
    }

    fn holds(
        &self,
        conds: &[ir::Cond],
        subject: Option<&ir::Subject>,
        span: &IrSpan,
    ) -> Result<bool, Diagnostic> {
        if conds.is_empty() {
            return Ok(true);
        }
        let Some(s) = subject else {
            return Err(Diagnostic::error(
                "E0505",
                "these conditions have no subject",
                span.span,
                "no subject",
            )
            .with_help("the IR is inconsistent; recompile it"));
        };
        let who = match s {
            ir::Subject::At { position, .. } => Who::At(*position),
            ir::Subject::Element { var } => {
                let (object, home) = self.var(var, span)?;
                Who::Element { object, home }
            }
        };
        Ok(self.world.holds(&tests(conds), who))
    }

    fn mv(&mut self, pick: &ir::Pick, place: &ir::Place, span: &IrSpan) -> Result<(), Diagnostic> {
        let step = self.step_no();
        if step > self.opts.max_moves {
            return Err(Diagnostic::error(
                "E0507",
                format!("the run exceeds {} moves", self.opts.max_moves),
                span.span,
                "stopped here",
            )
            .with_help("the program is too long to simulate; check its repeat counts"));
        }
        let take = match pick {
            ir::Pick::At { position, .. } => Take::At(*position),
            ir::Pick::Element { var, span: ps } => Take::Object(self.var(var, ps)?.0),
        };
        // A target object is followed to where it stands now.
        let target = match &place.on {
            None => Target::At(place.position),
            Some(id) => match self.world.index_of(id) {
                Some(j) => Target::On(j),
                None => {
                    return Err(Diagnostic::error(
                        "E0505",
                        format!("step {step}: the target object `{id}` is not in the scene"),
                        place.span.span,
                        "unknown object",
                    )
                    .with_help("simulate on the scene the program was compiled against"));
                }
            },
        };
        let moved = self.world.apply(take, target).map_err(|e| {
            let objs = self.world.objects();
            let reach = self.world.reach();
            match e {
                MoveError::NothingAt(position) => {
                    let (object, ps) = match pick {
                        ir::Pick::At { object, span, .. } => (object.as_str(), span),
                        ir::Pick::Element { span, .. } => ("?", span),
                    };
                    Diagnostic::error(
                        "E0501",
                        format!("step {step}: there is nothing left at ({:.3}, {:.3}) to pick (`{object}` stood there when the program was compiled)", position[0], position[1]),
                        ps.span,
                        "nothing to pick here",
                    )
                    .with_label(span.span, "in this move")
                    .with_help("an earlier step took it away; wrap the move in a branch or while loop with thumb-up (\"while it is there\")")
                }
                MoveError::Covered { object, by } => Diagnostic::error(
                    "E0503",
                    format!("step {step}: `{}` cannot be picked, `{}` lies on it", objs[object].id, objs[by].id),
                    pick.span().span,
                    "covered object",
                )
                .with_help(format!("move `{}` away first", objs[by].id)),
                MoveError::PickOutOfReach { object, distance } => {
                    Diagnostic::error("E0504", format!("step {step}: `{}` is out of the robot's reach ({distance:.3} m > {reach} m)", objs[object].id), pick.span().span, "out of reach")
                        .with_help("move the object closer to the robot")
                }
                MoveError::OnItself { object } => Diagnostic::error("E0508", format!("step {step}: `{}` cannot be placed on itself", objs[object].id), place.span.span, "the target is the held object")
                    .with_label(span.span, "in this move")
                    .with_help("a pick takes the topmost object at its place, here the target itself (or, inside a for-each, the current element); point the target at another object or at a free table point"),
                MoveError::PlaceOutOfReach { distance, .. } => {
                    Diagnostic::error("E0504", format!("step {step}: the target is out of the robot's reach ({distance:.3} m > {reach} m)"), place.span.span, "out of reach")
                        .with_help("a stack can grow out of reach; place somewhere lower or closer")
                }
            }
        })?;
        let objs = self.world.objects();
        let (id, from, to, on) = (
            objs[moved.object].id.clone(),
            moved.from,
            moved.to,
            moved.on.map(|j| objs[j].id.clone()),
        );
        self.trace.push(TraceEvent {
            step,
            object: id,
            from,
            to,
            on,
            span: *span,
        });
        Ok(())
    }
}
