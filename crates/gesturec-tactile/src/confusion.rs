//! The `confusion` agent: a virtual sensor of the shape network's indecision.
//!
//! Takes: only the runner-up confidence of a group of postings (default
//! group `shape`) from the blackboard, and time.
//! Gives: `confusion` in [0, 1] = clamp(value_gain · runner_up +
//! rate_gain · max(0, d runner_up / dt)), the rate being smoothed over
//! `rate_tau` seconds; posted on the blackboard as a sensor readable by
//! every agent (under the agent's own name).
//! Must never: look at which agents post, or at any confidence other than
//! the runner-up. Removing it leaves a defective (absent, read as 0) sensor.

use crate::blackboard::Blackboard;
use crate::diag::{Code, Invalid, JsonPath};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default)]
pub struct ConfusionConfig {
    pub group: String,
    pub value_gain: f64,
    pub rate_gain: f64,
    pub rate_tau: f64,
}

impl Default for ConfusionConfig {
    fn default() -> Self {
        ConfusionConfig {
            group: "shape".into(),
            value_gain: 1.5,
            rate_gain: 0.5,
            rate_tau: 0.5,
        }
    }
}

impl ConfusionConfig {
    /// Checks gains and time constant (`path` locates the agent's settings).
    pub fn validate(&self, path: &JsonPath) -> Result<(), Invalid> {
        for (key, v, hi) in [
            ("value_gain", self.value_gain, 1e3),
            ("rate_gain", self.rate_gain, 1e3),
            ("rate_tau", self.rate_tau, 1e6),
        ] {
            if !(v.is_finite() && (0.0..=hi).contains(&v)) {
                return Err(Invalid::new(
                    Code::BadValue,
                    &path.clone().key(key),
                    format!("{key} must be in [0, {hi}]"),
                ));
            }
        }
        if self.group.trim().is_empty() {
            return Err(Invalid::new(
                Code::BadValue,
                &path.clone().key("group"),
                "group must not be empty",
            ));
        }
        Ok(())
    }
}

#[derive(Debug, Clone)]
pub struct ConfusionAgent {
    pub name: String,
    pub config: ConfusionConfig,
    prev: Option<(f64, f64)>,
    rate: f64,
    value: f64,
}

impl ConfusionAgent {
    pub fn new(name: &str, config: ConfusionConfig) -> ConfusionAgent {
        ConfusionAgent {
            name: name.to_string(),
            config,
            prev: None,
            rate: 0.0,
            value: 0.0,
        }
    }

    pub fn value(&self) -> f64 {
        self.value
    }

    pub fn step(&mut self, t: f64, board: &mut Blackboard) {
        let r = board.runner_up(&self.config.group);
        if let Some((pt, pr)) = self.prev {
            let dt = t - pt;
            if dt > 0.0 {
                let raw = (r - pr) / dt;
                let a = if self.config.rate_tau > 0.0 {
                    1.0 - (-dt / self.config.rate_tau).exp()
                } else {
                    1.0
                };
                // EMA of the derivative: a step of size d adds ~ d / rate_tau
                self.rate += a * (raw - self.rate);
            }
        }
        if self.prev.is_none_or(|(pt, _)| t >= pt) {
            self.prev = Some((t, r));
        }
        let v = self.config.value_gain * r + self.config.rate_gain * self.rate.max(0.0);
        self.value = if v.is_finite() {
            v.clamp(0.0, 1.0)
        } else {
            0.0
        };
        board.sensors.insert(self.name.clone(), self.value);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{Params, Shape};

    #[test]
    fn reacts_to_runner_up_value_and_rise() {
        let mut b = Blackboard::new(Shape::Rectangle, Params::default(), 0.05);
        let mut c = ConfusionAgent::new("confusion", ConfusionConfig::default());
        b.post("a", "shape", 0.8, true);
        b.post("b", "shape", 0.0, false);
        c.step(0.0, &mut b);
        assert_eq!(c.value(), 0.0);
        b.post("b", "shape", 0.3, false);
        c.step(0.01, &mut b);
        let rising = c.value();
        assert!(rising > 0.45, "{rising}");
        for i in 2..300 {
            c.step(i as f64 * 0.01, &mut b);
        }
        // steady runner-up: only the value term is left
        assert!((c.value() - 0.45).abs() < 0.01, "{}", c.value());
        assert_eq!(b.sensor("confusion"), Some(c.value()));
    }
}
