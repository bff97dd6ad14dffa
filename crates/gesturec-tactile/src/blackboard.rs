//! The blackboard: a single flat data structure shared by all agents.
//!
//! Takes: postings from agents (name, group, confidence, whether their neuron
//! fires), virtual-sensor values (e.g. `confusion`), contact filters, and
//! the robot's state (current shape and parameters).
//! Gives: the leading contender of the current round (an agent above its own
//! threshold that beats the contender posts itself), the arbitration token
//! (held by the most recent winner, which makes the final comparison with
//! hysteresis), the runner-up confidence of a group, and sensor readings.
//! Must never: name or assume any particular agent — arbitration works for
//! whatever set of agents is posting.

use crate::nudge::ContactFilter;
use crate::trajectory::{Params, Shape};
use std::collections::BTreeMap;

#[derive(Debug, Clone, PartialEq)]
pub struct Posting {
    pub group: String,
    pub confidence: f64,
    pub fires: bool,
}

/// A decision of the token holder.
#[derive(Debug, Clone, PartialEq)]
pub struct Award {
    pub winner: String,
    pub confidence: f64,
    /// The holder before (None: nobody held the token).
    pub previous: Option<String>,
}

#[derive(Debug, Clone)]
pub struct Blackboard {
    pub postings: BTreeMap<String, Posting>,
    contender: Option<(String, f64)>,
    token: Option<String>,
    pub sensors: BTreeMap<String, f64>,
    filters: BTreeMap<String, Vec<ContactFilter>>,
    /// A challenger must beat the token holder's confidence by this margin.
    pub hysteresis: f64,
    /// The holder defends with at least its winning confidence, decaying
    /// with this time constant (s), even if its own confidence was consumed
    /// by its action (0 = defend with the current posting only).
    pub token_memory: f64,
    won: Option<(f64, f64)>,
    /// The robot's state, posted by the engine.
    pub shape: Shape,
    pub params: Params,
    pub time: f64,
}

impl Blackboard {
    pub fn new(shape: Shape, params: Params, hysteresis: f64) -> Blackboard {
        Blackboard {
            postings: BTreeMap::new(),
            contender: None,
            token: None,
            sensors: BTreeMap::new(),
            filters: BTreeMap::new(),
            hysteresis,
            token_memory: 0.0,
            won: None,
            shape,
            params,
            time: 0.0,
        }
    }

    /// An agent posts its confidence; if it fires and beats the leading
    /// contender of this round, it becomes the leading contender.
    pub fn post(&mut self, name: &str, group: &str, confidence: f64, fires: bool) {
        match self.postings.get_mut(name) {
            Some(p) if p.group == group => {
                p.confidence = confidence;
                p.fires = fires;
            }
            _ => {
                self.postings.insert(
                    name.to_string(),
                    Posting {
                        group: group.to_string(),
                        confidence,
                        fires,
                    },
                );
            }
        }
        if fires {
            let beats = match &self.contender {
                None => true,
                Some((_, c)) => confidence > *c,
            };
            if beats {
                self.contender = Some((name.to_string(), confidence));
            }
        }
    }

    pub fn contender(&self) -> Option<(&str, f64)> {
        self.contender.as_ref().map(|(n, c)| (n.as_str(), *c))
    }

    pub fn token_holder(&self) -> Option<&str> {
        self.token.as_deref()
    }

    /// Confidence currently posted by `name` (0 if absent).
    pub fn confidence_of(&self, name: &str) -> f64 {
        self.postings.get(name).map_or(0.0, |p| p.confidence)
    }

    /// The token holder's final comparison. Ends the round (clears the
    /// contender). Returns the award when the token goes to (or is
    /// re-confirmed for) a firing contender.
    pub fn arbitrate(&mut self) -> Option<Award> {
        let (name, conf) = self.contender.take()?;
        match self.token.clone() {
            Some(holder) if holder == name => {
                self.won = Some((self.time, conf));
                Some(Award {
                    winner: name,
                    confidence: conf,
                    previous: Some(holder),
                })
            }
            holder => {
                let posted = holder.as_deref().map_or(0.0, |h| self.confidence_of(h));
                let remembered = match self.won {
                    Some((t, c)) if self.token_memory > 0.0 && self.time >= t => {
                        c * (-(self.time - t) / self.token_memory).exp()
                    }
                    _ => 0.0,
                };
                let held = posted.max(remembered);
                if conf > held + self.hysteresis {
                    self.token = Some(name.clone());
                    self.won = Some((self.time, conf));
                    Some(Award {
                        winner: name,
                        confidence: conf,
                        previous: holder,
                    })
                } else {
                    None
                }
            }
        }
    }

    /// Second-highest confidence among the postings of `group` (0 if fewer than two).
    pub fn runner_up(&self, group: &str) -> f64 {
        let mut v: Vec<f64> = self
            .postings
            .values()
            .filter(|p| p.group == group)
            .map(|p| p.confidence)
            .collect();
        v.sort_by(|a, b| b.total_cmp(a));
        v.get(1).copied().unwrap_or(0.0)
    }

    pub fn sensor(&self, name: &str) -> Option<f64> {
        self.sensors.get(name).copied()
    }

    pub fn post_filters(&mut self, owner: &str, filters: Vec<ContactFilter>) {
        self.filters.insert(owner.to_string(), filters);
    }

    /// All posted contact filters, with the posting agent's name.
    pub fn filters(&self) -> Vec<(String, ContactFilter)> {
        self.filters
            .iter()
            .flat_map(|(o, fs)| fs.iter().map(move |f| (o.clone(), f.clone())))
            .collect()
    }

    /// Forgets everything an agent posted (when it is removed). The token
    /// stays where it is: a removed holder simply defends with confidence 0.
    pub fn forget(&mut self, name: &str) {
        self.postings.remove(name);
        self.sensors.remove(name);
        self.filters.remove(name);
        if self.token.as_deref() == Some(name) {
            self.won = None;
        }
        if self.contender.as_ref().is_some_and(|(n, _)| n == name) {
            self.contender = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn board() -> Blackboard {
        Blackboard::new(Shape::Triangle, Params::default(), 0.05)
    }

    #[test]
    fn contender_needs_to_fire_and_beat() {
        let mut b = board();
        b.post("a", "shape", 0.9, false);
        assert!(b.contender().is_none());
        b.post("b", "shape", 0.7, true);
        b.post("c", "shape", 0.65, true);
        assert_eq!(b.contender(), Some(("b", 0.7)));
        let w = b.arbitrate().unwrap();
        assert_eq!(w.winner, "b");
        assert_eq!(b.token_holder(), Some("b"));
        assert!(b.contender().is_none());
    }

    #[test]
    fn holder_remembers_its_win() {
        let mut b = board();
        b.token_memory = 5.0;
        b.post("w", "param", 0.7, true);
        b.arbitrate();
        // the winner's own confidence is consumed by its action
        b.post("w", "param", 0.0, false);
        b.post("r", "shape", 0.65, true);
        assert!(b.arbitrate().is_none(), "defends with its remembered 0.7");
        b.time = 10.0;
        b.post("r", "shape", 0.65, true);
        assert_eq!(b.arbitrate().unwrap().winner, "r");
    }

    #[test]
    fn holder_applies_hysteresis() {
        let mut b = board();
        b.post("x", "shape", 0.8, true);
        b.arbitrate();
        // x still posts 0.7; y at 0.72 is above threshold but within hysteresis
        b.post("x", "shape", 0.7, true);
        b.post("y", "shape", 0.72, true);
        assert_eq!(b.contender(), Some(("y", 0.72)));
        assert!(b.arbitrate().is_none());
        assert_eq!(b.token_holder(), Some("x"));
        b.post("x", "shape", 0.5, false);
        b.post("y", "shape", 0.8, true);
        assert_eq!(b.arbitrate().unwrap().previous.as_deref(), Some("x"));
    }

    #[test]
    fn runner_up_per_group() {
        let mut b = board();
        b.post("a", "shape", 0.9, true);
        b.post("b", "shape", 0.4, false);
        b.post("c", "shape", 0.2, false);
        b.post("w", "param", 0.95, true);
        assert_eq!(b.runner_up("shape"), 0.4);
        assert_eq!(b.runner_up("param"), 0.0);
        b.forget("a");
        assert_eq!(b.runner_up("shape"), 0.2);
    }
}
