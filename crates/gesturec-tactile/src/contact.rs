//! The `contact` agent: tells the recognisers which impulses the task itself causes.
//!
//! Takes: from its configuration, a list of task contacts, each a region of
//! the plane (a circle `{"center":[x,z],"radius":r}` or a box
//! `{"min":[x,z],"max":[x,z]}`) and/or an impulse vector (`{"direction":[fx,fz],
//! "tolerance_deg":a}`, optional `min_force`/`max_force` in N).
//! Gives: those filters, posted on the blackboard under its own name at every
//! step; the recognisers drop matching impulses (reported as `filtered`).
//! Must never: interpret gestures, or know which other agents exist. Removing
//! it simply stops the filtering.

use crate::blackboard::Blackboard;
use crate::recognise::Nudge;
use crate::trajectory::{dot, norm, sub, unit, V2};
use serde::{Deserialize, Serialize};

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

/// The contact agent.
#[derive(Debug, Clone)]
pub struct ContactAgent {
    pub name: String,
    pub filters: Vec<ContactFilter>,
}

impl ContactAgent {
    pub fn step(&mut self, board: &mut Blackboard) {
        board.post_filters(&self.name, self.filters.clone());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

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
            region: Some(Region::Box { min: [0.1, -0.2], max: [0.2, 0.0] }),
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
            region: Some(Region::Circle { center: [0.0, 0.0], radius: 0.05 }),
            vector: None,
        };
        assert!(c.matches(&nudge([0.01, 0.02], [5.0, 5.0])));
        assert!(!ContactFilter { region: None, vector: None }.matches(&nudge([0.0, 0.0], [1.0, 1.0])));
    }

    #[test]
    fn parses_from_json() {
        let f: ContactFilter = serde_json::from_str(
            r#"{"region":{"center":[0.1,0.0],"radius":0.03},"vector":{"direction":[-1,0]}}"#,
        )
        .unwrap();
        assert!(matches!(f.region, Some(Region::Circle { .. })));
        assert_eq!(f.vector.unwrap().tolerance_deg, 30.0);
    }
}
