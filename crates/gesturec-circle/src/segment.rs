//! Segment: cuts one robot's filtered hand track into gestures by hand speed.
//!
//! Takes: the hand track, frame by frame (a Kalman-filtered state with its
//! velocity variance, or none while the hand is lost; see `track`), and the
//! current face size in pixels. Gives: completed gestures, each a list of the
//! accepted (gated) hand detections with the face size it was measured
//! against. Two thresholds (start fast, end slow) as in section 4.3.3, made
//! noise-aware: a gesture starts only when the filtered speed is both above
//! `speed_high` and `start_z` standard deviations above a still hand's speed
//! noise (and the hold test says it moves), and ends when the hold test has
//! passed for `slow_time` seconds (counted in seconds, not frames, so the rule means the
//! same at 10 and 30 fps). Speeds are in face sizes per second so they do not
//! depend on the distance to the user. Never: decides what a gesture means, or
//! reads the store.

use crate::config::Config;
use crate::track::TrackPoint;
use std::collections::VecDeque;

/// One hand sample in image pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t: f64,
    pub u: f64,
    pub v: f64,
}

/// Why a gesture ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    Slow,
    HandLost,
    TooLong,
}

/// A completed gesture.
#[derive(Debug, Clone, PartialEq)]
pub struct Gesture {
    pub t_start: f64,
    pub t_end: f64,
    pub samples: Vec<Sample>,
    /// Face size (px) when the gesture ended; the unit of every threshold.
    pub scale: f64,
    pub ended: EndReason,
}

#[derive(Debug, Clone, Default)]
pub struct Segmenter {
    recent: VecDeque<Sample>,
    current: Option<Vec<Sample>>,
    slow_since: Option<f64>,
    last_speed: Option<f64>,
}

impl Segmenter {
    pub fn new() -> Self {
        Self::default()
    }

    /// Prefetch what the next `feed` works on (see `Robot::prefetch`).
    #[inline]
    pub(crate) fn prefetch(&self) {
        let (a, b) = self.recent.as_slices();
        crate::track::prefetch_slice(a);
        crate::track::prefetch_slice(b);
        if let Some(x) = self.current.as_ref().and_then(|c| c.last()) {
            crate::track::prefetch_bytes(x as *const _ as *const u8, 64);
        }
    }

    /// Forget everything (used when the robot returns to face finding).
    pub fn reset(&mut self) {
        *self = Segmenter::new();
    }

    pub fn in_gesture(&self) -> bool {
        self.current.is_some()
    }

    /// Last filtered hand speed in face sizes per second (for diagnostics).
    pub fn last_speed(&self) -> Option<f64> {
        self.last_speed
    }

    fn finish(&mut self, scale: f64, ended: EndReason) -> Option<Gesture> {
        let samples = self.current.take()?;
        self.slow_since = None;
        let t_start = samples.first()?.t;
        let t_end = samples.last()?.t;
        Some(Gesture {
            t_start,
            t_end,
            samples,
            scale,
            ended,
        })
    }

    /// Feed one frame of the hand track (`None`: the track is lost). `scale`
    /// is the current face size in pixels (must be > 0).
    pub fn feed(
        &mut self,
        t: f64,
        point: Option<TrackPoint>,
        scale: f64,
        cfg: &Config,
    ) -> Option<Gesture> {
        let scale = if scale.is_finite() && scale > 0.0 {
            scale
        } else {
            return None;
        };
        let Some(p) = point else {
            // The track is lost (longer than the bridged gap).
            self.recent.clear();
            self.last_speed = None;
            return self.finish(scale, EndReason::HandLost);
        };
        if let Some([u, v]) = p.meas {
            let s = Sample { t, u, v };
            self.recent.push_back(s);
            if let Some(cur) = self.current.as_mut() {
                cur.push(s);
            }
        }
        while self
            .recent
            .front()
            .is_some_and(|f| f.t < t - cfg.start_lookback)
        {
            self.recent.pop_front();
        }
        let speed = p.speed(scale);
        let sd = p.speed_sd(scale);
        self.last_speed = Some(speed);
        match self.current.as_ref() {
            None => {
                if speed >= cfg.speed_high && speed >= cfg.start_z * sd && p.hold == Some(false) {
                    // Include the recent past: the filter lags the motion's onset.
                    self.current = Some(self.recent.iter().copied().collect());
                    self.slow_since = None;
                }
                None
            }
            Some(cur) => {
                let start = cur.first().map(|f| f.t).unwrap_or(t);
                if p.hold == Some(true) {
                    let since = *self.slow_since.get_or_insert(t);
                    if t - since >= cfg.slow_time {
                        return self.finish(scale, EndReason::Slow);
                    }
                } else {
                    self.slow_since = None;
                }
                if t - start > cfg.max_gesture {
                    self.finish(scale, EndReason::TooLong)
                } else {
                    None
                }
            }
        }
    }

    /// The gesture in progress so far (it goes on).
    pub fn peek(&self, scale: f64) -> Option<Gesture> {
        let samples = self.current.as_ref()?;
        Some(Gesture {
            t_start: samples.first()?.t,
            t_end: samples.last()?.t,
            samples: samples.clone(),
            scale,
            ended: EndReason::Slow,
        })
    }

    /// End of input: a gesture in progress ends here.
    pub fn flush(&mut self, scale: f64) -> Option<Gesture> {
        if scale > 0.0 && scale.is_finite() {
            self.finish(scale, EndReason::HandLost)
        } else {
            self.current = None;
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use crate::track::HandTrack;

    fn run_at(track: &[(f64, Option<[f64; 2]>)], scale: f64, sigma: f64) -> Vec<Gesture> {
        let cfg = Config::default();
        let mut s = Segmenter::new();
        let mut h = HandTrack::new();
        let mut out = Vec::new();
        for &(t, z) in track {
            let (_, p) = h.step(t, z, sigma, scale, &cfg);
            if let Some(g) = s.feed(t, p, scale, &cfg) {
                out.push(g);
            }
        }
        out
    }

    fn run(track: &[(f64, Option<[f64; 2]>)]) -> Vec<Gesture> {
        run_at(track, 30.0, 1.0)
    }

    #[test]
    fn still_hand_makes_no_gesture_even_with_noise() {
        for (rate, sigma) in [(30.0, 0.0), (15.0, 8.0), (10.0, 10.0)] {
            let mut rng = Rng::new(5);
            let track: Vec<_> = (0..(10.0 * rate) as usize)
                .map(|i| {
                    (
                        i as f64 / rate,
                        Some([100.0 + rng.gauss(sigma), 100.0 + rng.gauss(sigma)]),
                    )
                })
                .collect();
            let g = run_at(&track, 34.0, sigma.max(0.5));
            assert!(g.is_empty(), "{rate} Hz {sigma} px: {}", g.len());
        }
    }

    #[test]
    fn one_motion_between_holds_is_one_gesture() {
        let mut track = Vec::new();
        for i in 0..150 {
            let t = i as f64 / 30.0;
            // still until 1 s, move 150 px/s (5 face sizes/s) for 1 s, then still
            let x = if t < 1.0 {
                0.0
            } else if t < 2.0 {
                (t - 1.0) * 150.0
            } else {
                150.0
            };
            let hand = if i % 17 == 5 {
                None
            } else {
                Some([100.0 + x, 100.0])
            };
            track.push((t, hand));
        }
        let g = run(&track);
        assert_eq!(g.len(), 1, "{g:?}");
        assert!(
            // Ends once the hold test has passed for `slow_time` (the hold
            // window and the slow time after the motion stopped at 2.0 s).
            g[0].t_start < 1.2 && g[0].t_end > 2.5 && g[0].t_end < 3.8,
            "{:?}",
            (g[0].t_start, g[0].t_end)
        );
        assert_eq!(g[0].ended, EndReason::Slow);
    }

    #[test]
    fn hold_after_motion_ends_the_gesture_under_heavy_noise() {
        // 15 fps, 8 px on a 34 px face: the failure of the old segmenter.
        let mut rng = Rng::new(11);
        let mut track = Vec::new();
        for i in 0..120 {
            let t = i as f64 / 15.0;
            let x = if t < 1.0 {
                0.0
            } else if t < 3.0 {
                (t - 1.0) * 80.0
            } else {
                160.0
            };
            track.push((
                t,
                Some([100.0 + x + rng.gauss(8.0), 100.0 + rng.gauss(8.0)]),
            ));
        }
        let g = run_at(&track, 34.0, 8.0);
        assert_eq!(g.len(), 1, "{g:?}");
        assert!(g[0].t_end < 5.0, "{}", g[0].t_end);
        assert_eq!(g[0].ended, EndReason::Slow);
    }

    #[test]
    fn lost_hand_ends_gesture() {
        let mut track = Vec::new();
        for i in 0..60 {
            let t = i as f64 / 30.0;
            track.push((t, Some([100.0 + t * 200.0, 100.0])));
        }
        for i in 60..120 {
            track.push((i as f64 / 30.0, None));
        }
        let g = run(&track);
        assert_eq!(g.len(), 1);
        assert_eq!(g[0].ended, EndReason::HandLost);
    }

    #[test]
    fn scale_makes_thresholds_distance_free() {
        // The same physical motion seen from twice as far: half the pixels and
        // half the face size. Both must segment the same.
        for k in [1.0, 0.5] {
            let track: Vec<_> = (0..150)
                .map(|i| {
                    let t = i as f64 / 30.0;
                    let x = if t < 1.0 {
                        0.0
                    } else if t < 2.0 {
                        (t - 1.0) * 100.0
                    } else {
                        100.0
                    };
                    (t, Some([k * x, 0.0]))
                })
                .collect();
            assert_eq!(run_at(&track, k * 30.0, k).len(), 1, "scale {k}");
        }
    }
}
