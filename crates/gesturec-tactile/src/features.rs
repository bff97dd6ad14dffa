//! Gesture state ("gestural words"): the context features attached to a nudge.
//!
//! Takes: a nudge's mean in-plane force, peak, duration, and where the robot
//! was (position, direction of motion, segment of the current path).
//! Gives: the seed's state information as named values: raw numbers (`fx`,
//! `fz`, `magnitude`, `peak`, `duration`, `quadrant`, `corner_distance`) and
//! fuzzy memberships in [0, 1] (`perp_vert`, `perp_vel`, `points_out`,
//! `corner`, quadrants `q1`..`q4`, ... see [`MEMBERSHIPS`] and docs/tactile.md).
//! Must never: decide what a gesture means (that is the interpretation
//! agents' job) or look at any agent.

use crate::diag::{num, Code, Invalid, JsonPath};
use crate::fuzzy::{ramp, ramp_down};
use crate::trajectory::{dot, norm, sub, unit, Path, Pose, Shape, V2};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Every membership name a fuzzy model may use (plus the blackboard sensor `confusion`).
pub const MEMBERSHIPS: &[&str] = &[
    "strong",
    "long",
    "perp_vert",
    "vertical",
    "diagonal",
    "main_diag",
    "anti_diag",
    "perp_vel",
    "along_vel",
    "against_vel",
    "points_out",
    "points_in",
    "outward",
    "inward",
    "corner",
    "oblique_side",
    "q1",
    "q2",
    "q3",
    "q4",
    "left",
    "right",
    "top",
    "bottom",
    "near_axis",
    "axis_away",
    "axis_toward",
    "paused",
    "is_cross",
];

/// Tunable breakpoints of the memberships (angles in degrees, lengths as
/// fractions of min(width, height)).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default)]
pub struct FeatureConfig {
    /// `strong`: ramp over the peak force (N).
    pub strong: [f64; 2],
    /// `long`: ramp over the nudge duration (s).
    pub long: [f64; 2],
    /// `perp_vert` is 1 when the force is within the first angle of horizontal, 0 beyond the second
    /// (`vertical` likewise from the vertical).
    pub perp_vert_deg: [f64; 2],
    /// `diagonal` is 0 within the first angle of horizontal or vertical, 1 beyond the second.
    pub diagonal_deg: [f64; 2],
    /// Angle tolerance from a shape diagonal for `main_diag` / `anti_diag`.
    pub diag_deg: [f64; 2],
    /// `perp_vel`: |angle(force, velocity) - 90°| full up to the first, none beyond the second.
    pub perp_vel_deg: [f64; 2],
    /// `along_vel`: angle(force, velocity) full up to the first, none beyond the second.
    pub along_vel_deg: [f64; 2],
    /// `points_out` / `points_in`: ramp over the cosine with the radial direction.
    pub out_cos: [f64; 2],
    /// `outward` / `inward`: ramp over the cosine with the side's outward normal.
    pub normal_cos: [f64; 2],
    /// `corner`: full within the first fraction of min(w,h) from a corner, none beyond the second.
    pub corner_frac: [f64; 2],
}

impl Default for FeatureConfig {
    fn default() -> Self {
        FeatureConfig {
            strong: [4.0, 10.0],
            long: [1.3, 1.9],
            perp_vert_deg: [18.0, 35.0],
            diagonal_deg: [12.0, 25.0],
            diag_deg: [20.0, 35.0],
            perp_vel_deg: [25.0, 50.0],
            along_vel_deg: [35.0, 60.0],
            out_cos: [0.3, 0.75],
            normal_cos: [0.2, 0.6],
            corner_frac: [0.18, 0.4],
        }
    }
}

impl FeatureConfig {
    /// Checks every breakpoint pair is finite and ordered (`path` locates the settings).
    pub fn validate(&self, path: &JsonPath) -> Result<(), Invalid> {
        let pairs = [
            ("strong", self.strong),
            ("long", self.long),
            ("perp_vert_deg", self.perp_vert_deg),
            ("diagonal_deg", self.diagonal_deg),
            ("diag_deg", self.diag_deg),
            ("perp_vel_deg", self.perp_vel_deg),
            ("along_vel_deg", self.along_vel_deg),
            ("out_cos", self.out_cos),
            ("normal_cos", self.normal_cos),
            ("corner_frac", self.corner_frac),
        ];
        for (key, [lo, hi]) in pairs {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi && lo.abs() <= 1e5 && hi.abs() <= 1e5)
            {
                return Err(Invalid::new(
                    Code::BadValue,
                    &path.clone().key(key),
                    format!(
                        "breakpoints [{}, {}] must be finite, within 100000, and in rising order",
                        num(lo),
                        num(hi)
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Where and how the robot was when the nudge happened.
#[derive(Debug, Clone, Copy)]
pub struct Situation<'a> {
    pub path: &'a Path,
    pub pose: Pose,
}

/// The raw measurements of one impulse.
#[derive(Debug, Clone, Copy)]
pub struct Impulse {
    /// Mean in-plane force over the impulse.
    pub force: V2,
    pub peak: f64,
    pub duration: f64,
}

/// Angle between two directions in degrees, 0..=180.
fn angle_deg(a: V2, b: V2) -> Option<f64> {
    let (ua, ub) = (unit(a)?, unit(b)?);
    Some(dot(ua, ub).clamp(-1.0, 1.0).acos().to_degrees())
}

/// Angle between the *lines* through two directions, 0..=90.
fn line_angle_deg(a: V2, b: V2) -> Option<f64> {
    let g = angle_deg(a, b)?;
    Some(if g > 90.0 { 180.0 - g } else { g })
}

/// Computes all features of an impulse in its situation.
pub fn compute(imp: &Impulse, sit: &Situation, cfg: &FeatureConfig) -> BTreeMap<String, f64> {
    let mut m = BTreeMap::new();
    let f = imp.force;
    let mag = norm(f);
    let p = &sit.path.params;
    let c = p.center;
    let (hw, hh) = (p.width / 2.0, p.height / 2.0);
    let size = p.width.min(p.height);
    let pos = sit.pose.pos;
    let rel = sub(pos, c);
    let paused = sit.path.shape == Shape::Null || norm(sit.pose.dir) < 0.5;
    let mut put = |k: &str, v: f64| {
        m.insert(k.to_string(), if v.is_finite() { v } else { 0.0 });
    };

    put("fx", f[0]);
    put("fz", f[1]);
    put("magnitude", mag);
    put("peak", imp.peak);
    put("duration", imp.duration);
    put("strong", ramp(imp.peak, cfg.strong[0], cfg.strong[1]));
    put("long", ramp(imp.duration, cfg.long[0], cfg.long[1]));

    // direction of the force relative to the vertical and the shape's diagonals
    let from_horizontal = line_angle_deg(f, [1.0, 0.0]).unwrap_or(45.0);
    let perp_vert = ramp_down(from_horizontal, cfg.perp_vert_deg[0], cfg.perp_vert_deg[1]);
    let vertical = ramp_down(
        90.0 - from_horizontal,
        cfg.perp_vert_deg[0],
        cfg.perp_vert_deg[1],
    );
    put("perp_vert", perp_vert);
    put("vertical", vertical);
    let main = line_angle_deg(f, [p.width, p.height]).unwrap_or(90.0);
    let anti = line_angle_deg(f, [-p.width, p.height]).unwrap_or(90.0);
    let main_diag = ramp_down(main, cfg.diag_deg[0], cfg.diag_deg[1]);
    let anti_diag = ramp_down(anti, cfg.diag_deg[0], cfg.diag_deg[1]);
    put("main_diag", main_diag);
    put("anti_diag", anti_diag);
    // neither horizontal nor vertical (the same idea as NOT perp_vert AND NOT
    // vertical, with its own, tighter breakpoints)
    put(
        "diagonal",
        ramp(from_horizontal, cfg.diagonal_deg[0], cfg.diagonal_deg[1]).min(ramp(
            90.0 - from_horizontal,
            cfg.diagonal_deg[0],
            cfg.diagonal_deg[1],
        )),
    );

    // relation to the robot's velocity
    let (perp_vel, along, against) = if paused {
        (0.0, 0.0, 0.0)
    } else {
        let b = angle_deg(f, sit.pose.dir).unwrap_or(90.0);
        (
            ramp_down((b - 90.0).abs(), cfg.perp_vel_deg[0], cfg.perp_vel_deg[1]),
            ramp_down(b, cfg.along_vel_deg[0], cfg.along_vel_deg[1]),
            ramp_down(180.0 - b, cfg.along_vel_deg[0], cfg.along_vel_deg[1]),
        )
    };
    put("perp_vel", perp_vel);
    put("along_vel", along);
    put("against_vel", against);

    // outward / inward: radial from the centre, and the side's outward normal
    let normal = sit.path.outward_normal(sit.pose.segment);
    // the radial vector says nothing on a side whose line runs through the
    // centre (the triangle's hypotenuse): there the side's normal stands in
    let (sa0, sb0) = sit.path.segment(sit.pose.segment);
    let seg = sub(sb0, sa0);
    let through_centre = norm(seg) > 1e-9
        && ((seg[0] * (c[1] - sa0[1]) - seg[1] * (c[0] - sa0[0])).abs() / norm(seg)) < 0.1 * size;
    let radial_ok = norm([rel[0] / hw.max(1e-9), rel[1] / hh.max(1e-9)]) > 0.25 && !through_centre;
    let radial_dir = if radial_ok { unit(rel) } else { normal };
    let fu = unit(f);
    let cos_r = match (radial_dir, fu) {
        (Some(r), Some(u)) => dot(r, u),
        _ => 0.0,
    };
    let cos_n = match (normal, fu) {
        (Some(n), Some(u)) => dot(n, u),
        _ => 0.0,
    };
    if paused {
        // held at the centre: every direction leads out of the pause
        put("points_out", 1.0);
        put("points_in", 0.0);
        put("outward", 1.0);
        put("inward", 0.0);
    } else {
        put("points_out", ramp(cos_r, cfg.out_cos[0], cfg.out_cos[1]));
        put("points_in", ramp(-cos_r, cfg.out_cos[0], cfg.out_cos[1]));
        put("outward", ramp(cos_n, cfg.normal_cos[0], cfg.normal_cos[1]));
        put("inward", ramp(-cos_n, cfg.normal_cos[0], cfg.normal_cos[1]));
    }

    // closeness to a corner of the current shape
    let corners = crate::trajectory::corners(sit.path.shape, p);
    let d = corners
        .iter()
        .map(|k| norm(sub(*k, pos)))
        .fold(f64::INFINITY, f64::min);
    put("corner_distance", if d.is_finite() { d } else { -1.0 });
    // corners are judged on the scale of the shape, or of the side the robot
    // is on when that side is shorter (the cross's arms)
    let (sa, sb) = sit.path.segment(sit.pose.segment);
    let seg_len = norm(sub(sb, sa));
    let corner_scale = if seg_len > 1e-9 {
        size.min(seg_len)
    } else {
        size
    };
    put(
        "corner",
        if d.is_finite() && !paused && corner_scale > 0.0 {
            ramp_down(d / corner_scale, cfg.corner_frac[0], cfg.corner_frac[1])
        } else {
            0.0
        },
    );
    // is the side the robot is on oblique (like the hypotenuse)?
    let oblique = if paused {
        0.0
    } else {
        let g = line_angle_deg(sit.pose.dir, [1.0, 0.0]).unwrap_or(0.0);
        ramp(g, 8.0, 20.0).min(ramp_down(g, 70.0, 82.0))
    };
    put("oblique_side", oblique);

    // quadrant with respect to the centre (soft near the axes)
    let xn = rel[0] / hw.max(1e-9);
    let zn = rel[1] / hh.max(1e-9);
    let px = ramp(xn, -0.15, 0.15);
    let pz = ramp(zn, -0.15, 0.15);
    put("q1", px.min(pz));
    put("q2", (1.0 - px).min(pz));
    put("q3", (1.0 - px).min(1.0 - pz));
    put("q4", px.min(1.0 - pz));
    let quadrant = match (rel[0] >= 0.0, rel[1] >= 0.0) {
        (true, true) => 1.0,
        (false, true) => 2.0,
        (false, false) => 3.0,
        (true, false) => 4.0,
    };
    put("quadrant", quadrant);
    put("right", ramp(xn, 0.4, 0.8));
    put("left", ramp(-xn, 0.4, 0.8));
    put("top", ramp(zn, 0.4, 0.8));
    put("bottom", ramp(-zn, 0.4, 0.8));

    // relation to the nearest centre line (arms of the cross)
    let ratio = xn.abs().min(zn.abs());
    put(
        "near_axis",
        if paused {
            0.0
        } else {
            ramp_down(ratio, 0.45, 0.75)
        },
    );
    let away: V2 = if zn.abs() <= xn.abs() {
        [0.0, if rel[1] >= 0.0 { 1.0 } else { -1.0 }]
    } else {
        [if rel[0] >= 0.0 { 1.0 } else { -1.0 }, 0.0]
    };
    let cos_a = fu.map(|u| dot(u, away)).unwrap_or(0.0);
    put(
        "axis_away",
        if paused { 0.0 } else { ramp(cos_a, 0.5, 0.85) },
    );
    put(
        "axis_toward",
        if paused { 0.0 } else { ramp(-cos_a, 0.5, 0.85) },
    );
    put("paused", if paused { 1.0 } else { 0.0 });
    put(
        "is_cross",
        if sit.path.shape == Shape::Cross {
            1.0
        } else {
            0.0
        },
    );
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{Params, Path};

    fn feat(shape: Shape, s: f64, f: V2) -> BTreeMap<String, f64> {
        let path = Path::new(shape, Params::default());
        let pose = path.pose(s);
        compute(
            &Impulse {
                force: f,
                peak: norm(f),
                duration: 0.4,
            },
            &Situation { path: &path, pose },
            &FeatureConfig::default(),
        )
    }

    #[test]
    fn pull_toward_top_right_on_hypotenuse_is_outward() {
        let hyp = (0.3f64.powi(2) + 0.2f64.powi(2)).sqrt();
        let m = feat(Shape::Triangle, 0.3 + 0.5 * hyp, [10.0, 10.0]);
        assert_eq!(m["outward"], 1.0);
        assert_eq!(m["oblique_side"], 1.0);
        assert_eq!(m["corner"], 0.0);
        assert!(m["points_in"] < 0.01);
        assert!(m["perp_vel"] > 0.9);
    }

    #[test]
    fn inward_push_at_top_right_corner() {
        // rectangle: top-right corner at arc 0.3 + 0.2
        let m = feat(Shape::Rectangle, 0.5, [-0.3 * 30.0, -0.2 * 30.0]);
        assert_eq!(m["corner"], 1.0);
        assert_eq!(m["points_in"], 1.0);
        assert_eq!(m["points_out"], 0.0);
        assert!(m["q1"] > 0.99);
        assert_eq!(m["quadrant"], 1.0);
    }

    #[test]
    fn horizontal_pull_on_right_side() {
        let m = feat(Shape::Rectangle, 0.3 + 0.1, [12.0, 0.0]);
        assert_eq!(m["perp_vert"], 1.0);
        assert!(m["vertical"] < 1e-9);
        assert_eq!(m["perp_vel"], 1.0);
        assert_eq!(m["points_out"], 1.0);
        assert_eq!(m["corner"], 0.0);
        assert!(m["right"] > 0.99);
        for k in MEMBERSHIPS {
            let v = m[*k];
            assert!((0.0..=1.0).contains(&v), "{k} = {v}");
        }
    }

    #[test]
    fn along_and_against_velocity() {
        let m = feat(Shape::Rectangle, 0.15, [10.0, 0.0]);
        assert_eq!(m["along_vel"], 1.0);
        assert_eq!(m["against_vel"], 0.0);
        let m = feat(Shape::Rectangle, 0.15, [-10.0, 0.0]);
        assert_eq!(m["against_vel"], 1.0);
    }

    #[test]
    fn paused_robot() {
        let m = feat(Shape::Null, 0.0, [5.0, 5.0]);
        assert_eq!(m["paused"], 1.0);
        assert_eq!(m["corner"], 0.0);
        assert_eq!(m["outward"], 1.0);
        assert_eq!(m["perp_vel"], 0.0);
    }
}
