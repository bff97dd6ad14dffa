//! The neuron-like accumulator behind every interpretation agent.
//!
//! Takes: at each nudge, the agent's weighted feature memberships (signed
//! weights: positive reinforce, negative discredit the hypothesis), and the
//! passing of time.
//! Gives: an accumulator that decays exponentially (time constant `tau`, so
//! recent stimuli weigh more), clamped to [0, 1]; its value is the agent's
//! confidence, and the neuron fires while it is at or above `threshold`.
//! Must never: leave [0, 1], depend on the sample rate, or look at other agents.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct NeuronConfig {
    /// Decay time constant in seconds.
    pub tau: f64,
    /// Firing threshold in [0, 1].
    pub threshold: f64,
    /// Largest stimulus one nudge may give (a shape needs corroborating
    /// gestures: with this below the threshold no single nudge fires).
    pub max_stimulus: f64,
}

impl Default for NeuronConfig {
    fn default() -> Self {
        NeuronConfig {
            tau: 8.0,
            threshold: 0.6,
            max_stimulus: 1.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Neuron {
    pub config: NeuronConfig,
    acc: f64,
    t: Option<f64>,
}

impl Neuron {
    pub fn new(config: NeuronConfig) -> Neuron {
        Neuron {
            config,
            acc: 0.0,
            t: None,
        }
    }
    /// Exponential decay factor from the last update to `t`.
    pub fn decay_factor(&self, t: f64) -> f64 {
        match self.t {
            Some(l) if t > l && self.config.tau > 0.0 => (-(t - l) / self.config.tau).exp(),
            Some(l) if t > l => 0.0,
            _ => 1.0,
        }
    }
    /// Lets the accumulator decay up to time `t`.
    pub fn decay_to(&mut self, t: f64) {
        if !t.is_finite() {
            return;
        }
        self.acc *= self.decay_factor(t);
        if self.t.is_none_or(|l| t > l) {
            self.t = Some(t);
        }
    }
    /// Adds a (signed) stimulus.
    pub fn stimulate(&mut self, x: f64) {
        if x.is_finite() {
            let x = x.min(self.config.max_stimulus);
            self.acc = (self.acc + x).clamp(0.0, 1.0);
        }
    }
    pub fn confidence(&self) -> f64 {
        self.acc.clamp(0.0, 1.0)
    }
    pub fn fires(&self) -> bool {
        self.confidence() >= self.config.threshold
    }
    pub fn reset(&mut self) {
        self.acc = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accumulates_decays_and_fires() {
        let mut n = Neuron::new(NeuronConfig {
            tau: 2.0,
            threshold: 0.6,
            max_stimulus: 1.0,
        });
        n.decay_to(0.0);
        n.stimulate(0.4);
        assert!(!n.fires());
        n.decay_to(2.0);
        assert!((n.confidence() - 0.4 * (-1.0f64).exp()).abs() < 1e-12);
        n.stimulate(0.5);
        assert!(n.fires());
        n.stimulate(5.0);
        assert_eq!(n.confidence(), 1.0);
        n.stimulate(-3.0);
        assert_eq!(n.confidence(), 0.0);
        n.stimulate(f64::NAN);
        assert_eq!(n.confidence(), 0.0);
    }

    #[test]
    fn one_nudge_is_capped() {
        let mut n = Neuron::new(NeuronConfig {
            tau: 20.0,
            threshold: 0.6,
            max_stimulus: 0.55,
        });
        n.decay_to(0.0);
        n.stimulate(1.0);
        assert_eq!(n.confidence(), 0.55);
        assert!(!n.fires());
        n.decay_to(1.0);
        n.stimulate(1.0);
        assert!(n.fires());
    }

    #[test]
    fn decay_is_rate_independent() {
        let mut a = Neuron::new(NeuronConfig::default());
        let mut b = Neuron::new(NeuronConfig::default());
        a.decay_to(0.0);
        b.decay_to(0.0);
        a.stimulate(0.9);
        b.stimulate(0.9);
        a.decay_to(3.0);
        for i in 1..=3000 {
            b.decay_to(i as f64 * 0.001);
        }
        assert!((a.confidence() - b.confidence()).abs() < 1e-9);
    }
}
