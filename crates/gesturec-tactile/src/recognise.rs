//! Gesture recogniser: segments the force stream into nudges.
//!
//! Takes: force samples, each with the robot's pose at that instant, and the
//! contact filters currently posted on the blackboard.
//! Gives: nudges — impulses whose (lightly smoothed) in-plane force magnitude
//! rose above `on_threshold` and fell back below `off_threshold`, lasted at
//! least `min_duration` and peaked above `min_peak` — with start and end
//! times, mean force, the robot position at the impulse's force-weighted
//! centroid, and the features of [`crate::features`]. Impulses matching a
//! contact filter are returned as filtered instead.
//! Must never: interpret a nudge, change the trajectory, or depend on the
//! sample rate (all thresholds are in newtons and seconds).

use crate::contact::ContactFilter;
use crate::features::{self, FeatureConfig, Impulse, Situation};
use crate::forces::Sample;
use crate::trajectory::{norm, Path, Pose, V2};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default)]
pub struct RecogniserConfig {
    /// An impulse starts when the smoothed force exceeds this (N).
    pub on_threshold: f64,
    /// ... and ends when it falls below this (N).
    pub off_threshold: f64,
    /// Impulses shorter than this are ignored as knocks (s).
    pub min_duration: f64,
    /// Impulses whose peak stays under this are ignored (N).
    pub min_peak: f64,
    /// A push lasting longer than this (s) is no gesture but a steady load:
    /// it is dropped and absorbed into the baseline.
    pub max_duration: f64,
    /// Time constant of the first-order smoothing of the force (s).
    pub smoothing: f64,
    /// Time constant (s) of the slow baseline removed from the force while no
    /// impulse is under way (sensor offset and drift); 0 turns it off.
    pub baseline_tau: f64,
    pub features: FeatureConfig,
}

impl Default for RecogniserConfig {
    fn default() -> Self {
        RecogniserConfig {
            on_threshold: 3.0,
            off_threshold: 1.5,
            min_duration: 0.08,
            min_peak: 4.0,
            max_duration: 4.0,
            smoothing: 0.01,
            baseline_tau: 3.0,
            features: FeatureConfig::default(),
        }
    }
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

/// What the recogniser reports for a finished impulse.
#[derive(Debug, Clone)]
pub enum Outcome {
    Nudge(Nudge),
    /// Matched the named contact filter (a task-caused impulse).
    Filtered { nudge: Nudge, filter: String },
    /// Too short or too weak to count as a gesture.
    Ignored,
}

#[derive(Debug, Clone)]
struct Active {
    t0: f64,
    last_t: f64,
    peak: f64,
    /// (t, force, |force|, pose)
    samples: Vec<(f64, V2, f64, Pose)>,
}

#[derive(Debug, Clone)]
pub struct Recogniser {
    pub config: RecogniserConfig,
    smooth: V2,
    baseline: V2,
    last_t: Option<f64>,
    active: Option<Active>,
}

impl Recogniser {
    pub fn new(config: RecogniserConfig) -> Recogniser {
        Recogniser {
            config,
            smooth: [0.0, 0.0],
            baseline: [0.0, 0.0],
            last_t: None,
            active: None,
        }
    }

    /// True while an impulse is in progress.
    pub fn in_impulse(&self) -> bool {
        self.active.is_some()
    }

    /// Feeds one sample with the robot pose at its time. Returns an outcome
    /// when an impulse ends.
    pub fn push(
        &mut self,
        s: &Sample,
        pose: Pose,
        path: &Path,
        filters: &[(String, ContactFilter)],
    ) -> Option<Outcome> {
        let dt = match self.last_t {
            Some(l) => (s.t - l).max(0.0),
            None => 0.0,
        };
        self.last_t = Some(s.t);
        // the first sample, or one at the same time as the last, is taken as is
        let alpha = if self.config.smoothing <= 0.0 || dt <= 0.0 {
            1.0
        } else {
            1.0 - (-dt / self.config.smoothing).exp()
        };
        // the slow baseline follows the force only between impulses
        if self.active.is_none() && self.config.baseline_tau > 0.0 && dt > 0.0 {
            let b = 1.0 - (-dt / self.config.baseline_tau).exp();
            self.baseline = [
                self.baseline[0] + b * (s.f[0] - self.baseline[0]),
                self.baseline[1] + b * (s.f[1] - self.baseline[1]),
            ];
        }
        let f = [s.f[0] - self.baseline[0], s.f[1] - self.baseline[1]];
        self.smooth = [
            self.smooth[0] + alpha * (f[0] - self.smooth[0]),
            self.smooth[1] + alpha * (f[1] - self.smooth[1]),
        ];
        let m = norm(self.smooth);
        match &mut self.active {
            None => {
                if m >= self.config.on_threshold {
                    self.active = Some(Active {
                        t0: s.t,
                        last_t: s.t,
                        peak: m,
                        samples: vec![(s.t, self.smooth, m, pose)],
                    });
                }
                None
            }
            Some(a) => {
                if m < self.config.off_threshold {
                    a.last_t = s.t;
                    self.finish(path, filters)
                } else if self.config.max_duration > 0.0 && s.t - a.t0 > self.config.max_duration {
                    // a steady load, not a nudge: make it the new baseline
                    self.active = None;
                    self.baseline = s.f;
                    self.smooth = [0.0, 0.0];
                    Some(Outcome::Ignored)
                } else {
                    a.last_t = s.t;
                    a.peak = a.peak.max(m);
                    a.samples.push((s.t, self.smooth, m, pose));
                    None
                }
            }
        }
    }

    /// Ends any impulse in progress (end of stream).
    pub fn flush(&mut self, path: &Path, filters: &[(String, ContactFilter)]) -> Option<Outcome> {
        if self.active.is_some() {
            self.finish(path, filters)
        } else {
            None
        }
    }

    fn finish(&mut self, path: &Path, filters: &[(String, ContactFilter)]) -> Option<Outcome> {
        let a = self.active.take()?;
        let duration = a.last_t - a.t0;
        if duration < self.config.min_duration || a.peak < self.config.min_peak {
            return Some(Outcome::Ignored);
        }
        // time-weighted mean force (trapezoid-free: each sample weighs its interval)
        let n = a.samples.len();
        let mut sum = [0.0, 0.0];
        let mut wsum = 0.0;
        let mut tc = 0.0;
        let mut msum = 0.0;
        for i in 0..n {
            let (t, f, mag, _) = a.samples[i];
            let next_t = if i + 1 < n { a.samples[i + 1].0 } else { a.last_t };
            let w = (next_t - t).max(1e-6);
            sum[0] += f[0] * w;
            sum[1] += f[1] * w;
            wsum += w;
            tc += t * mag * w;
            msum += mag * w;
        }
        let force = [sum[0] / wsum, sum[1] / wsum];
        let centroid = if msum > 0.0 { tc / msum } else { a.t0 };
        let pose = a
            .samples
            .iter()
            .min_by(|x, y| (x.0 - centroid).abs().total_cmp(&(y.0 - centroid).abs()))
            .map(|x| x.3)
            .unwrap_or_else(|| path.pose(0.0));
        let imp = Impulse {
            force,
            peak: a.peak,
            duration,
        };
        let feats = features::compute(&imp, &Situation { path, pose }, &self.config.features);
        let nudge = Nudge {
            t0: a.t0,
            t1: a.last_t,
            at: pose.pos,
            force,
            features: feats,
        };
        for (name, f) in filters {
            if f.matches(&nudge) {
                return Some(Outcome::Filtered {
                    nudge,
                    filter: name.clone(),
                });
            }
        }
        Some(Outcome::Nudge(nudge))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{Params, Shape};

    fn run(rate: f64, amp: f64, dur: f64) -> Vec<Outcome> {
        let path = Path::new(Shape::Rectangle, Params::default());
        let mut r = Recogniser::new(RecogniserConfig::default());
        let mut out = Vec::new();
        let n = (3.0 * rate) as usize;
        for i in 0..n {
            let t = i as f64 / rate;
            let f = if (1.0..1.0 + dur).contains(&t) {
                amp * (std::f64::consts::PI * (t - 1.0) / dur).sin()
            } else {
                0.2
            };
            let pose = path.pose(0.1 * t);
            if let Some(o) = r.push(&Sample { t, f: [f, 0.0] }, pose, &path, &[]) {
                out.push(o);
            }
        }
        out
    }

    #[test]
    fn one_nudge_at_any_rate() {
        for rate in [50.0, 100.0, 1000.0] {
            let out = run(rate, 15.0, 0.4);
            assert_eq!(out.len(), 1, "rate {rate}");
            match &out[0] {
                Outcome::Nudge(n) => {
                    assert!(n.t0 > 1.0 && n.t1 < 1.45, "{} {}", n.t0, n.t1);
                    assert!(n.force[0] > 5.0);
                    // centroid near the middle: robot at 0.1*1.2 m along the bottom
                    assert!((n.at[0] - (-0.15 + 0.12)).abs() < 0.02, "{:?}", n.at);
                }
                o => panic!("{o:?}"),
            }
        }
    }

    #[test]
    fn a_constant_sensor_offset_is_removed() {
        let path = Path::new(Shape::Rectangle, Params::default());
        let mut r = Recogniser::new(RecogniserConfig::default());
        let mut nudges = Vec::new();
        for i in 0..3000 {
            let t = i as f64 / 100.0;
            // 2.5 N offset on x, one 12 N pull along z at 20 s
            let mut f = [2.5, 0.0];
            if (20.0..20.4).contains(&t) {
                f[1] += 12.0 * (std::f64::consts::PI * (t - 20.0) / 0.4).sin();
            }
            if let Some(Outcome::Nudge(n)) = r.push(&Sample { t, f }, path.pose(0.1 * t), &path, &[]) {
                nudges.push(n);
            }
        }
        assert_eq!(nudges.len(), 1);
        assert!(nudges[0].force[0].abs() < 0.5, "offset removed: {:?}", nudges[0].force);
    }

    #[test]
    fn a_steady_load_from_the_start_is_absorbed() {
        let path = Path::new(Shape::Rectangle, Params::default());
        let mut r = Recogniser::new(RecogniserConfig::default());
        let mut nudges = 0;
        for i in 0..3000 {
            let t = i as f64 / 100.0;
            let mut f = [0.0, -8.0];
            if (20.0..20.4).contains(&t) {
                f[0] += 12.0 * (std::f64::consts::PI * (t - 20.0) / 0.4).sin();
            }
            if let Some(Outcome::Nudge(n)) = r.push(&Sample { t, f }, path.pose(0.1 * t), &path, &[]) {
                assert!(n.force[1].abs() < 1.0 && n.force[0] > 5.0, "{:?}", n.force);
                nudges += 1;
            }
        }
        assert_eq!(nudges, 1);
    }

    #[test]
    fn weak_or_short_impulses_are_not_nudges() {
        assert!(run(100.0, 3.5, 0.4).iter().all(|o| matches!(o, Outcome::Ignored)));
        assert!(run(1000.0, 20.0, 0.03).iter().all(|o| matches!(o, Outcome::Ignored)));
    }
}
