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

use crate::diag::{num, Code, Invalid, JsonPath};
use crate::features::{self, FeatureConfig, Impulse, Situation};
use crate::nudge::{ContactFilter, Nudge, Sample};
use crate::trajectory::{norm, Path, Pose, V2};
use serde::{Deserialize, Serialize};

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
    /// A push lasting longer than this (s, > 0) is no gesture but a steady
    /// load: it is dropped and absorbed into the baseline.
    pub max_duration: f64,
    /// Time constant of the first-order smoothing of the force (s).
    pub smoothing: f64,
    /// Time constant (s) of the slow baseline removed from the force while no
    /// impulse is under way (sensor offset and drift); 0 turns it off.
    pub baseline_tau: f64,
    pub features: FeatureConfig,
}

impl RecogniserConfig {
    /// Checks the settings make a recogniser that opens and closes impulses
    /// (`path` locates the settings in their document).
    pub fn validate(&self, path: &JsonPath) -> Result<(), Invalid> {
        let check = |key: &str, v: f64, lo: f64, hi: f64, what: &str| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(Invalid::new(
                    Code::BadValue,
                    &path.clone().key(key),
                    format!("{key} is {}; it must be {what}", num(v)),
                ))
            }
        };
        check(
            "on_threshold",
            self.on_threshold,
            f64::MIN_POSITIVE,
            1e5,
            "in (0, 100000] N",
        )?;
        check(
            "off_threshold",
            self.off_threshold,
            0.0,
            self.on_threshold,
            "in [0, on_threshold] N, or an impulse never ends",
        )?;
        check("min_duration", self.min_duration, 0.0, 60.0, "in [0, 60] s")?;
        check("min_peak", self.min_peak, 0.0, 1e5, "in [0, 100000] N")?;
        check(
            "max_duration",
            self.max_duration,
            f64::MIN_POSITIVE,
            3600.0,
            "in (0, 3600] s: a push longer than this becomes the baseline",
        )?;
        if self.max_duration <= self.min_duration {
            return Err(Invalid::new(
                Code::BadValue,
                &path.clone().key("max_duration"),
                "max_duration must exceed min_duration",
            ));
        }
        check("smoothing", self.smoothing, 0.0, 60.0, "in [0, 60] s")?;
        check(
            "baseline_tau",
            self.baseline_tau,
            0.0,
            3600.0,
            "in [0, 3600] s",
        )?;
        self.features.validate(&path.clone().key("features"))
    }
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

/// What the recogniser reports for a finished impulse.
#[derive(Debug, Clone)]
pub enum Outcome {
    Nudge(Nudge),
    /// Matched the named contact filter (a task-caused impulse).
    Filtered {
        nudge: Nudge,
        filter: String,
    },
    /// Too short or too weak to count as a gesture.
    Ignored,
}

/// Poses kept per impulse for the centroid lookup; beyond this the kept
/// poses are thinned to every other one (an impulse's memory is bounded
/// however long it lasts, even when time stops advancing).
pub const MAX_POSES: usize = 8192;

/// An impulse in progress, summarised as it goes (no per-sample growth
/// beyond [`MAX_POSES`]).
#[derive(Debug, Clone)]
struct Active {
    t0: f64,
    last_t: f64,
    peak: f64,
    /// The newest sample `(t, force, |force|)`: its weight (the interval to
    /// the next sample) is known only when the next one arrives.
    pending: (f64, V2, f64),
    /// Time-weighted sums: force, weight, time × magnitude, magnitude.
    sum: V2,
    wsum: f64,
    tc: f64,
    msum: f64,
    /// Poses of every `stride`-th sample.
    poses: Vec<(f64, Pose)>,
    stride: usize,
    count: usize,
}

impl Active {
    fn new(t: f64, f: V2, m: f64, pose: Pose) -> Active {
        Active {
            t0: t,
            last_t: t,
            peak: m,
            pending: (t, f, m),
            sum: [0.0, 0.0],
            wsum: 0.0,
            tc: 0.0,
            msum: 0.0,
            poses: vec![(t, pose)],
            stride: 1,
            count: 1,
        }
    }

    /// Weighs the pending sample with the interval up to `next_t`.
    fn settle(&mut self, next_t: f64) {
        let (t, f, mag) = self.pending;
        let w = (next_t - t).max(1e-6);
        self.sum[0] += f[0] * w;
        self.sum[1] += f[1] * w;
        self.wsum += w;
        self.tc += t * mag * w;
        self.msum += mag * w;
    }

    fn add(&mut self, t: f64, f: V2, m: f64, pose: Pose) {
        self.settle(t);
        self.pending = (t, f, m);
        self.last_t = t;
        self.peak = self.peak.max(m);
        if self.count.is_multiple_of(self.stride) {
            if self.poses.len() >= MAX_POSES {
                let mut i = 0;
                self.poses.retain(|_| {
                    i += 1;
                    i % 2 == 1
                });
                self.stride *= 2;
            }
            if self.count.is_multiple_of(self.stride) {
                self.poses.push((t, pose));
            }
        }
        self.count += 1;
    }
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
                    self.active = Some(Active::new(s.t, self.smooth, m, pose));
                }
                None
            }
            Some(a) => {
                if m < self.config.off_threshold {
                    a.last_t = s.t;
                    self.finish(path, filters)
                } else if s.t - a.t0 > self.config.max_duration {
                    // a steady load, not a nudge: make it the new baseline
                    self.active = None;
                    self.baseline = s.f;
                    self.smooth = [0.0, 0.0];
                    Some(Outcome::Ignored)
                } else {
                    a.add(s.t, self.smooth, m, pose);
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
        // time-weighted mean force (each sample weighs the interval to the next)
        let mut a = a;
        a.settle(a.last_t);
        let force = [a.sum[0] / a.wsum, a.sum[1] / a.wsum];
        let centroid = if a.msum > 0.0 { a.tc / a.msum } else { a.t0 };
        let pose = a
            .poses
            .iter()
            .min_by(|x, y| (x.0 - centroid).abs().total_cmp(&(y.0 - centroid).abs()))
            .map(|x| x.1)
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
            if let Some(Outcome::Nudge(n)) =
                r.push(&Sample { t, f }, path.pose(0.1 * t), &path, &[])
            {
                nudges.push(n);
            }
        }
        assert_eq!(nudges.len(), 1);
        assert!(
            nudges[0].force[0].abs() < 0.5,
            "offset removed: {:?}",
            nudges[0].force
        );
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
            if let Some(Outcome::Nudge(n)) =
                r.push(&Sample { t, f }, path.pose(0.1 * t), &path, &[])
            {
                assert!(n.force[1].abs() < 1.0 && n.force[0] > 5.0, "{:?}", n.force);
                nudges += 1;
            }
        }
        assert_eq!(nudges, 1);
    }

    #[test]
    fn weak_or_short_impulses_are_not_nudges() {
        assert!(run(100.0, 3.5, 0.4)
            .iter()
            .all(|o| matches!(o, Outcome::Ignored)));
        assert!(run(1000.0, 20.0, 0.03)
            .iter()
            .all(|o| matches!(o, Outcome::Ignored)));
    }

    #[test]
    fn an_impulse_that_never_ends_keeps_bounded_memory() {
        let path = Path::new(Shape::Rectangle, Params::default());
        let mut r = Recogniser::new(RecogniserConfig::default());
        // a steady push whose timestamps stop advancing: never "longer than max_duration"
        for i in 0..200_000 {
            let t = if i < 10 { i as f64 * 0.01 } else { 0.1 };
            assert!(r
                .push(&Sample { t, f: [20.0, 0.0] }, path.pose(0.0), &path, &[])
                .is_none());
        }
        let a = r.active.as_ref().expect("still in the impulse");
        assert!(a.poses.len() <= MAX_POSES, "{} poses kept", a.poses.len());
        assert_eq!(a.count, 200_000);
        // when time moves on and the push ends, the impulse closes as usual
        let o = r.push(
            &Sample {
                t: 0.2,
                f: [0.0, 0.0],
            },
            path.pose(0.0),
            &path,
            &[],
        );
        assert!(matches!(o, Some(Outcome::Nudge(_))), "{o:?}");
        assert!(!r.in_impulse());
    }

    #[test]
    fn settings_that_never_close_an_impulse_are_rejected() {
        let p = JsonPath::default().key("recogniser");
        let ok = RecogniserConfig::default();
        assert!(ok.validate(&p).is_ok());
        for bad in [
            RecogniserConfig {
                off_threshold: -1.0,
                ..ok.clone()
            },
            RecogniserConfig {
                off_threshold: 5.0,
                ..ok.clone()
            },
            RecogniserConfig {
                max_duration: 0.0,
                ..ok.clone()
            },
            RecogniserConfig {
                on_threshold: f64::INFINITY,
                ..ok.clone()
            },
            RecogniserConfig {
                smoothing: f64::NAN,
                ..ok.clone()
            },
        ] {
            let e = bad.validate(&p).unwrap_err();
            assert_eq!(e.code, Code::BadValue);
            assert!(e.path.to_string().starts_with("recogniser."), "{}", e.path);
        }
    }
}
