//! Semantic analysis: a parsed program plus a scene to a checked robot-program IR.
//!
//! Takes: an [`ast::Program`] (from any front end) and a validated [`Scene`].
//! Gives: an [`ir::Program`] with every deixis resolved (pointing rays and
//! table points to objects and positions, palms to groups), the conditions'
//! subjects fixed, and the warnings; or every error found, each with the span
//! of the gestures it is about (see `docs/semantics.md` for the rules and
//! tolerances, `docs/errors.md` for the codes E04xx / W04xx).
//! Must never: change the scene, run the program (that is `simulate`), or
//! accept a deixis it could not resolve.

pub mod checks;
pub mod groups;
pub mod pointing;
pub mod walk;

use crate::diagnostics::{Diagnostic, Diagnostics};
use crate::ir::{self, IrSpan, Node};
use crate::language::ast::{self, Stmt};
use crate::world::geometry;
use crate::world::scene::Scene;
use crate::world::state::World;
use pointing::PalmRes;
use std::collections::HashMap;

/// Tolerances and defaults of the analysis (all in metres).
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// A pick ray that misses every box but passes within this distance of
    /// one picks it, with warning W0401. Default 0.03 m.
    pub near_miss: f64,
    /// The palm point must lie within this distance of the nearest group's
    /// centre (widened to the group's spread + 0.05 m). Default 0.15 m.
    pub palm_radius: f64,
    /// A pinch `w` holds for widths in `[w − tol, w + tol]`. Default 0.01 m.
    pub width_tolerance: f64,
    /// Plausible pinch widths; outside is error E0411. Default 0.005–0.15 m.
    pub pinch_range: (f64, f64),
    /// The while-loop iteration guard the state walk assumes (as the simulator's). Default 100.
    pub max_iterations: u64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            near_miss: 0.03,
            palm_radius: 0.15,
            width_tolerance: 0.01,
            pinch_range: (0.005, 0.15),
            max_iterations: 100,
        }
    }
}

/// Compiles a program against a scene with the default [`Options`]: the IR and
/// its warnings, or the errors (warnings included).
///
/// ```
/// let scene = gesturec::world::scene::Scene::from_json(r#"{"format":"gesturec-scene","version":1,
///   "robot":{"base":[0,0,0],"reach":0.85},
///   "objects":[{"id":"a","center":[0.4,0.1,0.02],"size":[0.04,0.04,0.04]}]}"#)?;
/// let program = gesturec::parse_script("point @a point (0.5, -0.2)")?;
/// let (ir, warnings) = gesturec::compile(&program, &scene)?;
/// assert!(warnings.is_empty());
/// assert_eq!(ir.program.len(), 1);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn compile(
    program: &ast::Program,
    scene: &Scene,
) -> Result<(ir::Program, Diagnostics), Diagnostics> {
    compile_with(program, scene, &Options::default())
}

/// [`compile`] with explicit options.
pub fn compile_with(
    program: &ast::Program,
    scene: &Scene,
    opts: &Options,
) -> Result<(ir::Program, Diagnostics), Diagnostics> {
    match check(program, scene, opts) {
        (Some(ir), ds) if !ds.has_errors() => Ok((ir, ds)),
        (_, ds) => Err(ds),
    }
}

/// [`compile_with`] that also gives the IR when only the state walk found
/// errors (every deixis resolved; a check fails on every path), for tools
/// and tests that want to run it anyway: the IR (None when a deixis could not
/// be resolved) and every diagnostic, errors first.
pub fn check(
    program: &ast::Program,
    scene: &Scene,
    opts: &Options,
) -> (Option<ir::Program>, Diagnostics) {
    let taught = World::new(scene);
    let mut cx = Ctx {
        scene,
        opts,
        taught: &taught,
        points: None,
        clustering: None,
        errors: vec![],
        warnings: vec![],
        groups: vec![],
        next_var: 1,
        unseen: HashMap::new(),
    };
    // Resolve every deixis against the taught scene, then walk the program
    // over the world as it leaves it (`walk`).
    let mut body = cx.block(&program.body);
    let resolved = cx.errors.is_empty();
    let outcome = walk::Walk::new(&taught, &cx.unseen, opts.max_iterations).run(&mut body);
    cx.errors.extend(outcome.errors);
    cx.warnings.extend(outcome.warnings);
    let by_place = |d: &Diagnostic| match d.span() {
        Some(crate::language::token::Span::Script { start, .. }) => start as u64,
        Some(crate::language::token::Span::Session { frame_start, .. }) => frame_start,
        None => 0,
    };
    cx.errors.sort_by_key(by_place);
    cx.warnings.sort_by_key(by_place);
    let mut all = Diagnostics(cx.errors);
    all.extend(Diagnostics(cx.warnings));
    let ir = resolved.then(|| ir::Program {
        format: ir::FORMAT.into(),
        version: ir::VERSION,
        scene: summary(scene),
        program: body,
    });
    (ir, all)
}

/// The scene summary written into the IR.
pub fn summary(scene: &Scene) -> ir::SceneSummary {
    ir::SceneSummary {
        table_z: scene.table.z,
        robot: ir::RobotSummary {
            base: scene.robot.base,
            reach: scene.robot.reach,
        },
        objects: scene
            .objects
            .iter()
            .map(|o| ir::ObjectSummary {
                id: o.id.clone(),
                label: o.label.clone(),
                center: o.center,
                size: o.size,
                width: geometry::width(o),
            })
            .collect(),
    }
}

/// An enclosing for-each: its variable and members (object indices).
struct GroupCtx {
    var: String,
    members: Vec<usize>,
}

struct Ctx<'a> {
    scene: &'a Scene,
    opts: &'a Options,
    taught: &'a World,
    /// The objects' table positions and their groups: computed when a palm first needs them.
    points: Option<Vec<[f64; 2]>>,
    clustering: Option<groups::Clustering>,
    /// Diagnostics for picks at places where nothing stands in the taught
    /// scene, by pick span: given if nothing stands there when the step runs.
    unseen: HashMap<(u8, u64, u64), Diagnostic>,
    errors: Vec<Diagnostic>,
    warnings: Vec<Diagnostic>,
    groups: Vec<GroupCtx>,
    next_var: usize,
}

impl Ctx<'_> {
    /// The palm groups (K-means over the table positions), computed once, on first use.
    fn groups(&mut self) -> (&groups::Clustering, &[[f64; 2]]) {
        if self.clustering.is_none() {
            let points: Vec<[f64; 2]> = self
                .scene
                .objects
                .iter()
                .map(|o| [o.center[0], o.center[1]])
                .collect();
            self.clustering = Some(groups::cluster(&points));
            self.points = Some(points);
        }
        match (&self.clustering, &self.points) {
            (Some(c), Some(p)) => (c, p),
            _ => unreachable!("computed above"),
        }
    }

    fn block(&mut self, body: &[Stmt]) -> Vec<Node> {
        body.iter().filter_map(|s| self.stmt(s)).collect()
    }

    fn err(&mut self, d: Diagnostic) {
        self.errors.push(d);
    }

    fn stmt(&mut self, s: &Stmt) -> Option<Node> {
        match s {
            Stmt::Move(m) => self.mv(m),
            Stmt::Repeat(r) => {
                let count = r.count.value();
                if count < 1 {
                    self.err(
                        Diagnostic::error("E0409", "this loop repeats 0 times", r.count.span, "the count is 0")
                            .with_label(r.opener, "the loop")
                            .with_help("give a count of at least 1: ten* then a digit (point, two, three, four, palm) then thumb-up"),
                    );
                }
                let body = self.block(&r.body);
                Some(Node::Repeat {
                    count,
                    body,
                    span: r.span.into(),
                })
            }
            Stmt::While(w) => {
                let conds = checks::conds(&w.conds, self.opts, &mut self.errors);
                let body = self.block(&w.body);
                let subject = self.subject(&body);
                if let (Some(conds), Some(subject)) = (&conds, &subject) {
                    checks::contradictions(
                        conds,
                        w.opener,
                        "this while loop never runs",
                        &mut self.warnings,
                    );
                    checks::while_can_change(conds, subject, &body, w.opener, &mut self.warnings);
                }
                Some(Node::While {
                    conds: conds?,
                    subject: subject?,
                    body,
                    span: w.span.into(),
                })
            }
            Stmt::If(chain) => {
                if let Some(first) = chain.arms.first().filter(|a| a.conds.is_empty()) {
                    self.warnings.push(
                        Diagnostic::warning("W0407", "this branch has no condition and no branch before it: it always runs", first.opener, "a branch without a condition")
                            .with_help("a branch without a condition is the `else` of the branches right before it; give it a condition (thumb-up, thumb-down or a pinch) after `branch`, or drop the branch and its `end`"),
                    );
                }
                let mut arms = Vec::new();
                for a in &chain.arms {
                    let conds = checks::conds(&a.conds, self.opts, &mut self.errors);
                    let body = self.block(&a.body);
                    let subject = if a.conds.is_empty() {
                        None
                    } else {
                        self.subject(&body)
                    };
                    if let Some(c) = &conds {
                        checks::contradictions(
                            c,
                            a.opener,
                            "this branch never runs",
                            &mut self.warnings,
                        );
                    }
                    arms.push(ir::Arm {
                        conds: conds.unwrap_or_default(),
                        subject,
                        body,
                        span: a.span.into(),
                    });
                }
                Some(Node::If {
                    arms,
                    span: chain.span.into(),
                })
            }
            Stmt::ForEach(f) => self.for_each(f),
        }
    }

    /// The subject of a while or branch: the current element inside a
    /// for-each, else what the body's first move picks.
    fn subject(&self, body: &[Node]) -> Option<ir::Subject> {
        if let Some(g) = self.groups.last() {
            return Some(ir::Subject::Element { var: g.var.clone() });
        }
        let mut first: Option<&ir::Pick> = None;
        let mut groups: Vec<&ir::Group> = Vec::new();
        ir::walk(body, &mut |n| match n {
            Node::Move { pick, .. } if first.is_none() => first = Some(pick),
            Node::ForEach { group, .. } if first.is_none() => groups.push(group),
            _ => {}
        });
        match first? {
            // "now": what stands there in the taught scene
            ir::Pick::At { position, .. } => {
                let there = self.taught.topmost_at(position[0], position[1], None);
                Some(ir::Subject::At {
                    position: *position,
                    object: there
                        .map(|i| self.scene.objects[i].id.clone())
                        .unwrap_or_default(),
                })
            }
            // The first move picks the element of a for-each nested in the
            // body: the subject is that group's first member, where it stands.
            ir::Pick::Element { .. } => {
                let m = groups.last()?.members.first()?;
                Some(ir::Subject::At {
                    position: m.position,
                    object: m.id.clone(),
                })
            }
        }
    }

    fn mv(&mut self, m: &ast::Move) -> Option<Node> {
        let mut warnings = Vec::new();
        let pick =
            pointing::resolve_pick(self.scene, self.taught, &m.pick, self.opts, &mut warnings);
        self.warnings.extend(warnings);
        let pick = match pick {
            Ok(p) => Some(p),
            Err(d) => {
                self.err(d);
                None
            }
        };
        let mut warnings = Vec::new();
        let place = pointing::resolve_place(
            self.scene,
            self.taught,
            &m.place,
            pick.as_ref().and_then(|p| p.object),
            self.opts,
            &mut warnings,
        );
        self.warnings.extend(warnings);
        let place = match place {
            Ok(p) => Some(p),
            Err(d) => {
                self.err(d);
                None
            }
        };
        let (pick, place) = (pick?, place?);
        let objs = &self.scene.objects;
        // Inside a for-each, a pick of a member of the group is the current element.
        let element = pick.object.and_then(|o| {
            self.groups
                .iter()
                .rev()
                .find(|g| g.members.contains(&o))
                .map(|g| g.var.clone())
        });
        if let Some(d) = pick.unseen {
            self.unseen.insert(walk::span_key(&m.pick.span), d);
        }
        // `object` and `surface_z` are set by the state walk from the step's
        // first run (or from the taught scene if no followed path runs it).
        let ir_pick = match element {
            Some(var) => ir::Pick::Element {
                var,
                span: m.pick.span.into(),
            },
            None => ir::Pick::At {
                position: pick.position,
                object: String::new(),
                pointed: pick.object.map(|i| objs[i].id.clone()),
                via: pick.via,
                span: m.pick.span.into(),
            },
        };
        let ir_place = ir::Place {
            position: place.position,
            on: place.on.map(|i| objs[i].id.clone()),
            surface_z: f64::NAN,
            via: place.via,
            span: m.place.span.into(),
        };
        Some(Node::Move {
            pick: ir_pick,
            place: ir_place,
            span: m.span.into(),
        })
    }

    fn for_each(&mut self, f: &ast::ForEach) -> Option<Node> {
        let resolved = match pointing::resolve_palm(self.scene, &f.group) {
            Ok(r) => Some(r),
            Err(d) => {
                self.err(d);
                None
            }
        };
        let selected = resolved.and_then(|r| self.select(r, &f.group));
        let var = format!("e{}", self.next_var);
        self.next_var += 1;
        let Some((palm, via, gi)) = selected else {
            // Check the body anyway (with no group) to report its errors too:
            // no walk runs it, so a pick where nothing stands is an error here.
            let before: std::collections::HashSet<(u8, u64, u64)> =
                self.unseen.keys().copied().collect();
            let _ = self.block(&f.body);
            let mut dropped: Vec<Diagnostic> = self
                .unseen
                .iter()
                .filter(|(k, _)| !before.contains(k))
                .map(|(_, d)| d.clone())
                .collect();
            self.errors.append(&mut dropped);
            return None;
        };
        let scene = self.scene;
        let objs = &scene.objects;
        let (clustering, points) = self.groups();
        let mut members = clustering.groups[gi].clone();
        let centre = clustering.centres[gi];
        let _ = points;
        // Visiting order: topmost first (a pile is unstacked from the top), then scene order.
        members.sort_by(|&a, &b| {
            geometry::top(&objs[b])
                .total_cmp(&geometry::top(&objs[a]))
                .then(a.cmp(&b))
        });
        let group = ir::Group {
            palm,
            centre: centre.map(|v| (v * 1e6).round() / 1e6),
            members: members
                .iter()
                .map(|&i| ir::Member {
                    id: objs[i].id.clone(),
                    position: [objs[i].center[0], objs[i].center[1]],
                })
                .collect(),
            via,
            span: IrSpan::from(f.group.span),
        };
        self.groups.push(GroupCtx {
            var: var.clone(),
            members,
        });
        let body = self.block(&f.body);
        self.groups.pop();
        Some(Node::ForEach {
            var,
            group,
            body,
            span: f.span.into(),
        })
    }

    /// The group under the palm: (palm point, how given, group index).
    fn select(&mut self, r: PalmRes, d: &ast::Deictic) -> Option<([f64; 2], ir::Via, usize)> {
        match r {
            PalmRes::Object(i) => {
                let (clustering, points) = self.groups();
                let g = clustering.groups.iter().position(|g| g.contains(&i))?;
                Some((points[i], ir::Via::Object, g))
            }
            PalmRes::Point(p, via) => {
                let radius = self.opts.palm_radius;
                let (clustering, points) = self.groups();
                let selection = groups::select(clustering, points, p, radius);
                match selection {
                    groups::Selection::Group { index, .. } => Some((p, via, index)),
                    groups::Selection::Empty => {
                        self.err(
                            Diagnostic::error(
                                "E0408",
                                "the palm selects a group, but the scene has no objects",
                                d.span,
                                "empty group",
                            )
                            .with_help(
                                "a for-each needs objects on the table; check the scene file",
                            ),
                        );
                        None
                    }
                    groups::Selection::TooFar {
                        nearest,
                        distance,
                        radius,
                    } => {
                        let scene = self.scene;
                        let (clustering, _) = self.groups();
                        let c = clustering.centres[nearest];
                        let ids: Vec<&str> = clustering.groups[nearest]
                            .iter()
                            .map(|&i| scene.objects[i].id.as_str())
                            .collect();
                        self.err(
                        Diagnostic::error(
                            "E0407",
                            format!(
                                "no group of objects under the palm at ({}, {}): the nearest group ({}) is centred {distance:.3} m away at ({:.3}, {:.3})",
                                p[0], p[1], ids.join(", "), c[0], c[1]
                            ),
                            d.span,
                            "no group here",
                        )
                        .with_help(format!("hold the palm within {radius:.2} m of a group's centre, or select it with `palm @ID`")),
                    );
                        None
                    }
                }
            }
        }
    }
}
