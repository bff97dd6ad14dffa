//! The state walk: the resolved program run over the world as it leaves it.
//!
//! Takes: the IR built by the resolution pass (every deixis resolved against
//! the taught scene) and the taught scene as a [`World`].
//! Gives: for every `move`, the object actually taken at its first run (the IR's
//! `object`, `pointed` and `surface_z` are set from it), W0403 when that is not
//! the object pointed at, and the pick and place checks at every step of every
//! path it follows: E0404 (nothing there), E0415 (covered), E0406 (out of
//! reach), E0414 (placed on itself) when a check fails on every path — the
//! program must fail at run time — and W0406 when it fails on some (it may).
//! W0408 when the walk had to stop (too many steps).
//! Must never: decide a move differently from the simulator (both call
//! [`World::apply`] and [`World::holds`]), or report an error for a failure
//! some followed path avoids.
//!
//! Paths (documented in `docs/semantics.md`): the walk starts with one path,
//! the taught scene ("concrete": the run the simulator makes on it). A move
//! updates every path's world. An if / else-if chain sends each path into every
//! arm whose own conditions hold on its world (conditions tested at compile time
//! are facts about the taught scene; an earlier arm holding now need not hold
//! when the robot runs), and, when the chain has no `else`, past the chain as
//! well; equal worlds are merged. A while loop runs the body on the paths where
//! its conditions hold, until none does or the iteration guard; a repeat loop
//! runs its body `count` times, stopping early when an iteration changes
//! nothing (a fixpoint); a for-each runs its body once per member. At most
//! [`MAX_PATHS`] paths are followed (the concrete one is always kept) and
//! [`MAX_STEPS`] moves in all.

use crate::diagnostics::{Diagnostic, Severity};
use crate::ir::{self, Node};
use crate::language::token::Span;
use crate::simulate::tests;
use crate::world::geometry;
use crate::world::state::{MoveError, Take, Target, Who, World};
use std::collections::HashMap;

/// The most paths followed at once.
pub const MAX_PATHS: usize = 16;
/// The most moves (summed over the paths) the walk runs.
pub const MAX_STEPS: u64 = 400_000;

/// A key for a span (diagnostics deferred by the resolution pass).
pub fn span_key(s: &Span) -> (u8, u64, u64) {
    match *s {
        Span::Script { start, end } => (0, start as u64, end as u64),
        Span::Session {
            frame_start,
            frame_end,
            ..
        } => (1, frame_start, frame_end),
    }
}

#[derive(Clone)]
struct Path {
    world: World,
    /// for-each variable, element index, where it stood when its iteration began
    vars: Vec<(String, usize, [f64; 2])>,
    /// The run the simulator makes on the taught scene.
    concrete: bool,
    /// A move on this path failed (it goes on without that move, to report what follows).
    failed: bool,
}

impl Path {
    fn same(&self, o: &Path) -> bool {
        self.failed == o.failed
            && self.vars.len() == o.vars.len()
            && self
                .vars
                .iter()
                .zip(&o.vars)
                .all(|(a, b)| a.1 == b.1 && a.2 == b.2 && a.0 == b.0)
            && self.world == o.world
    }

    fn who(&self, s: &ir::Subject) -> Option<Who> {
        match s {
            ir::Subject::At { position, .. } => Some(Who::At(*position)),
            ir::Subject::Element { var } => {
                self.vars
                    .iter()
                    .rev()
                    .find(|v| &v.0 == var)
                    .map(|v| Who::Element {
                        object: v.1,
                        home: v.2,
                    })
            }
        }
    }
}

/// One failing check of one move (over all the paths it failed on).
struct Failure {
    diagnostic: Diagnostic,
    paths: u64,
    concrete: bool,
}

/// What the walk found.
pub struct Outcome {
    pub errors: Vec<Diagnostic>,
    pub warnings: Vec<Diagnostic>,
}

pub struct Walk<'a> {
    taught: &'a World,
    /// Diagnostics of picks that found nothing in the taught scene, by pick span.
    deferred: &'a HashMap<(u8, u64, u64), Diagnostic>,
    max_iterations: u64,
    paths: Vec<Path>,
    failures: Vec<Failure>,
    /// (move address, failure kind) -> index into failures
    failure_at: HashMap<(usize, u8), usize>,
    /// moves already run once (their object is named)
    named: std::collections::HashSet<usize>,
    /// moves some path reached
    reached: std::collections::HashSet<usize>,
    warnings: Vec<Diagnostic>,
    steps: u64,
    truncated: bool,
    exhausted: bool,
    /// A path stopped at a while loop's iteration guard (not a pick or place failure).
    guarded: bool,
}

impl<'a> Walk<'a> {
    pub fn new(
        taught: &'a World,
        deferred: &'a HashMap<(u8, u64, u64), Diagnostic>,
        max_iterations: u64,
    ) -> Walk<'a> {
        let start = Path {
            world: taught.clone(),
            vars: vec![],
            concrete: true,
            failed: false,
        };
        Walk {
            taught,
            deferred,
            max_iterations,
            paths: vec![start],
            failures: vec![],
            failure_at: HashMap::new(),
            named: Default::default(),
            reached: Default::default(),
            warnings: vec![],
            steps: 0,
            truncated: false,
            exhausted: false,
            guarded: false,
        }
    }

    /// Walks the whole program, then says which failures are errors.
    pub fn run(mut self, program: &mut [Node]) -> Outcome {
        self.block(program);
        let mut errors = vec![];
        let mut warnings = std::mem::take(&mut self.warnings);
        // Picks that no followed path runs, with nothing at their place in the
        // taught scene: they fail unless the world the robot meets differs.
        let mut unseen = vec![];
        never_run(program, &self.reached, self.deferred, &mut unseen);
        unnamed(program, &self.named, self.taught);
        for mut d in unseen {
            d.message = format!(
                "this step may fail at run time (no path the checker follows runs it): {}",
                d.message
            );
            d.code = "W0406";
            d.severity = Severity::Warning;
            warnings.push(d);
        }
        let all_fail = !self.truncated
            && !self.exhausted
            && !self.guarded
            && self.paths.iter().all(|p| p.failed);
        let total = self.paths.len() as u64;
        for f in self.failures {
            if all_fail {
                errors.push(f.diagnostic);
            } else {
                let mut d = f.diagnostic;
                let on_taught = if f.concrete {
                    "; on the taught scene it does"
                } else {
                    ""
                };
                d.message = format!("this step may fail at run time ({} of the paths the checker follows{on_taught}): {}", plural(f.paths, total), d.message);
                d.code = "W0406";
                d.severity = Severity::Warning;
                warnings.push(d);
            }
        }
        Outcome { errors, warnings }
    }

    fn block(&mut self, nodes: &mut [Node]) {
        for n in nodes {
            if self.paths.is_empty() {
                return;
            }
            self.node(n);
        }
    }

    fn node(&mut self, n: &mut Node) {
        let key = n as *const Node as usize;
        match n {
            Node::Move { pick, place, span } => self.mv(key, pick, place, *span),
            Node::Repeat { count, body, .. } => {
                for _ in 0..*count {
                    let before: Vec<(u64, bool)> = self
                        .paths
                        .iter()
                        .map(|p| (p.world.fingerprint(), p.failed))
                        .collect();
                    self.block(body);
                    self.merge();
                    let after: Vec<(u64, bool)> = self
                        .paths
                        .iter()
                        .map(|p| (p.world.fingerprint(), p.failed))
                        .collect();
                    if before == after || self.paths.is_empty() {
                        break; // a fixpoint: the remaining iterations change nothing
                    }
                }
            }
            Node::While {
                conds,
                subject,
                body,
                ..
            } => {
                let tests = tests(conds);
                let mut exits = vec![];
                let mut running = std::mem::take(&mut self.paths);
                let mut iterations = 0;
                loop {
                    let (hold, not): (Vec<Path>, Vec<Path>) = running
                        .into_iter()
                        .partition(|p| p.who(subject).is_some_and(|w| p.world.holds(&tests, w)));
                    exits.extend(not);
                    if hold.is_empty() || self.exhausted {
                        break;
                    }
                    if iterations >= self.max_iterations {
                        // These paths stop at the guard (E0502 in the simulator).
                        self.guarded |= hold.iter().any(|p| !p.failed);
                        break;
                    }
                    iterations += 1;
                    let before: Vec<(u64, bool)> = hold
                        .iter()
                        .map(|p| (p.world.fingerprint(), p.failed))
                        .collect();
                    self.paths = hold;
                    self.block(body);
                    self.merge();
                    running = std::mem::take(&mut self.paths);
                    let after: Vec<(u64, bool)> = running
                        .iter()
                        .map(|p| (p.world.fingerprint(), p.failed))
                        .collect();
                    if before == after {
                        // nothing changed: these paths would run to the guard (E0502)
                        self.guarded |= running.iter().any(|p| !p.failed);
                        running.clear();
                    }
                }
                self.paths = exits;
                self.merge();
            }
            Node::ForEach {
                var, group, body, ..
            } => {
                for m in &group.members {
                    let Some(i) = self.taught.index_of(&m.id) else {
                        continue;
                    };
                    for p in &mut self.paths {
                        let home = p.world.spot(i);
                        p.vars.push((var.clone(), i, home));
                    }
                    self.block(body);
                    for p in &mut self.paths {
                        p.vars.pop();
                    }
                    self.merge();
                    if self.paths.is_empty() {
                        break;
                    }
                }
            }
            Node::If { arms, .. } => {
                let incoming = std::mem::take(&mut self.paths);
                let has_else = arms.iter().any(|a| a.conds.is_empty());
                // the arm the simulator would take on each path
                let taken: Vec<Option<usize>> = incoming
                    .iter()
                    .map(|p| {
                        arms.iter().position(|a| {
                            a.conds.is_empty()
                                || a.subject
                                    .as_ref()
                                    .and_then(|s| p.who(s))
                                    .is_some_and(|w| p.world.holds(&tests(&a.conds), w))
                        })
                    })
                    .collect();
                let mut out: Vec<Path> = vec![];
                for (ai, a) in arms.iter_mut().enumerate() {
                    let t = tests(&a.conds);
                    self.paths = incoming
                        .iter()
                        .zip(&taken)
                        .filter(|(p, _)| {
                            a.conds.is_empty()
                                || a.subject
                                    .as_ref()
                                    .and_then(|s| p.who(s))
                                    .is_some_and(|w| p.world.holds(&t, w))
                        })
                        .map(|(p, tk)| Path {
                            concrete: p.concrete && *tk == Some(ai),
                            ..p.clone()
                        })
                        .collect();
                    if !self.paths.is_empty() {
                        self.block(&mut a.body);
                    }
                    out.append(&mut self.paths);
                    if a.conds.is_empty() {
                        break; // an else closes the chain
                    }
                }
                if !has_else {
                    out.extend(incoming.into_iter().zip(&taken).map(|(p, tk)| Path {
                        concrete: p.concrete && tk.is_none(),
                        ..p
                    }));
                }
                self.paths = out;
                self.merge();
            }
        }
    }

    /// Merges equal paths (keeping the concrete flag) and keeps at most MAX_PATHS.
    fn merge(&mut self) {
        let mut out: Vec<Path> = Vec::with_capacity(self.paths.len());
        for p in std::mem::take(&mut self.paths) {
            if let Some(q) = out.iter_mut().find(|q| q.same(&p)) {
                q.concrete |= p.concrete;
            } else {
                out.push(p);
            }
        }
        if out.len() > MAX_PATHS {
            self.truncated = true;
            let concrete = out.iter().position(|p| p.concrete);
            if let Some(c) = concrete.filter(|&c| c >= MAX_PATHS) {
                out.swap(MAX_PATHS - 1, c);
            }
            out.truncate(MAX_PATHS);
        }
        self.paths = out;
    }

    fn fail(&mut self, key: usize, kind: u8, concrete: bool, make: impl FnOnce() -> Diagnostic) {
        match self.failure_at.get(&(key, kind)) {
            Some(&i) => {
                self.failures[i].paths += 1;
                self.failures[i].concrete |= concrete;
            }
            None => {
                self.failure_at.insert((key, kind), self.failures.len());
                self.failures.push(Failure {
                    diagnostic: make(),
                    paths: 1,
                    concrete,
                });
            }
        }
    }

    fn mv(&mut self, key: usize, pick: &mut ir::Pick, place: &mut ir::Place, span: ir::IrSpan) {
        self.steps += self.paths.len() as u64;
        if self.steps > MAX_STEPS {
            self.exhausted = true;
            self.paths.clear();
            self.warnings.push(
                Diagnostic::warning(
                    "W0408",
                    format!("the checker stopped following the program here, after {MAX_STEPS} moves over its paths: later steps are not checked against the world as the program leaves it"),
                    span.span,
                    "checked up to here",
                )
                .with_help("the simulator (`gesturec simulate`) runs the whole program on the scene"),
            );
            return;
        }
        let mut paths = std::mem::take(&mut self.paths);
        for p in paths.iter_mut() {
            let take = match &*pick {
                ir::Pick::At { position, .. } => Take::At(*position),
                ir::Pick::Element { var, .. } => match p.vars.iter().rev().find(|v| &v.0 == var) {
                    Some(v) => Take::Object(v.1),
                    None => continue,
                },
            };
            let target = match &place.on {
                None => Target::At(place.position),
                Some(id) => match p.world.index_of(id) {
                    Some(j) => Target::On(j),
                    None => continue,
                },
            };
            if !self.named.contains(&key) && !p.failed {
                if let Ok(i) = p.world.take(take) {
                    self.named.insert(key);
                    self.name(pick, place, &p.world, i, take, target);
                }
            }
            self.reached.insert(key);
            // a failing move changes nothing: its world is the one to describe
            if let Err(e) = p.world.apply(take, target) {
                let concrete = p.concrete && !p.failed;
                p.failed = true;
                let d = self.describe(&e, pick, place, &span, &p.world);
                self.fail(key, kind(&e), concrete, || d);
            }
        }
        self.paths = paths;
    }

    /// Sets the IR's object, pointed and surface_z from the move's first run.
    fn name(
        &mut self,
        pick: &mut ir::Pick,
        place: &mut ir::Place,
        w: &World,
        taken: usize,
        take: Take,
        target: Target,
    ) {
        let objs = w.objects();
        let [x, y] = match target {
            Target::At(p) => p,
            Target::On(j) => w.spot(j),
        };
        place.surface_z = w.surface_at(x, y, Some(taken));
        let ir::Pick::At {
            object,
            pointed,
            position,
            span,
            ..
        } = pick
        else {
            return;
        };
        let _ = take;
        let designated = pointed.take();
        let now = objs[taken].id.clone();
        if let Some(d) = designated.filter(|d| *d != now) {
            let (msg, pile) = match w.index_of(&d) {
                Some(di) if geometry::footprint_contains(&objs[di], position[0], position[1]) => (
                    format!(
                        "`{now}` lies on `{d}`: the robot takes the topmost object here, `{now}`"
                    ),
                    true,
                ),
                Some(di) => {
                    let s = w.spot(di);
                    (format!("`{d}` is not here when this step runs (it is at ({:.3}, {:.3}) then): the robot takes `{now}`, the topmost object here", s[0], s[1]), false)
                }
                None => (
                    format!("the robot takes the topmost object here, `{now}`"),
                    false,
                ),
            };
            self.warnings.push(
                Diagnostic::warning("W0403", msg, span.span, format!("points at `{d}`"))
                    .with_help("a pick takes the topmost object at its place; unstack with a while loop, or point at the top object"),
            );
            // `pointed` names the pile's bottom the gesture pointed at (the listing says so).
            *pointed = pile.then_some(d);
        }
        *object = now;
    }

    fn describe(
        &self,
        e: &MoveError,
        pick: &ir::Pick,
        place: &ir::Place,
        span: &ir::IrSpan,
        w: &World,
    ) -> Diagnostic {
        let objs = w.objects();
        let reach = w.reach();
        let ps = pick.span().span;
        match *e {
            MoveError::NothingAt([x, y]) => {
                if let Some(d) = self.deferred.get(&span_key(&ps)) {
                    return d.clone();
                }
                let was = match pick {
                    ir::Pick::At { pointed, .. } => pointed.clone().or_else(|| self.taught.topmost_at(x, y, None).map(|i| self.taught.objects()[i].id.clone())),
                    ir::Pick::Element { .. } => None,
                };
                let help = match was.as_deref().and_then(|id| w.index_of(id).map(|i| (id, w.spot(i)))) {
                    Some((id, s)) => format!("`{id}` stood here in the taught scene; by this step it is at ({:.3}, {:.3}): point there to take it, or guard the move with a branch or while loop with thumb-up", s[0], s[1]),
                    None => "an earlier step took it away; guard the move with a branch or while loop with thumb-up (\"while it is there\")".into(),
                };
                Diagnostic::error("E0404", format!("there is no object at ({x}, {y}) to pick when this step runs"), ps, "nothing stands here then")
                    .with_label(span.span, "in this move")
                    .with_help(help)
            }
            MoveError::Covered { object, by } => Diagnostic::error(
                "E0415",
                format!("`{}` cannot be picked when this step runs: `{}` lies on it", objs[object].id, objs[by].id),
                ps,
                "covered object",
            )
            .with_help(format!("move `{}` away first", objs[by].id)),
            MoveError::PickOutOfReach { object, distance } => Diagnostic::error(
                "E0406",
                format!("`{}` is out of reach: {distance:.3} m from the robot's base, which reaches {reach} m", objs[object].id),
                ps,
                "out of reach",
            )
            .with_help("move the object closer to the robot, or pick another"),
            MoveError::OnItself { object } => Diagnostic::error("E0414", format!("`{}` cannot be placed on itself", objs[object].id), place.span.span, "the target is the picked object")
                .with_label(span.span, "in this move")
                .with_help("a pick takes the topmost object at its place, here the target itself (or, inside a for-each, the current element); point at another object or at a free place on the table"),
            MoveError::PlaceOutOfReach { target, distance, .. } => Diagnostic::error(
                "E0406",
                format!("the target ({:.3}, {:.3}) is out of reach: {distance:.3} m from the robot's base, which reaches {reach} m", target[0], target[1]),
                place.span.span,
                "out of reach",
            )
            .with_help("point at a place closer to the robot"),
        }
    }
}

fn kind(e: &MoveError) -> u8 {
    match e {
        MoveError::NothingAt(_) => 0,
        MoveError::Covered { .. } => 1,
        MoveError::PickOutOfReach { .. } => 2,
        MoveError::OnItself { .. } => 3,
        MoveError::PlaceOutOfReach { .. } => 4,
    }
}

fn plural(n: u64, total: u64) -> String {
    let total = total.max(n);
    if total == 1 {
        "on the one path".into()
    } else {
        format!("on {n} of {total}")
    }
}

/// Steps no followed path ran (or whose every run failed): their object and
/// surface from the taught scene.
fn unnamed(nodes: &mut [Node], named: &std::collections::HashSet<usize>, taught: &World) {
    for n in nodes {
        let key = n as *const Node as usize;
        match n {
            Node::Move { pick, place, .. } => {
                if named.contains(&key) {
                    continue;
                }
                let skip = match pick {
                    ir::Pick::At {
                        position,
                        object,
                        pointed,
                        ..
                    } => {
                        let there = taught.topmost_at(position[0], position[1], None);
                        if let Some(i) = there {
                            *object = taught.objects()[i].id.clone();
                        } else if let Some(p) = pointed.as_ref() {
                            *object = p.clone();
                        }
                        if pointed.as_deref() == Some(object.as_str()) {
                            *pointed = None;
                        }
                        pointed
                            .as_deref()
                            .and_then(|p| taught.index_of(p))
                            .or(there)
                    }
                    ir::Pick::Element { .. } => None,
                };
                place.surface_z = taught.surface_at(place.position[0], place.position[1], skip);
            }
            Node::Repeat { body, .. } | Node::While { body, .. } | Node::ForEach { body, .. } => {
                unnamed(body, named, taught)
            }
            Node::If { arms, .. } => {
                for a in arms {
                    unnamed(&mut a.body, named, taught);
                }
            }
        }
    }
}

fn never_run(
    nodes: &[Node],
    reached: &std::collections::HashSet<usize>,
    deferred: &HashMap<(u8, u64, u64), Diagnostic>,
    errors: &mut Vec<Diagnostic>,
) {
    for n in nodes {
        let key = n as *const Node as usize;
        match n {
            Node::Move {
                pick: ir::Pick::At { span, object, .. },
                ..
            } if object.is_empty() && !reached.contains(&key) => {
                if let Some(d) = deferred.get(&span_key(&span.span)) {
                    errors.push(d.clone());
                }
            }
            Node::Move { .. } => {}
            Node::Repeat { body, .. } | Node::While { body, .. } | Node::ForEach { body, .. } => {
                never_run(body, reached, deferred, errors)
            }
            Node::If { arms, .. } => {
                for a in arms {
                    never_run(&a.body, reached, deferred, errors);
                }
            }
        }
    }
}
