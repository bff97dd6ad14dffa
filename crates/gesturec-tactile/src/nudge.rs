//! The types the stages hand each other: the force sample, the gestural
//! word, and the filters that match it (shared by the reader, the
//! recogniser, the blackboard and the contact agent).
//!
//! Takes: nothing from other stages (only plane geometry from
//! [`crate::trajectory`] and [`crate::diag`] for rejections).
//! Gives: [`Sample`] (one in-plane force reading), [`Nudge`] (a recognised
//! impulse with its features) and
//! [`ContactFilter`] (a region and/or impulse vector of a task-caused contact:
//! a circle `{"center":[x,z],"radius":r}` or box `{"min":[x,z],"max":[x,z]}`,
//! and `{"direction":[fx,fz],"tolerance_deg":a}` with optional
//! `min_force` / `max_force` in N), with the test whether a nudge matches and
//! the validation of a configured filter.
//! Must never: import the reader, the recogniser, the blackboard or any
//! agent (it sits below all of them, which keeps their imports acyclic).

use crate::diag::{Code, Invalid, JsonPath};
use crate::trajectory::{dot, norm, sub, unit, V2};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One force sample in the trajectory plane (read by [`crate::forces`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    pub t: f64,
    /// In-plane force `[fx, fz]` in newtons.
    pub f: [f64; 2],
}

/// A recognised nudge ("gestural word").
#[derive(Debug, Clone, Serialize)]
pub struct Nudge {
    pub t0: f64,
    pub t1: f64,
    /// Robot position at the impulse's centroid.
    pub at: V2,
    /// Mean in-plane force.
    pub force: V2,
    pub features: BTreeMap<String, f64>,
}

impl Nudge {
    pub fn get(&self, name: &str) -> f64 {
        self.features.get(name).copied().unwrap_or(0.0)
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Region {
    Circle { center: V2, radius: f64 },
    Box { min: V2, max: V2 },
}

impl Region {
    pub fn contains(&self, p: V2) -> bool {
        match self {
            Region::Circle { center, radius } => norm(sub(p, *center)) <= *radius,
            Region::Box { min, max } => {
                p[0] >= min[0] && p[0] <= max[0] && p[1] >= min[1] && p[1] <= max[1]
            }
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VectorSpec {
    pub direction: V2,
    #[serde(default = "default_tol")]
    pub tolerance_deg: f64,
    #[serde(default)]
    pub min_force: Option<f64>,
    #[serde(default)]
    pub max_force: Option<f64>,
}

fn default_tol() -> f64 {
    30.0
}

/// One task contact: every given condition must hold for an impulse to be filtered.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactFilter {
    #[serde(default)]
    pub region: Option<Region>,
    #[serde(default)]
    pub vector: Option<VectorSpec>,
}

impl ContactFilter {
    pub fn matches(&self, n: &Nudge) -> bool {
        if self.region.is_none() && self.vector.is_none() {
            return false;
        }
        if let Some(r) = &self.region {
            if !r.contains(n.at) {
                return false;
            }
        }
        if let Some(v) = &self.vector {
            let mag = norm(n.force);
            if let Some(lo) = v.min_force {
                if mag < lo {
                    return false;
                }
            }
            if let Some(hi) = v.max_force {
                if mag > hi {
                    return false;
                }
            }
            match (unit(v.direction), unit(n.force)) {
                (Some(d), Some(f)) => {
                    let ang = dot(d, f).clamp(-1.0, 1.0).acos().to_degrees();
                    if ang > v.tolerance_deg {
                        return false;
                    }
                }
                _ => return false,
            }
        }
        true
    }
}

/// Largest coordinate or radius a filter may name (m), and force bound (N).
const MAX_COORD: f64 = 1e3;
const MAX_FORCE: f64 = 1e5;

impl ContactFilter {
    /// Checks a configured filter (`path` locates it in its document).
    pub fn validate(&self, path: &JsonPath) -> Result<(), Invalid> {
        let bad = |p: JsonPath, m: &str| Err(Invalid::new(Code::BadValue, &p, m));
        let coord = |v: &V2| v.iter().all(|x| x.is_finite() && x.abs() <= MAX_COORD);
        if let Some(r) = &self.region {
            let p = path.clone().key("region");
            match r {
                Region::Circle { center, radius } => {
                    if !(coord(center)
                        && radius.is_finite()
                        && *radius >= 0.0
                        && *radius <= MAX_COORD)
                    {
                        return bad(p, "a circle needs a finite centre within 1000 m and a radius in [0, 1000] m");
                    }
                }
                Region::Box { min, max } => {
                    if !coord(min) || !coord(max) || min[0] > max[0] || min[1] > max[1] {
                        return bad(
                            p,
                            "a box needs finite corners within 1000 m with min <= max",
                        );
                    }
                }
            }
        }
        if let Some(v) = &self.vector {
            let p = path.clone().key("vector");
            if !v.direction.iter().all(|x| x.is_finite()) || unit(v.direction).is_none() {
                return bad(
                    p.key("direction"),
                    "direction must be a finite, non-zero vector",
                );
            }
            if !(v.tolerance_deg.is_finite() && (0.0..=180.0).contains(&v.tolerance_deg)) {
                return bad(p.key("tolerance_deg"), "tolerance_deg must be in [0, 180]");
            }
            for (k, f) in [("min_force", v.min_force), ("max_force", v.max_force)] {
                if let Some(f) = f {
                    if !(f.is_finite() && (0.0..=MAX_FORCE).contains(&f)) {
                        return bad(p.clone().key(k), "forces must be in [0, 100000] N");
                    }
                }
            }
            if let (Some(lo), Some(hi)) = (v.min_force, v.max_force) {
                if lo > hi {
                    return bad(p.key("min_force"), "min_force must not exceed max_force");
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nudge(at: V2, force: V2) -> Nudge {
        Nudge {
            t0: 0.0,
            t1: 0.3,
            at,
            force,
            features: BTreeMap::new(),
        }
    }

    #[test]
    fn region_and_vector() {
        let f = ContactFilter {
            region: Some(Region::Box {
                min: [0.1, -0.2],
                max: [0.2, 0.0],
            }),
            vector: Some(VectorSpec {
                direction: [0.0, 1.0],
                tolerance_deg: 30.0,
                min_force: None,
                max_force: None,
            }),
        };
        assert!(f.matches(&nudge([0.15, -0.1], [1.0, 10.0])));
        assert!(!f.matches(&nudge([0.15, -0.1], [10.0, 1.0])));
        assert!(!f.matches(&nudge([0.0, -0.1], [1.0, 10.0])));
        let c = ContactFilter {
            region: Some(Region::Circle {
                center: [0.0, 0.0],
                radius: 0.05,
            }),
            vector: None,
        };
        assert!(c.matches(&nudge([0.01, 0.02], [5.0, 5.0])));
        assert!(!ContactFilter {
            region: None,
            vector: None
        }
        .matches(&nudge([0.0, 0.0], [1.0, 1.0])));
    }

    #[test]
    fn parses_from_json() {
        let f: ContactFilter = serde_json::from_str(
            r#"{"region":{"center":[0.1,0.0],"radius":0.03},"vector":{"direction":[-1,0]}}"#,
        )
        .unwrap();
        assert!(matches!(f.region, Some(Region::Circle { .. })));
        assert_eq!(f.vector.as_ref().unwrap().tolerance_deg, 30.0);
        assert!(f.validate(&JsonPath::default()).is_ok());
        let bad: ContactFilter = serde_json::from_str(r#"{"vector":{"direction":[0,0]}}"#).unwrap();
        let e = bad
            .validate(&JsonPath::default().key("filters").index(0))
            .unwrap_err();
        assert_eq!(e.path.to_string(), "filters[0].vector.direction");
    }
}
