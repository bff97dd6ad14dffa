//! Pointing (Mikula, Sucker & Henrich, "Gesture-based Robot Programming Enabling Non-Sequential Control Flow", eqs. 1 and 2): what a pick or a target deixis designates.
//!
//! Takes: one deixis (`@ID`, a table point, a raw ray, or nothing) with its
//! span, and the scene.
//! Gives: the picked object (nearest box hit; a near miss within
//! [`super::Options::near_miss`] with a warning), or the target table position
//! (on top of an object hit, else where the ray meets the table plane), or a
//! located diagnostic (a miss naming the closest object and how far the ray
//! passed; an unknown id with a did-you-mean; a ray that never reaches the table).
//! Must never: guess an object for a ray that passes far from everything.

use super::Options;
use crate::diagnostics::Diagnostic;
use crate::ir::Via;
use crate::language::ast::Deictic;
use crate::language::token::{Deixis, Span};
use crate::world::geometry::{self, dist2};
use crate::world::scene::Scene;
use crate::world::state::World;

/// How far a ray is followed when measuring near misses, metres.
const RAY_LENGTH: f64 = 20.0;

/// A resolved pick: the object designated (None: a table point, or a ray
/// that meets the table where nothing stands in the taught scene), the table
/// position to pick at, how, and for a position where nothing stands in the
/// taught scene the diagnostic to give if nothing stands there when the step
/// runs either (E0404, or E0401 for a ray; the state walk decides).
#[derive(Clone, Debug, PartialEq)]
pub struct PickRes {
    pub object: Option<usize>,
    pub position: [f64; 2],
    pub via: Via,
    pub unseen: Option<Diagnostic>,
}

/// A resolved target: the table position, the object to stack on (if the ray or `@ID` designates one), how.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaceRes {
    pub position: [f64; 2],
    pub on: Option<usize>,
    pub via: Via,
}

fn bare(d: &Deictic, role: &str) -> Diagnostic {
    Diagnostic::error("E0403", format!("a bare `point` cannot say {role}"), d.span, "no pointing ray or object here")
        .with_help("a bare point is only the digit 1 in a count; point at an object (`point @ID`), a table point (`point (x, y)`) or give a ray")
}

/// The object with this id, or E0402 with a did-you-mean.
pub fn lookup(scene: &Scene, id: &str, span: Span) -> Result<usize, Diagnostic> {
    if let Some(i) = scene.objects.iter().position(|o| o.id == id) {
        return Ok(i);
    }
    Err(unknown(scene, id, span))
}

/// E0402 for an id the scene does not have, with a did-you-mean.
pub fn unknown(scene: &Scene, id: &str, span: Span) -> Diagnostic {
    let wanted = id.to_lowercase();
    let max = (id.chars().count() / 3).max(2);
    let best = scene
        .objects
        .iter()
        .filter_map(|o| {
            crate::util::edit_distance_within(&o.id.to_lowercase(), &wanted, max)
                .map(|d| (d, o.id.as_str()))
        })
        .min();
    let d = Diagnostic::error(
        "E0402",
        format!("there is no object `{id}` in the scene"),
        span,
        "unknown object id",
    );
    let ids: Vec<&str> = scene.objects.iter().map(|o| o.id.as_str()).collect();
    let help = match best {
        Some((_, near)) => {
            format!("did you mean `@{near}`?")
        }
        _ if ids.is_empty() => "the scene has no objects".to_string(),
        _ => format!(
            "the scene's objects are: {}",
            ids.iter()
                .map(|i| format!("@{i}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    d.with_help(help)
}

fn check_ray(origin: [f64; 3], direction: [f64; 3], span: Span) -> Result<[f64; 3], Diagnostic> {
    let finite = origin.iter().chain(direction.iter()).all(|v| v.is_finite());
    match geometry::normalise(direction) {
        Some(d) if finite => Ok(d),
        _ => Err(Diagnostic::error(
            "E0412",
            "this pointing ray has no direction",
            span,
            "zero or non-finite direction",
        )
        .with_help("a ray is (x, y, z) -> (dx, dy, dz) with a non-zero direction, in metres")),
    }
}

fn check_point(x: f64, y: f64, span: Span) -> Result<(), Diagnostic> {
    if x.is_finite() && y.is_finite() {
        Ok(())
    } else {
        Err(Diagnostic::error(
            "E0412",
            "this table point is not a finite number",
            span,
            "not finite",
        )
        .with_help("give (x, y) in metres"))
    }
}

/// The centre of an object on the table.
fn centre2(scene: &Scene, i: usize) -> [f64; 2] {
    let c = scene.objects[i].center;
    [c[0], c[1]]
}

/// Resolves the first `point` of a move against the taught scene (`taught` is
/// it as a [`World`]): which object, at which table position.
pub fn resolve_pick(
    scene: &Scene,
    taught: &World,
    d: &Deictic,
    opts: &Options,
    warnings: &mut Vec<Diagnostic>,
) -> Result<PickRes, Diagnostic> {
    match &d.deixis {
        None => Err(bare(d, "which object to pick")),
        Some(Deixis::Object { id }) => {
            let i = taught
                .index_of(id)
                .ok_or_else(|| unknown(scene, id, d.span))?;
            Ok(PickRes {
                object: Some(i),
                position: centre2(scene, i),
                via: Via::Object,
                unseen: None,
            })
        }
        Some(Deixis::Table { x, y }) => {
            check_point(*x, *y, d.span)?;
            match taught.topmost_at(*x, *y, None) {
                // A table point designates no object: whatever is there when the step runs.
                Some(_) => Ok(PickRes {
                    object: None,
                    position: [*x, *y],
                    via: Via::Table,
                    unseen: None,
                }),
                None => {
                    let near = scene
                        .objects
                        .iter()
                        .map(|o| (o, dist2([o.center[0], o.center[1]], [*x, *y])))
                        .min_by(|a, b| a.1.total_cmp(&b.1));
                    let help = match near {
                        Some((o, dd)) => format!("the nearest object is `{}`, its centre {:.3} m away at ({:.3}, {:.3}); point at it, or write `point @{}`", o.id, dd, o.center[0], o.center[1], o.id),
                        None => "the scene has no objects".into(),
                    };
                    let unseen = Diagnostic::error(
                        "E0404",
                        format!("there is no object at ({x}, {y}) to pick"),
                        d.span,
                        "nothing stands here",
                    )
                    .with_help(help);
                    Ok(PickRes {
                        object: None,
                        position: [*x, *y],
                        via: Via::Table,
                        unseen: Some(unseen),
                    })
                }
            }
        }
        Some(Deixis::Ray { origin, direction }) => {
            let dir = check_ray(*origin, *direction, d.span)?;
            if let Some((i, _)) = geometry::first_hit(&scene.objects, *origin, dir, None) {
                return Ok(PickRes {
                    object: Some(i),
                    position: centre2(scene, i),
                    via: Via::Ray,
                    unseen: None,
                });
            }
            match geometry::closest_to_ray(&scene.objects, *origin, dir, RAY_LENGTH, None) {
                Some((i, dist)) if dist <= opts.near_miss => {
                    let id = &scene.objects[i].id;
                    warnings.push(
                        Diagnostic::warning(
                            "W0401",
                            format!("the pointing ray misses every object; taking `{id}`, which it passes {:.1} cm from", dist * 100.0),
                            d.span,
                            format!("near miss: `{id}`"),
                        )
                        .with_help(format!("rays that pass within {:.1} cm of an object pick it; point more precisely to be sure", opts.near_miss * 100.0)),
                    );
                    Ok(PickRes {
                        object: Some(i),
                        position: centre2(scene, i),
                        via: Via::NearMiss,
                        unseen: None,
                    })
                }
                Some((i, dist)) => {
                    let id = &scene.objects[i].id;
                    let miss = Diagnostic::error(
                        "E0401",
                        format!("the pointing ray hits no object: the closest is `{id}`, which it passes {dist:.3} m from"),
                        d.span,
                        "points at nothing",
                    )
                    .with_help(format!("point at the object to pick (a ray within {:.1} cm of it is accepted), or write `point @{id}`", opts.near_miss * 100.0));
                    // The ray may point where an object will be when the step
                    // runs: the pick is at the table point it meets.
                    match table_point(scene, *origin, dir) {
                        Some(p) => Ok(PickRes {
                            object: None,
                            position: p,
                            via: Via::Ray,
                            unseen: Some(miss),
                        }),
                        None => Err(miss),
                    }
                }
                None => Err(Diagnostic::error(
                    "E0401",
                    "the pointing ray hits no object: the scene has no objects",
                    d.span,
                    "points at nothing",
                )
                .with_help("add the objects to the scene file")),
            }
        }
    }
}

/// Resolves the second `point` of a move: where to place. `moving` is the
/// picked object (a target ray passes through it: it will have been lifted),
/// if known at compile time. A target ray that hits no object but passes within
/// the near-miss tolerance of one before it meets the table places on top of that
/// object, with warning W0405: set down where the ray meets the table, the held
/// object would land against it.
pub fn resolve_place(
    scene: &Scene,
    taught: &World,
    d: &Deictic,
    moving: Option<usize>,
    opts: &Options,
    warnings: &mut Vec<Diagnostic>,
) -> Result<PlaceRes, Diagnostic> {
    match &d.deixis {
        None => Err(bare(d, "where to place")),
        Some(Deixis::Object { id }) => {
            let i = taught
                .index_of(id)
                .ok_or_else(|| unknown(scene, id, d.span))?;
            if Some(i) == moving {
                return Err(Diagnostic::error(
                    "E0414",
                    format!("`{id}` cannot be placed on itself"),
                    d.span,
                    "the target is the picked object",
                )
                .with_help("point at another object or at a free place on the table"));
            }
            Ok(PlaceRes {
                position: centre2(scene, i),
                on: Some(i),
                via: Via::Object,
            })
        }
        Some(Deixis::Table { x, y }) => {
            check_point(*x, *y, d.span)?;
            Ok(PlaceRes {
                position: [*x, *y],
                on: None,
                via: Via::Table,
            })
        }
        Some(Deixis::Ray { origin, direction }) => {
            let dir = check_ray(*origin, *direction, d.span)?;
            if let Some((i, _)) = geometry::first_hit(&scene.objects, *origin, dir, moving) {
                return Ok(PlaceRes {
                    position: centre2(scene, i),
                    on: Some(i),
                    via: Via::Ray,
                });
            }
            let [x, y] = table_point(scene, *origin, dir).ok_or_else(|| {
                Diagnostic::error(
                    "E0405",
                    "the target ray hits no object and never reaches the table",
                    d.span,
                    "points away from the table",
                )
                .with_help(format!(
                    "the table is the plane z = {}; point down at it, or at an object to stack on",
                    scene.table.z
                ))
            })?;
            let to_table = ((x - origin[0]).powi(2)
                + (y - origin[1]).powi(2)
                + (scene.table.z - origin[2]).powi(2))
            .sqrt();
            if let Some((i, dist)) =
                geometry::closest_to_ray(&scene.objects, *origin, dir, to_table, moving)
                    .filter(|(_, dist)| *dist <= opts.near_miss)
            {
                let id = &scene.objects[i].id;
                warnings.push(
                    Diagnostic::warning(
                        "W0405",
                        format!("the target ray misses every object; placing on `{id}`, which it passes {:.1} cm from before it meets the table", dist * 100.0),
                        d.span,
                        format!("near miss: on `{id}`"),
                    )
                    .with_help(format!(
                        "target rays that pass within {:.1} cm of an object place on it; to set down on the table, point further from `{id}` or give the point as `({x:.2}, {y:.2})`",
                        opts.near_miss * 100.0
                    )),
                );
                return Ok(PlaceRes {
                    position: centre2(scene, i),
                    on: Some(i),
                    via: Via::NearMiss,
                });
            }
            Ok(PlaceRes {
                position: [x, y],
                on: None,
                via: Via::Ray,
            })
        }
    }
}

/// Where the ray meets the table plane (eq. 2 of Mikula et al.), if it does going forward.
pub fn table_point(scene: &Scene, origin: [f64; 3], dir: [f64; 3]) -> Option<[f64; 2]> {
    geometry::table_point(scene.table.z, origin, dir)
}

/// The palm point on the table for a group selection.
pub enum PalmRes {
    Point([f64; 2], Via),
    Object(usize),
}

/// Resolves the palm of a for-each: a table point, or an object (`palm @ID`).
pub fn resolve_palm(scene: &Scene, d: &Deictic) -> Result<PalmRes, Diagnostic> {
    match &d.deixis {
        None => Err(Diagnostic::error("E0403", "a bare `palm` cannot select a group", d.span, "no palm position here")
            .with_help("after `loop`, a palm selects the group under it: give its table point, `palm (x, y)`, or an object of the group, `palm @ID`")),
        Some(Deixis::Object { id }) => Ok(PalmRes::Object(lookup(scene, id, d.span)?)),
        Some(Deixis::Table { x, y }) => {
            check_point(*x, *y, d.span)?;
            Ok(PalmRes::Point([*x, *y], Via::Table))
        }
        Some(Deixis::Ray { origin, direction }) => {
            let dir = check_ray(*origin, *direction, d.span)?;
            let p = table_point(scene, *origin, dir).ok_or_else(|| {
                Diagnostic::error("E0405", "the palm's ray never reaches the table", d.span, "points away from the table")
                    .with_help("hold the palm flat over the group of objects")
            })?;
            Ok(PalmRes::Point(p, Via::Ray))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::scene::Scene;

    fn scene() -> Scene {
        Scene::from_json(
            r#"{"format":"gesturec-scene","version":1,"robot":{"base":[0,0,0],"reach":0.85},
          "objects":[{"id":"cube_small","center":[0.4,0.1,0.02],"size":[0.04,0.04,0.04]},
                     {"id":"box","center":[0.3,-0.35,0.05],"size":[0.2,0.15,0.1],"yaw":0.3}]}"#,
        )
        .unwrap()
    }

    fn ray(o: [f64; 3], d: [f64; 3]) -> Deictic {
        Deictic {
            deixis: Some(Deixis::Ray {
                origin: o,
                direction: d,
            }),
            span: Span::Script { start: 0, end: 5 },
        }
    }

    #[test]
    fn a_ray_picks_the_nearest_box_it_hits() {
        let s = scene();
        let mut w = vec![];
        let p = resolve_pick(
            &s,
            &World::new(&s),
            &ray([0.4, 0.1, 0.5], [0.0, 0.0, -1.0]),
            &Options::default(),
            &mut w,
        )
        .unwrap();
        assert_eq!(p.object, Some(0));
        assert_eq!(p.via, Via::Ray);
        assert!(w.is_empty());
    }

    #[test]
    fn near_miss_warns_and_far_miss_names_the_closest() {
        let s = scene();
        let mut w = vec![];
        // 1 cm beside the cube's edge (the cube spans x 0.38..0.42)
        let t = World::new(&s);
        let p = resolve_pick(
            &s,
            &t,
            &ray([0.43, 0.1, 0.5], [0.0, 0.0, -1.0]),
            &Options::default(),
            &mut w,
        )
        .unwrap();
        assert_eq!(p.object, Some(0));
        assert_eq!(w[0].code, "W0401");
        // a far miss that meets the table: a pick there, E0401 if nothing is there when it runs
        let p = resolve_pick(
            &s,
            &t,
            &ray([0.8, 0.5, 0.5], [0.0, 0.0, -1.0]),
            &Options::default(),
            &mut w,
        )
        .unwrap();
        assert_eq!((p.object, p.position), (None, [0.8, 0.5]));
        let e = p.unseen.unwrap();
        assert_eq!(e.code, "E0401");
        assert!(e.message.contains("cube_small"), "{}", e.message);
        // one that never meets the table: E0401 at once
        let e = resolve_pick(
            &s,
            &t,
            &ray([0.8, 0.5, 0.5], [0.0, 0.0, 1.0]),
            &Options::default(),
            &mut w,
        )
        .unwrap_err();
        assert_eq!(e.code, "E0401");
    }

    #[test]
    fn a_target_ray_meets_the_table_or_an_object() {
        let s = scene();
        let (o, mut w) = (Options::default(), vec![]);
        let p = resolve_place(
            &s,
            &World::new(&s),
            &ray([0.6, 0.0, 0.5], [0.0, 0.2, -0.5]),
            None,
            &o,
            &mut w,
        )
        .unwrap();
        assert!((p.position[0] - 0.6).abs() < 1e-12 && (p.position[1] - 0.2).abs() < 1e-12);
        assert_eq!(p.on, None);
        let p = resolve_place(
            &s,
            &World::new(&s),
            &ray([0.3, -0.35, 0.5], [0.0, 0.0, -1.0]),
            None,
            &o,
            &mut w,
        )
        .unwrap();
        assert_eq!(p.on, Some(1));
        let e = resolve_place(
            &s,
            &World::new(&s),
            &ray([0.6, 0.0, 0.5], [0.0, 0.0, 1.0]),
            None,
            &o,
            &mut w,
        )
        .unwrap_err();
        assert_eq!(e.code, "E0405");
        assert!(w.is_empty(), "{w:?}");
    }

    #[test]
    fn a_target_ray_that_nearly_hits_an_object_places_on_it() {
        let s = scene();
        let (o, mut w) = (Options::default(), vec![]);
        // Straight down 1 cm beside the cube (x 0.38..0.42): on the cube, with a warning.
        let p = resolve_place(
            &s,
            &World::new(&s),
            &ray([0.43, 0.1, 0.5], [0.0, 0.0, -1.0]),
            None,
            &o,
            &mut w,
        )
        .unwrap();
        assert_eq!((p.on, p.via), (Some(0), Via::NearMiss));
        assert_eq!(w.len(), 1);
        assert_eq!(w[0].code, "W0405");
        assert!(w[0].message.contains("cube_small"), "{}", w[0].message);
        // 5 cm beside it: the table.
        let p = resolve_place(
            &s,
            &World::new(&s),
            &ray([0.47, 0.1, 0.5], [0.0, 0.0, -1.0]),
            None,
            &o,
            &mut w,
        )
        .unwrap();
        assert_eq!(p.on, None);
        // Passing the cube only beyond the table (the ray would have to go through the table): the table.
        let p = resolve_place(
            &s,
            &World::new(&s),
            &ray([0.6, 0.1, 0.5], [-0.1, 0.0, -1.0]),
            None,
            &o,
            &mut w,
        )
        .unwrap();
        assert_eq!(p.on, None);
        // The picked object itself is ignored.
        let p = resolve_place(
            &s,
            &World::new(&s),
            &ray([0.43, 0.1, 0.5], [0.0, 0.0, -1.0]),
            Some(0),
            &o,
            &mut w,
        )
        .unwrap();
        assert_eq!(p.on, None);
        assert_eq!(w.len(), 1);
    }

    #[test]
    fn unknown_id_suggests_the_closest() {
        let e = lookup(&scene(), "cube_smal", Span::default()).unwrap_err();
        assert_eq!(e.code, "E0402");
        assert_eq!(e.help.as_deref(), Some("did you mean `@cube_small`?"));
    }
}
