//! What `check-session` compares: a token measured from a landmark session against
//! the token a script says it should be (payloads within tolerances).
//!
//! Takes: an expected [`Token`] (from a `.gest` script), a measured one (from the
//! pipeline), the [`Scene`] both refer to and a [`Tolerance`].
//! Gives: whether the payloads match ([`payload_mismatch`], with the reason when not)
//! and how far apart they are ([`payload_deviations`]): ray miss distances against
//! the objects' rotated boxes, table points, pinch widths, ray angles.
//! Must never: use its own ray or box geometry (it is `world::geometry`'s), or print.

use crate::language::token::{Deixis, Payload, Token};
use crate::world::geometry;
use crate::world::scene::{Object, Scene};

/// Tolerances for payload comparison, metres and degrees.
#[derive(Clone, Debug)]
pub struct Tolerance {
    /// Table points (palm centre, ray hit on the table).
    pub table: f64,
    /// Pinch width.
    pub width: f64,
    /// Miss distance of a ray from an object's box.
    pub object: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            table: 0.04,
            width: 0.012,
            object: 0.02,
        }
    }
}

/// How far the ray passes from the object's (rotated) box, up to where it meets the table.
fn ray_miss(origin: &[f64; 3], dir: &[f64; 3], o: &Object, table_z: f64) -> f64 {
    let reach = geometry::reach_to_table(table_z, *origin, *dir);
    geometry::ray_distance(o, *origin, *dir, reach)
}

/// Whether a measured payload matches a scripted one (None when it does, else why not).
pub fn payload_mismatch(
    expected: &Token,
    got: &Token,
    scene: &Scene,
    tol: &Tolerance,
) -> Option<String> {
    let z = scene.table.z;
    match (&expected.payload, &got.payload) {
        (Payload::None, _) => None,
        (Payload::Width { metres: a }, Payload::Width { metres: b }) => {
            ((a - b).abs() > tol.width).then(|| format!("width {b:.3} m, scripted {a:.3} m"))
        }
        (Payload::Deixis { deixis: e }, Payload::Deixis { deixis: g }) => {
            match (expected.terminal, e, g) {
                (_, Deixis::Object { id }, Deixis::Ray { origin, direction }) => {
                    let hit = geometry::first_hit(&scene.objects, *origin, *direction, None)
                        .map(|(h, _)| scene.objects[h].id.clone());
                    if hit.as_deref() == Some(id.as_str()) {
                        return None;
                    }
                    let miss = scene
                        .object(id)
                        .map(|o| ray_miss(origin, direction, o, z))
                        .unwrap_or(f64::INFINITY);
                    (miss > tol.object)
                        .then(|| format!("ray hits {hit:?}, misses @{id} by {miss:.3} m"))
                }
                (_, Deixis::Table { x, y }, Deixis::Ray { origin, direction }) => {
                    match geometry::table_point(z, *origin, *direction) {
                        Some(p) => {
                            let d = ((p[0] - x).powi(2) + (p[1] - y).powi(2)).sqrt();
                            (d > tol.table)
                                .then(|| format!("ray meets the table {d:.3} m from ({x}, {y})"))
                        }
                        None => Some("the ray never meets the table".into()),
                    }
                }
                (_, Deixis::Table { x, y }, Deixis::Table { x: gx, y: gy }) => {
                    let d = ((gx - x).powi(2) + (gy - y).powi(2)).sqrt();
                    (d > tol.table)
                        .then(|| format!("palm at ({gx:.3}, {gy:.3}), {d:.3} m from ({x}, {y})"))
                }
                (_, Deixis::Object { id }, Deixis::Table { x: gx, y: gy }) => {
                    let o = scene.object(id)?;
                    // Horizontal distance from the object's (rotated) footprint.
                    let off = geometry::point_distance(o, [*gx, *gy, o.center[2]]);
                    (off > tol.table)
                        .then(|| format!("palm at ({gx:.3}, {gy:.3}) is not over @{id}"))
                }
                (_, Deixis::Ray { direction: ed, .. }, Deixis::Ray { direction: gd, .. }) => {
                    let c = (ed[0] * gd[0] + ed[1] * gd[1] + ed[2] * gd[2])
                        / (norm3(ed) * norm3(gd)).max(1e-12);
                    (c < 5f64.to_radians().cos()).then(|| {
                        format!(
                            "ray direction off by {:.1} deg",
                            c.clamp(-1.0, 1.0).acos().to_degrees()
                        )
                    })
                }
                (_, e, g) => Some(format!("payload {g}, scripted {e}")),
            }
        }
        (e, g) => Some(format!("payload {g:?}, scripted {e:?}")),
    }
}

/// Which payload a deviation is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PayloadKind {
    /// A table point (palm centre or pointing ray on the table), metres.
    Table,
    /// A pointing ray at an object: how far it passes from the box, metres (0 = a hit).
    Object,
    /// A pinch width, metres.
    Width,
    /// The angle between a ray meant for a table point and the line from its origin to
    /// that point, degrees.
    RayAngle,
}

impl PayloadKind {
    pub fn name(self) -> &'static str {
        match self {
            PayloadKind::Table => "table point",
            PayloadKind::Object => "object ray miss",
            PayloadKind::Width => "pinch width",
            PayloadKind::RayAngle => "table-point ray angle",
        }
    }

    /// Unit of the deviation and the factor from the stored value to it.
    pub fn unit(self) -> (&'static str, f64) {
        match self {
            PayloadKind::RayAngle => ("deg", 1.0),
            _ => ("mm", 1000.0),
        }
    }
}

/// How far a measured payload is from the scripted one, in metres (`None` when the
/// token carries no comparable payload).
pub fn payload_deviation(
    expected: &Token,
    got: &Token,
    scene: &Scene,
) -> Option<(PayloadKind, f64)> {
    payload_deviations(expected, got, scene).into_iter().next()
}

/// Every deviation of a measured payload from the scripted one: the first as
/// [`payload_deviation`], then for a ray meant for a table point its angular error.
pub fn payload_deviations(expected: &Token, got: &Token, scene: &Scene) -> Vec<(PayloadKind, f64)> {
    let mut v: Vec<(PayloadKind, f64)> = payload_deviation_metres(expected, got, scene)
        .into_iter()
        .collect();
    if let (
        Payload::Deixis {
            deixis: Deixis::Table { x, y },
        },
        Payload::Deixis {
            deixis: Deixis::Ray { origin, direction },
        },
    ) = (&expected.payload, &got.payload)
    {
        let want = [x - origin[0], y - origin[1], scene.table.z - origin[2]];
        let c = (want[0] * direction[0] + want[1] * direction[1] + want[2] * direction[2])
            / (norm3(&want) * norm3(direction)).max(1e-12);
        v.push((
            PayloadKind::RayAngle,
            c.clamp(-1.0, 1.0).acos().to_degrees(),
        ));
    }
    v
}

fn payload_deviation_metres(
    expected: &Token,
    got: &Token,
    scene: &Scene,
) -> Option<(PayloadKind, f64)> {
    let z = scene.table.z;
    match (&expected.payload, &got.payload) {
        (Payload::Width { metres: a }, Payload::Width { metres: b }) => {
            Some((PayloadKind::Width, (a - b).abs()))
        }
        (
            Payload::Deixis {
                deixis: Deixis::Object { id },
            },
            Payload::Deixis {
                deixis: Deixis::Ray { origin, direction },
            },
        ) => {
            let o = scene.object(id)?;
            Some((PayloadKind::Object, ray_miss(origin, direction, o, z)))
        }
        (
            Payload::Deixis {
                deixis: Deixis::Table { x, y },
            },
            Payload::Deixis {
                deixis: Deixis::Ray { origin, direction },
            },
        ) => {
            let p = geometry::table_point(z, *origin, *direction)?;
            Some((
                PayloadKind::Table,
                ((p[0] - x).powi(2) + (p[1] - y).powi(2)).sqrt(),
            ))
        }
        (
            Payload::Deixis {
                deixis: Deixis::Table { x, y },
            },
            Payload::Deixis {
                deixis: Deixis::Table { x: gx, y: gy },
            },
        ) => Some((
            PayloadKind::Table,
            ((gx - x).powi(2) + (gy - y).powi(2)).sqrt(),
        )),
        _ => None,
    }
}

fn norm3(a: &[f64; 3]) -> f64 {
    geometry::dist3(*a, [0.0; 3])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        // A long thin bar turned 45° about z, and a cube.
        Scene::from_json(
            r#"{"format":"gesturec-scene","version":1,"table":{"z":0.0},
             "robot":{"base":[0.45,0.45,0.0],"reach":0.9},
             "objects":[
              {"id":"bar","label":"bar","center":[0.5,0.0,0.02],"size":[0.30,0.02,0.04],"yaw":0.7853981633974483},
              {"id":"cube","label":"cube","center":[0.2,0.3,0.02],"size":[0.04,0.04,0.04]}]}"#,
        )
        .unwrap()
    }

    fn tok(t: Terminal, p: Payload) -> Token {
        Token::with_payload(t, p, Default::default())
    }

    fn ray(origin: [f64; 3], direction: [f64; 3]) -> Payload {
        Payload::Deixis {
            deixis: Deixis::Ray { origin, direction },
        }
    }

    use crate::language::token::Terminal;

    #[test]
    fn widths_and_object_rays() {
        let (scene, tol) = (scene(), Tolerance::default());
        let e = tok(Terminal::Pinch, Payload::Width { metres: 0.04 });
        assert!(payload_mismatch(
            &e,
            &tok(Terminal::Pinch, Payload::Width { metres: 0.045 }),
            &scene,
            &tol
        )
        .is_none());
        assert!(payload_mismatch(
            &e,
            &tok(Terminal::Pinch, Payload::Width { metres: 0.07 }),
            &scene,
            &tol
        )
        .is_some());
        let e = tok(
            Terminal::Point,
            Payload::Deixis {
                deixis: Deixis::Object { id: "cube".into() },
            },
        );
        assert!(payload_mismatch(
            &e,
            &tok(Terminal::Point, ray([0.2, 0.3, 0.4], [0.0, 0.0, -1.0])),
            &scene,
            &tol
        )
        .is_none());
        assert!(payload_mismatch(
            &e,
            &tok(Terminal::Point, ray([0.2, 0.3, 0.4], [0.0, 0.0, 1.0])),
            &scene,
            &tol
        )
        .is_some());
    }

    #[test]
    fn near_misses_are_judged_against_the_rotated_box() {
        let (scene, tol) = (scene(), Tolerance::default());
        let e = tok(
            Terminal::Point,
            Payload::Deixis {
                deixis: Deixis::Object { id: "bar".into() },
            },
        );
        // Straight down at (0.6, 0.0): inside the bar's unrotated footprint, but the
        // turned bar is 6 cm away there, more than the tolerance.
        let got = tok(Terminal::Point, ray([0.6, 0.0, 0.4], [0.0, 0.0, -1.0]));
        let why = payload_mismatch(&e, &got, &scene, &tol).expect("a miss of the turned bar");
        assert!(why.contains("misses @bar by 0.06"), "{why}");
        let (kind, d) = payload_deviation(&e, &got, &scene).unwrap();
        assert_eq!(kind, PayloadKind::Object);
        assert!(
            (d - (0.1 * std::f64::consts::FRAC_1_SQRT_2 - 0.01)).abs() < 2e-3,
            "{d}"
        );
        // Down at a point on the turned diagonal: a hit.
        let on = tok(Terminal::Point, ray([0.6, 0.1, 0.4], [0.0, 0.0, -1.0]));
        assert!(payload_mismatch(&e, &on, &scene, &tol).is_none());
    }

    #[test]
    fn palms_over_a_rotated_object() {
        let (scene, tol) = (scene(), Tolerance::default());
        let e = tok(
            Terminal::Palm,
            Payload::Deixis {
                deixis: Deixis::Object { id: "bar".into() },
            },
        );
        let palm = |x, y| {
            tok(
                Terminal::Palm,
                Payload::Deixis {
                    deixis: Deixis::Table { x, y },
                },
            )
        };
        assert!(payload_mismatch(&e, &palm(0.6, 0.1), &scene, &tol).is_none());
        // (0.64, -0.12) is within the unrotated footprint's tolerance band but far from the turned bar.
        assert!(payload_mismatch(&e, &palm(0.64, -0.12), &scene, &tol).is_some());
    }
}
