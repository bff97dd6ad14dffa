//! Trajectory families and the robot that runs them.
//!
//! Takes: a shape family (`rectangle`, `triangle`, `cross`, `pickplace`,
//! `null`), its parameters (centre, width, height, thickness, speed) and the
//! passing of time. Gives: the end-effector position, the unit direction of
//! motion and the current path segment at any time, and the continuity rule
//! applied when the shape or a parameter changes (the new path starts from
//! its nearest point to the current position).
//! Must never: read forces, know about agents, or move the robot other than
//! along the contract's closed polylines at constant speed.
//!
//! Frame: x horizontal (right +), z vertical (up +); all lengths in metres.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// A point or vector in the trajectory plane, `[x, z]`.
pub type V2 = [f64; 2];

pub fn add(a: V2, b: V2) -> V2 {
    [a[0] + b[0], a[1] + b[1]]
}
pub fn sub(a: V2, b: V2) -> V2 {
    [a[0] - b[0], a[1] - b[1]]
}
pub fn scale(a: V2, k: f64) -> V2 {
    [a[0] * k, a[1] * k]
}
pub fn dot(a: V2, b: V2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
pub fn norm(a: V2) -> f64 {
    dot(a, a).sqrt()
}
/// Unit vector, or `None` for a (near-)zero vector.
pub fn unit(a: V2) -> Option<V2> {
    let n = norm(a);
    if n > 1e-12 && n.is_finite() {
        Some(scale(a, 1.0 / n))
    } else {
        None
    }
}

/// The trajectory families of the seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    Rectangle,
    Triangle,
    Cross,
    Pickplace,
    Null,
}

impl Shape {
    pub const ALL: [Shape; 5] = [
        Shape::Rectangle,
        Shape::Triangle,
        Shape::Cross,
        Shape::Pickplace,
        Shape::Null,
    ];
    pub fn name(self) -> &'static str {
        match self {
            Shape::Rectangle => "rectangle",
            Shape::Triangle => "triangle",
            Shape::Cross => "cross",
            Shape::Pickplace => "pickplace",
            Shape::Null => "null",
        }
    }
}

impl fmt::Display for Shape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Shape {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "rectangle" | "rect" => Ok(Shape::Rectangle),
            "triangle" | "tri" => Ok(Shape::Triangle),
            "cross" => Ok(Shape::Cross),
            "pickplace" | "pick-place" | "pick_and_place" => Ok(Shape::Pickplace),
            "null" | "pause" => Ok(Shape::Null),
            other => Err(format!(
                "unknown shape '{other}' (expected rectangle, triangle, cross, pickplace or null)"
            )),
        }
    }
}

/// Largest width, height or thickness (m), centre offset (m) and speed (m/s) accepted.
pub const MAX_SIZE: f64 = 100.0;
pub const MAX_CENTER: f64 = 1000.0;
pub const MAX_SPEED: f64 = 100.0;

/// The parameters every family shares (thickness only matters for the cross).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Params {
    pub center: V2,
    pub width: f64,
    pub height: f64,
    pub thickness: f64,
    /// Path speed in m/s.
    pub speed: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            center: [0.0, 0.0],
            width: 0.30,
            height: 0.20,
            thickness: 0.06,
            speed: 0.10,
        }
    }
}

impl Params {
    /// Checks the parameters make a drawable path of `shape` (the thickness
    /// must fit inside width and height only for the cross).
    pub fn validate_for(&self, shape: Shape) -> Result<(), String> {
        self.validate_common()?;
        if shape == Shape::Cross && self.thickness >= self.width.min(self.height) {
            return Err("the cross's thickness must be smaller than both width and height".into());
        }
        Ok(())
    }

    /// A thickness that fits this width and height (kept as is when it does).
    pub fn fitting_thickness(&self) -> f64 {
        let m = self.width.min(self.height);
        if self.thickness < m {
            self.thickness
        } else {
            0.5 * m
        }
    }

    /// Checks the parameters make a drawable path of every family.
    pub fn validate(&self) -> Result<(), String> {
        self.validate_for(Shape::Cross)
    }

    fn validate_common(&self) -> Result<(), String> {
        let finite = self.center[0].is_finite()
            && self.center[1].is_finite()
            && self.width.is_finite()
            && self.height.is_finite()
            && self.thickness.is_finite()
            && self.speed.is_finite();
        if !finite {
            return Err("parameters must be finite numbers".into());
        }
        if self.width <= 0.0
            || self.height <= 0.0
            || self.width > MAX_SIZE
            || self.height > MAX_SIZE
        {
            return Err(format!("width and height must be in (0, {MAX_SIZE}] m"));
        }
        if self.thickness <= 0.0 || self.thickness > MAX_SIZE {
            return Err(format!("thickness must be in (0, {MAX_SIZE}] m"));
        }
        if self.center[0].abs() > MAX_CENTER || self.center[1].abs() > MAX_CENTER {
            return Err(format!(
                "the centre must be within {MAX_CENTER} m of the origin"
            ));
        }
        if self.speed <= 0.0 || self.speed > MAX_SPEED {
            return Err(format!("speed must be in (0, {MAX_SPEED}] m/s"));
        }
        Ok(())
    }
}

/// Waypoints of a family relative to the centre, in the contract's order.
/// The polyline is closed: after the last waypoint the robot returns to the first.
pub fn relative_waypoints(shape: Shape, w: f64, h: f64, t: f64) -> Vec<V2> {
    let (a, b, c) = (w / 2.0, h / 2.0, t / 2.0);
    match shape {
        Shape::Rectangle => vec![[-a, -b], [a, -b], [a, b], [-a, b]],
        Shape::Triangle => vec![[-a, -b], [a, -b], [-a, b]],
        Shape::Cross => vec![
            [-c, -b],
            [c, -b],
            [c, -c],
            [a, -c],
            [a, c],
            [c, c],
            [c, b],
            [-c, b],
            [-c, c],
            [-a, c],
            [-a, -c],
            [-c, -c],
        ],
        // Out along three sides, then back along the same path.
        Shape::Pickplace => vec![[-a, -b], [-a, b], [a, b], [a, -b], [a, b], [-a, b]],
        Shape::Null => vec![[0.0, 0.0]],
    }
}

/// The distinct corners of a family (pick-and-place revisits its corners on the way back).
pub fn corners(shape: Shape, p: &Params) -> Vec<V2> {
    let rel = match shape {
        Shape::Pickplace => {
            let (a, b) = (p.width / 2.0, p.height / 2.0);
            vec![[-a, -b], [-a, b], [a, b], [a, -b]]
        }
        Shape::Null => Vec::new(),
        s => relative_waypoints(s, p.width, p.height, p.thickness),
    };
    rel.into_iter().map(|r| add(p.center, r)).collect()
}

/// A closed polyline with arc-length parametrisation.
#[derive(Debug, Clone)]
pub struct Path {
    pub shape: Shape,
    pub params: Params,
    pub points: Vec<V2>,
    /// cum[i] = arc length at points[i]; cum[n] = total length.
    cum: Vec<f64>,
    /// Orientation of the loop (+1 counter-clockwise, -1 clockwise, 0 none).
    orientation: f64,
}

/// Where the robot is on its path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub pos: V2,
    /// Unit direction of motion, `[0,0]` when holding still.
    pub dir: V2,
    /// Index of the segment the robot is on (0 for null).
    pub segment: usize,
}

impl Path {
    pub fn new(shape: Shape, params: Params) -> Path {
        let points: Vec<V2> =
            relative_waypoints(shape, params.width, params.height, params.thickness)
                .into_iter()
                .map(|r| add(params.center, r))
                .collect();
        let n = points.len();
        let mut cum = Vec::with_capacity(n + 1);
        let mut acc = 0.0;
        cum.push(0.0);
        for i in 0..n {
            let a = points[i];
            let b = points[(i + 1) % n];
            acc += norm(sub(b, a));
            cum.push(acc);
        }
        let mut area2 = 0.0;
        for i in 0..n {
            let a = points[i];
            let b = points[(i + 1) % n];
            area2 += a[0] * b[1] - b[0] * a[1];
        }
        let orientation = if area2 > 1e-12 {
            1.0
        } else if area2 < -1e-12 {
            -1.0
        } else {
            0.0
        };
        Path {
            shape,
            params,
            points,
            cum,
            orientation,
        }
    }

    pub fn length(&self) -> f64 {
        self.cum.last().copied().unwrap_or(0.0)
    }

    pub fn segments(&self) -> usize {
        self.points.len()
    }

    /// Segment endpoints.
    pub fn segment(&self, i: usize) -> (V2, V2) {
        let n = self.points.len();
        (self.points[i % n], self.points[(i + 1) % n])
    }

    /// Arc length at the start of segment `i`.
    pub fn segment_start(&self, i: usize) -> f64 {
        self.cum[i % self.points.len()]
    }

    /// Wraps an arc length into [0, L).
    pub fn wrap(&self, s: f64) -> f64 {
        let l = self.length();
        if l <= 0.0 || !s.is_finite() {
            return 0.0;
        }
        let r = s.rem_euclid(l);
        if r >= l {
            0.0
        } else {
            r
        }
    }

    /// Position, direction and segment at arc length `s`.
    pub fn pose(&self, s: f64) -> Pose {
        let l = self.length();
        if l <= 0.0 {
            return Pose {
                pos: self.points.first().copied().unwrap_or(self.params.center),
                dir: [0.0, 0.0],
                segment: 0,
            };
        }
        let s = self.wrap(s);
        let n = self.points.len();
        // last segment whose start <= s
        let mut i = match self.cum[..n].binary_search_by(|c| c.total_cmp(&s)) {
            Ok(i) => i,
            Err(i) => i.saturating_sub(1),
        };
        // skip zero-length segments
        while i + 1 < n && self.cum[i + 1] - self.cum[i] <= 0.0 {
            i += 1;
        }
        let (a, b) = self.segment(i);
        let seg_len = self.cum[i + 1] - self.cum[i];
        let u = if seg_len > 0.0 {
            (s - self.cum[i]) / seg_len
        } else {
            0.0
        };
        let dir = unit(sub(b, a)).unwrap_or([0.0, 0.0]);
        Pose {
            pos: add(a, scale(sub(b, a), u.clamp(0.0, 1.0))),
            dir,
            segment: i,
        }
    }

    /// Arc length of the point of this path nearest to `p` (first one in path
    /// order on ties), and its distance.
    pub fn nearest(&self, p: V2) -> (f64, f64) {
        let n = self.points.len();
        if self.length() <= 0.0 {
            return (0.0, norm(sub(p, self.params.center)));
        }
        let mut best = (0.0, f64::INFINITY);
        for i in 0..n {
            let (a, b) = self.segment(i);
            let ab = sub(b, a);
            let l2 = dot(ab, ab);
            let u = if l2 > 0.0 {
                (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let q = add(a, scale(ab, u));
            let d = norm(sub(p, q));
            if d < best.1 - 1e-12 {
                best = (self.cum[i] + u * l2.sqrt(), d);
            }
        }
        (self.wrap(best.0), best.1)
    }

    /// Outward unit normal of segment `i`: away from the centre when the
    /// segment's midpoint is clearly off-centre, otherwise from the loop's
    /// orientation (this settles the triangle's hypotenuse, which passes
    /// through the centre). `None` for the null path.
    pub fn outward_normal(&self, i: usize) -> Option<V2> {
        if self.length() <= 0.0 {
            return None;
        }
        let (a, b) = self.segment(i);
        let d = unit(sub(b, a))?;
        let left = [-d[1], d[0]];
        let mid = scale(add(a, b), 0.5);
        let off = sub(mid, self.params.center);
        let size = self.params.width.min(self.params.height);
        let side = dot(left, off);
        if side.abs() > 0.05 * size {
            return Some(if side > 0.0 { left } else { scale(left, -1.0) });
        }
        // CCW loop: the outside is on the right of the direction of travel.
        if self.orientation >= 0.0 {
            Some(scale(left, -1.0))
        } else {
            Some(left)
        }
    }
}

/// A change the robot went through, with where the old and new paths met.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rejoin {
    /// Distance between the position on the old path and the start point on the new one.
    pub gap: f64,
}

/// The robot: a path plus an arc position advancing at constant speed.
#[derive(Debug, Clone)]
pub struct Robot {
    path: Path,
    s: f64,
    t: f64,
}

impl Robot {
    /// Starts at the first waypoint at time 0.
    pub fn new(shape: Shape, params: Params) -> Robot {
        Robot {
            path: Path::new(shape, params),
            s: 0.0,
            t: 0.0,
        }
    }
    pub fn shape(&self) -> Shape {
        self.path.shape
    }
    pub fn params(&self) -> &Params {
        &self.path.params
    }
    pub fn path(&self) -> &Path {
        &self.path
    }
    pub fn time(&self) -> f64 {
        self.t
    }
    pub fn arc(&self) -> f64 {
        self.s
    }
    pub fn pose(&self) -> Pose {
        self.path.pose(self.s)
    }
    /// Moves along the path up to time `t` (never backwards).
    pub fn advance_to(&mut self, t: f64) {
        if t.is_finite() && t > self.t {
            let ds = self.path.params.speed * (t - self.t);
            self.s = self.path.wrap(self.s + ds);
            self.t = t;
        }
    }
    /// Pose the robot will have at time `t >= now` if nothing changes.
    pub fn predict(&self, t: f64) -> Pose {
        let dt = (t - self.t).max(0.0);
        self.path.pose(self.s + self.path.params.speed * dt)
    }
    /// Switches to a new shape and/or parameters. The new path starts at its
    /// point nearest to the current position and is followed in its own
    /// forward direction.
    pub fn change(&mut self, shape: Shape, params: Params) -> Rejoin {
        let here = self.pose().pos;
        let path = Path::new(shape, params);
        let (s, gap) = path.nearest(here);
        self.path = path;
        self.s = s;
        Rejoin { gap }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> Params {
        Params::default()
    }

    #[test]
    fn rectangle_waypoints_and_motion() {
        let r = Robot::new(Shape::Rectangle, p());
        assert_eq!(r.pose().pos, [-0.15, -0.1]);
        let path = r.path();
        assert!((path.length() - 1.0).abs() < 1e-12);
        // after 1 s at 0.1 m/s: 0.1 m along the bottom, moving right
        let q = r.predict(1.0);
        assert!((q.pos[0] - -0.05).abs() < 1e-9 && (q.pos[1] + 0.1).abs() < 1e-9);
        assert_eq!(q.dir, [1.0, 0.0]);
        // 4 s: at (0.15,-0.1) corner, moving up afterwards
        let q = r.predict(3.5);
        assert!((q.pos[0] - 0.15).abs() < 1e-9 && (q.pos[1] + 0.05).abs() < 1e-9);
        assert_eq!(q.dir, [0.0, 1.0]);
    }

    #[test]
    fn triangle_hypotenuse_direction_and_normal() {
        let path = Path::new(Shape::Triangle, p());
        let q = path.pose(0.3 + 0.05);
        assert_eq!(q.segment, 1);
        assert!(q.dir[0] < 0.0 && q.dir[1] > 0.0);
        let n = path.outward_normal(1).unwrap();
        assert!(
            n[0] > 0.0 && n[1] > 0.0,
            "hypotenuse normal points top-right: {n:?}"
        );
        let n0 = path.outward_normal(0).unwrap();
        assert!((n0[1] + 1.0).abs() < 1e-9);
    }

    #[test]
    fn cross_and_pickplace_lengths() {
        let c = Path::new(Shape::Cross, p());
        // perimeter of a plus: 2*(w+h) + ... = 2w + 2h for the outline of a plus
        assert!((c.length() - 2.0 * (0.3 + 0.2)).abs() < 1e-9);
        let pp = Path::new(Shape::Pickplace, p());
        assert!((pp.length() - 2.0 * (0.2 + 0.3 + 0.2)).abs() < 1e-9);
        let n = pp.outward_normal(0).unwrap();
        assert!(n[0] < 0.0, "pickplace left side normal points left");
        let n = pp.outward_normal(3).unwrap();
        assert!(
            n[0] > 0.0,
            "pickplace return right side normal points right"
        );
    }

    #[test]
    fn change_starts_at_nearest_point() {
        let mut r = Robot::new(Shape::Triangle, p());
        // on the hypotenuse, a quarter of the way from bottom-right
        let hyp = (0.3f64.powi(2) + 0.2f64.powi(2)).sqrt();
        r.advance_to((0.3 + 0.25 * hyp) / 0.1);
        let here = r.pose().pos;
        let j = r.change(Shape::Rectangle, p());
        let now = r.pose().pos;
        assert!((norm(sub(here, now)) - j.gap).abs() < 1e-9);
        assert!(
            (now[1] + 0.1).abs() < 1e-9,
            "joins the bottom side: {now:?}"
        );
        // same shape, wider: continuous up to the width change
        let j = r.change(Shape::Rectangle, Params { width: 0.4, ..p() });
        assert!(j.gap < 1e-9);
    }

    #[test]
    fn null_holds_still_at_centre() {
        let mut r = Robot::new(
            Shape::Null,
            Params {
                center: [0.1, 0.2],
                ..p()
            },
        );
        r.advance_to(5.0);
        assert_eq!(r.pose().pos, [0.1, 0.2]);
        assert_eq!(r.pose().dir, [0.0, 0.0]);
        let j = r.change(
            Shape::Rectangle,
            Params {
                center: [0.1, 0.2],
                ..p()
            },
        );
        assert!((j.gap - 0.1).abs() < 1e-9);
    }

    #[test]
    fn params_validation() {
        assert!(p().validate().is_ok());
        assert!(Params { width: -1.0, ..p() }.validate().is_err());
        assert!(Params {
            thickness: 0.5,
            ..p()
        }
        .validate()
        .is_err());
        assert!(Params {
            speed: f64::NAN,
            ..p()
        }
        .validate()
        .is_err());
        let flat = Params {
            height: 0.05,
            ..p()
        };
        assert!(flat.validate_for(Shape::Rectangle).is_ok());
        assert!(flat.validate_for(Shape::Cross).is_err());
        assert_eq!(flat.fitting_thickness(), 0.025);
    }
}
