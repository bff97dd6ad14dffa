//! The world as a program leaves it: where every object stands after the moves
//! so far, and the one implementation of the robot's rules on it.
//!
//! Takes: a validated [`Scene`] (the start), then picks and places.
//! Gives: [`World`]: "pick the topmost object at (x, y)", "place on what is under
//! the footprint", the covered / reach / on-itself failures ([`MoveError`]) and
//! the conditions ([`Test`] on a [`Who`]). The simulator runs a program with
//! it; the checker (`semantics`) walks a program with it over every path it
//! follows, so both agree on what each step does.
//! Must never: know about gestures or programs (the callers map their steps to
//! [`Take`] and [`Target`]), report diagnostics, or answer differently from the
//! plain scans of [`geometry`] (large scenes use a grid of the footprints only
//! to pick the candidates those scans would find).

use crate::world::geometry::{self, dist3};
use crate::world::scene::{Object, Scene};
use std::collections::HashMap;
use std::rc::Rc;

/// Scenes with more objects than this get a grid of the footprints.
const GRID_MIN: usize = 64;
/// An object whose footprint covers more grid cells than this is always a candidate.
const MAX_CELLS: i64 = 256;

/// What a pick takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Take {
    /// The topmost object whose footprint contains this table point.
    At([f64; 2]),
    /// This object, wherever it stands.
    Object(usize),
}

/// Where a place puts the held object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// Centred above this table point.
    At([f64; 2]),
    /// On top of this object, wherever it stands.
    On(usize),
}

/// Why a move cannot run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MoveError {
    /// Nothing stands at the pick's table point.
    NothingAt([f64; 2]),
    /// `object` has `by` resting on it.
    Covered { object: usize, by: usize },
    /// The object's top centre is `distance` from the base, beyond the reach.
    PickOutOfReach { object: usize, distance: f64 },
    /// The target object is the held one.
    OnItself { object: usize },
    /// The target point, at the height it would be set down on, is `distance` from the base.
    PlaceOutOfReach {
        object: usize,
        target: [f64; 2],
        distance: f64,
    },
}

/// One move that ran.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moved {
    pub object: usize,
    pub from: [f64; 3],
    pub to: [f64; 3],
    /// The object it was set down on (None: the table).
    pub on: Option<usize>,
}

/// A condition's test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Test {
    Present,
    Absent,
    WidthWithin { min: f64, max: f64 },
}

/// What a condition is about.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Who {
    /// The topmost object whose footprint contains this table point.
    At([f64; 2]),
    /// A for-each element and the table point where it stood when its iteration began.
    Element { object: usize, home: [f64; 2] },
}

/// The footprints in cells of a uniform grid (large scenes only).
#[derive(Clone, Debug)]
struct Grid {
    cell: f64,
    cells: HashMap<(i64, i64), Vec<usize>>,
    /// Objects too large for the cells: always candidates.
    big: Vec<usize>,
    /// At least the highest top of any object and of the table (never lowered).
    high_top: f64,
}

impl Grid {
    /// How many cells the rectangle spans (in f64: no overflow).
    fn span(&self, b: [f64; 4]) -> f64 {
        ((b[2] - b[0]) / self.cell + 2.0) * ((b[3] - b[1]) / self.cell + 2.0)
    }

    fn range(&self, b: [f64; 4]) -> Option<(i64, i64, i64, i64)> {
        let span = self.span(b);
        if span.is_nan() || span > MAX_CELLS as f64 {
            return None;
        }
        let c = |v: f64| (v / self.cell).floor() as i64;
        Some((c(b[0]), c(b[1]), c(b[2]), c(b[3])))
    }

    fn insert(&mut self, i: usize, o: &Object) {
        self.high_top = self.high_top.max(geometry::top(o));
        match self.range(geometry::footprint_bounds(o)) {
            Some((x0, y0, x1, y1)) => {
                for x in x0..=x1 {
                    for y in y0..=y1 {
                        self.cells.entry((x, y)).or_default().push(i);
                    }
                }
            }
            None => self.big.push(i),
        }
    }

    fn remove(&mut self, i: usize, o: &Object) {
        match self.range(geometry::footprint_bounds(o)) {
            Some((x0, y0, x1, y1)) => {
                for x in x0..=x1 {
                    for y in y0..=y1 {
                        if let Some(v) = self.cells.get_mut(&(x, y)) {
                            v.retain(|&j| j != i);
                        }
                    }
                }
            }
            None => self.big.retain(|&j| j != i),
        }
    }

    /// The objects whose footprint may overlap the rectangle, ascending.
    fn candidates(&self, b: [f64; 4]) -> Vec<usize> {
        let mut out = self.big.clone();
        let Some((x0, y0, x1, y1)) = (self.span(b) <= (4 * MAX_CELLS) as f64).then(|| {
            let c = |v: f64| (v / self.cell).floor() as i64;
            (c(b[0]), c(b[1]), c(b[2]), c(b[3]))
        }) else {
            // A huge query rectangle: every object.
            let mut all: Vec<usize> = self.cells.values().flatten().copied().collect();
            all.extend(&self.big);
            all.sort_unstable();
            all.dedup();
            return all;
        };
        for x in x0..=x1 {
            for y in y0..=y1 {
                if let Some(v) = self.cells.get(&(x, y)) {
                    out.extend(v);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// The objects where a program has left them.
#[derive(Clone, Debug)]
pub struct World {
    objects: Vec<Object>,
    table_z: f64,
    base: [f64; 3],
    reach: f64,
    ids: Rc<HashMap<String, usize>>,
    grid: Option<Grid>,
    /// A hash of every object's position, kept up to date by each move.
    fingerprint: u64,
}

fn spot_hash(i: usize, c: [f64; 3]) -> u64 {
    // FNV-1a over the index and the coordinates' bits, then a finaliser.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for w in [i as u64, c[0].to_bits(), c[1].to_bits(), c[2].to_bits()] {
        for b in w.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x100_0000_01b3);
        }
    }
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^ (h >> 33)
}

impl PartialEq for World {
    fn eq(&self, other: &World) -> bool {
        self.fingerprint == other.fingerprint
            && self
                .objects
                .iter()
                .zip(&other.objects)
                .all(|(a, b)| a.center == b.center)
    }
}

impl World {
    /// The scene as it is before the program runs.
    pub fn new(scene: &Scene) -> World {
        let ids: HashMap<String, usize> = scene
            .objects
            .iter()
            .enumerate()
            .rev()
            .map(|(i, o)| (o.id.clone(), i))
            .collect();
        let grid = (scene.objects.len() > GRID_MIN).then(|| {
            let mut sizes: Vec<f64> = scene
                .objects
                .iter()
                .map(|o| {
                    let b = geometry::footprint_bounds(o);
                    (b[2] - b[0]).max(b[3] - b[1])
                })
                .collect();
            sizes.sort_by(f64::total_cmp);
            let cell = sizes[sizes.len() / 2].clamp(0.005, 1.0);
            let mut g = Grid {
                cell,
                cells: HashMap::new(),
                big: vec![],
                high_top: scene.table.z,
            };
            for (i, o) in scene.objects.iter().enumerate() {
                g.insert(i, o);
            }
            g
        });
        let fingerprint = scene
            .objects
            .iter()
            .enumerate()
            .fold(0, |h, (i, o)| h ^ spot_hash(i, o.center));
        World {
            objects: scene.objects.clone(),
            table_z: scene.table.z,
            base: scene.robot.base,
            reach: scene.robot.reach,
            ids: Rc::new(ids),
            grid,
            fingerprint,
        }
    }

    /// A hash of every object's position (equal worlds have equal fingerprints).
    pub fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    /// The objects, in scene order, where they stand now.
    pub fn objects(&self) -> &[Object] {
        &self.objects
    }

    /// How far the robot reaches from its base, metres.
    pub fn reach(&self) -> f64 {
        self.reach
    }

    /// The robot's base.
    pub fn base(&self) -> [f64; 3] {
        self.base
    }

    /// The table's height.
    pub fn table_z(&self) -> f64 {
        self.table_z
    }

    /// The index of the object with this id.
    pub fn index_of(&self, id: &str) -> Option<usize> {
        self.ids.get(id).copied()
    }

    /// The table point under the object's centre now.
    pub fn spot(&self, i: usize) -> [f64; 2] {
        let c = self.objects[i].center;
        [c[0], c[1]]
    }

    /// The scene with the objects where they stand now.
    pub fn to_scene(&self, start: &Scene) -> Scene {
        Scene {
            objects: self.objects.clone(),
            ..start.clone()
        }
    }

    /// The topmost object whose footprint contains (x, y), not counting `skip`.
    pub fn topmost_at(&self, x: f64, y: f64, skip: Option<usize>) -> Option<usize> {
        match &self.grid {
            None => geometry::topmost_at(&self.objects, x, y, skip),
            Some(g) => geometry::topmost_among(
                &self.objects,
                g.candidates([x, y, x, y]),
                x,
                y,
                g.high_top.max(0.0) + 1.0,
                skip,
            ),
        }
    }

    /// The first object (in scene order) that rests on object `i`.
    pub fn covered_by(&self, i: usize) -> Option<usize> {
        match &self.grid {
            None => geometry::resting_on(&self.objects, i).first().copied(),
            Some(g) => {
                let m = geometry::TOUCH + 1e-3;
                let b = geometry::footprint_bounds(&self.objects[i]);
                geometry::resting_on_among(
                    &self.objects,
                    g.candidates([b[0] - m, b[1] - m, b[2] + m, b[3] + m]),
                    i,
                )
                .first()
                .copied()
            }
        }
    }

    /// Where object `i` comes to rest when set down centred above (x, y): the
    /// z of its centre and what it lands on (None: the table).
    pub fn landing(&self, i: usize, x: f64, y: f64) -> (f64, Option<usize>) {
        let o = &self.objects[i];
        match &self.grid {
            None => geometry::landing(&self.objects, o, x, y, self.table_z, Some(i)),
            Some(g) => {
                let b = geometry::footprint_bounds(o);
                let (dx, dy) = (x - o.center[0], y - o.center[1]);
                let cand = g.candidates([
                    b[0] + dx - 1e-3,
                    b[1] + dy - 1e-3,
                    b[2] + dx + 1e-3,
                    b[3] + dy + 1e-3,
                ]);
                geometry::landing_among(
                    &self.objects,
                    cand,
                    o,
                    x,
                    y,
                    self.table_z,
                    g.high_top.max(self.table_z),
                    Some(i),
                )
            }
        }
    }

    /// The height of the surface under (x, y) for an object set down there
    /// (the top of the topmost object there, else the table), not counting `skip`.
    pub fn surface_at(&self, x: f64, y: f64, skip: Option<usize>) -> f64 {
        self.topmost_at(x, y, skip)
            .map(|i| geometry::top(&self.objects[i]))
            .unwrap_or(self.table_z)
    }

    /// Whether the conditions all hold for the subject (no conditions: true).
    pub fn holds(&self, tests: &[Test], who: Who) -> bool {
        let (obj, present, element) = match who {
            Who::At([x, y]) => {
                let i = self.topmost_at(x, y, None);
                (i, i.is_some(), false)
            }
            Who::Element { object, home } => (
                Some(object),
                geometry::footprint_contains(&self.objects[object], home[0], home[1]),
                true,
            ),
        };
        tests.iter().all(|t| match *t {
            Test::Present => present,
            Test::Absent => !present,
            Test::WidthWithin { min, max } => {
                (element || present)
                    && obj.is_some_and(|i| {
                        let w = geometry::width(&self.objects[i]);
                        w >= min - 1e-9 && w <= max + 1e-9
                    })
            }
        })
    }

    /// Which object a pick takes, or why it cannot (nothing there, covered,
    /// out of reach), without moving it.
    pub fn take(&self, take: Take) -> Result<usize, MoveError> {
        let i = match take {
            Take::At([x, y]) => self
                .topmost_at(x, y, None)
                .ok_or(MoveError::NothingAt([x, y]))?,
            Take::Object(i) => i,
        };
        if let Some(by) = self.covered_by(i) {
            return Err(MoveError::Covered { object: i, by });
        }
        let o = &self.objects[i];
        let distance = dist3(self.base, [o.center[0], o.center[1], geometry::top(o)]);
        if distance > self.reach {
            return Err(MoveError::PickOutOfReach {
                object: i,
                distance,
            });
        }
        Ok(i)
    }

    /// Runs one move: takes the object (see [`World::take`]) and sets it down,
    /// orientation kept, centred above the target on whatever is under its
    /// footprint; fails when the target is the held object or out of reach.
    pub fn apply(&mut self, take: Take, target: Target) -> Result<Moved, MoveError> {
        let i = self.take(take)?;
        let [x, y] = match target {
            Target::At(p) => p,
            Target::On(j) if j == i => return Err(MoveError::OnItself { object: i }),
            Target::On(j) => self.spot(j),
        };
        let (z, on) = self.landing(i, x, y);
        let o = &self.objects[i];
        let surface = z - geometry::half_height(o);
        let distance = dist3(self.base, [x, y, surface]);
        if distance > self.reach {
            return Err(MoveError::PlaceOutOfReach {
                object: i,
                target: [x, y],
                distance,
            });
        }
        let from = o.center;
        let to = [x, y, (z * 1e6).round() / 1e6];
        self.set_center(i, to);
        Ok(Moved {
            object: i,
            from,
            to,
            on,
        })
    }

    fn set_center(&mut self, i: usize, to: [f64; 3]) {
        let old = self.objects[i].center;
        if let Some(g) = &mut self.grid {
            g.remove(i, &self.objects[i]);
        }
        self.objects[i].center = to;
        if let Some(g) = &mut self.grid {
            g.insert(i, &self.objects[i]);
        }
        self.fingerprint ^= spot_hash(i, old) ^ spot_hash(i, to);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(n: usize) -> Scene {
        // n thin discs in a row of piles of 3, plus a box
        let mut objs = vec![];
        for i in 0..n {
            let (col, lvl) = (i / 3, i % 3);
            objs.push(format!(
                r#"{{"id":"d{i}","center":[{},{},{}],"size":[0.03,0.03,0.01],"yaw":{}}}"#,
                0.1 + 0.04 * (col % 10) as f64,
                -0.3 + 0.04 * (col / 10) as f64,
                0.005 + 0.01 * lvl as f64,
                0.1 * (i % 5) as f64
            ));
        }
        Scene::from_json(&format!(r#"{{"format":"gesturec-scene","version":1,"robot":{{"base":[0,0,0],"reach":0.9}},"objects":[{}]}}"#, objs.join(","))).unwrap()
    }

    #[test]
    fn the_grid_answers_as_the_plain_scans() {
        let s = scene(150);
        let mut w = World::new(&s);
        assert!(w.grid.is_some());
        let mut plain = s.objects.clone();
        for k in 0..60usize {
            let (x, y) = (
                0.1 + 0.013 * (k % 29) as f64,
                -0.3 + 0.011 * (k % 37) as f64,
            );
            assert_eq!(
                w.topmost_at(x, y, None),
                geometry::topmost_at(&plain, x, y, None),
                "topmost at ({x}, {y})"
            );
            let i = (k * 7) % plain.len();
            assert_eq!(
                w.covered_by(i),
                geometry::resting_on(&plain, i).first().copied()
            );
            let (z, on) = w.landing(i, x, y);
            let (pz, pon) = geometry::landing(&plain, &plain[i], x, y, 0.0, Some(i));
            assert_eq!(on, pon);
            assert!((z - pz).abs() < 1e-9);
            if let Ok(m) = w.apply(Take::Object(i), Target::At([x, y])) {
                plain[i].center = m.to;
            }
            assert_eq!(w.objects(), &plain[..]);
        }
    }

    #[test]
    fn picks_take_the_top_and_fail_as_the_robot_would() {
        let s = scene(3);
        let mut w = World::new(&s);
        assert_eq!(w.take(Take::At([0.1, -0.3])), Ok(2));
        assert_eq!(
            w.take(Take::Object(0)),
            Err(MoveError::Covered { object: 0, by: 1 })
        );
        assert_eq!(
            w.take(Take::At([0.5, 0.5])),
            Err(MoveError::NothingAt([0.5, 0.5]))
        );
        assert_eq!(
            w.apply(Take::At([0.1, -0.3]), Target::On(2)),
            Err(MoveError::OnItself { object: 2 })
        );
        let m = w
            .apply(Take::At([0.1, -0.3]), Target::At([0.3, 0.2]))
            .unwrap();
        assert_eq!((m.object, m.on, m.to), (2, None, [0.3, 0.2, 0.005]));
        assert!(w.holds(&[Test::Present], Who::At([0.3, 0.2])));
        assert!(w.holds(
            &[Test::Absent],
            Who::Element {
                object: 2,
                home: [0.1, -0.3]
            }
        ));
        assert!(matches!(
            w.apply(Take::At([0.3, 0.2]), Target::At([0.95, 0.0])),
            Err(MoveError::PlaceOutOfReach { .. })
        ));
        let before = World::new(&s);
        assert!(w != before);
        w.apply(Take::At([0.3, 0.2]), Target::At([0.1, -0.3]))
            .unwrap();
        assert!(w == before, "the same positions again: the same world");
    }
}
