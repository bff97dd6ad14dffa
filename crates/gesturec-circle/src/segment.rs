//! Segment: cuts one robot's hand track into gestures by hand speed.
//!
//! Takes: hand samples (time, pixel position, or none) and the current face size
//! in pixels. Gives: completed gestures, each a list of timed hand samples with
//! the face size it was measured against. Two thresholds (start fast, end slow)
//! and a count of slow frames, as in section 4.3.3; speeds are in face sizes per
//! second so they do not depend on the distance to the user, and are the slope
//! of a least-squares fit over a short window so that pixel noise does not look
//! like motion. Never: decides what a gesture means, or reads the store.

use crate::config::Config;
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

#[derive(Debug, Clone)]
pub struct Segmenter {
    window: VecDeque<Sample>,
    current: Option<Vec<Sample>>,
    slow: usize,
    last_hand_t: Option<f64>,
    last_speed: Option<f64>,
}

impl Default for Segmenter {
    fn default() -> Self {
        Self::new()
    }
}

/// Speed (px/s) of the least-squares line through the samples, or None when
/// there are too few samples or they span too little time.
pub fn fit_speed(samples: &VecDeque<Sample>, window: f64) -> Option<f64> {
    let n = samples.len();
    if n < 3 {
        return None;
    }
    let t0 = samples[0].t;
    let span = samples[n - 1].t - t0;
    if span < window / 3.0 {
        return None;
    }
    let nf = n as f64;
    let (mut st, mut su, mut sv) = (0.0, 0.0, 0.0);
    for s in samples {
        st += s.t - t0;
        su += s.u;
        sv += s.v;
    }
    let (mt, mu, mv) = (st / nf, su / nf, sv / nf);
    let (mut stt, mut stu, mut stv) = (0.0, 0.0, 0.0);
    for s in samples {
        let dt = s.t - t0 - mt;
        stt += dt * dt;
        stu += dt * (s.u - mu);
        stv += dt * (s.v - mv);
    }
    if stt <= 0.0 {
        return None;
    }
    Some(((stu / stt).powi(2) + (stv / stt).powi(2)).sqrt())
}

impl Segmenter {
    pub fn new() -> Self {
        Segmenter {
            window: VecDeque::new(),
            current: None,
            slow: 0,
            last_hand_t: None,
            last_speed: None,
        }
    }

    /// Forget everything (used when the robot returns to face finding).
    pub fn reset(&mut self) {
        *self = Segmenter::new();
    }

    pub fn in_gesture(&self) -> bool {
        self.current.is_some()
    }

    /// Last measured hand speed in face sizes per second (for diagnostics).
    pub fn last_speed(&self) -> Option<f64> {
        self.last_speed
    }

    fn finish(&mut self, scale: f64, ended: EndReason) -> Option<Gesture> {
        let samples = self.current.take()?;
        self.slow = 0;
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

    /// Feed one frame. `scale` is the current face size in pixels (must be > 0).
    pub fn feed(
        &mut self,
        t: f64,
        hand: Option<[f64; 2]>,
        scale: f64,
        cfg: &Config,
    ) -> Option<Gesture> {
        let scale = if scale.is_finite() && scale > 0.0 {
            scale
        } else {
            return None;
        };
        let Some([u, v]) = hand else {
            // A missing hand does not end a gesture unless it stays missing.
            if let (true, Some(lt)) = (self.current.is_some(), self.last_hand_t) {
                if t - lt > cfg.max_gap {
                    return self.finish(scale, EndReason::HandLost);
                }
            }
            return None;
        };
        let s = Sample { t, u, v };
        if let (Some(lt), true) = (self.last_hand_t, self.current.is_some()) {
            if t - lt > cfg.max_gap {
                // The hand came back after a long gap: close the old gesture first.
                let g = self.finish(scale, EndReason::HandLost);
                self.window.clear();
                self.window.push_back(s);
                self.last_hand_t = Some(t);
                return g;
            }
        }
        self.last_hand_t = Some(t);
        self.window.push_back(s);
        while let Some(f) = self.window.front() {
            if f.t <= t - cfg.speed_window {
                self.window.pop_front();
            } else {
                break;
            }
        }
        let speed = fit_speed(&self.window, cfg.speed_window).map(|px| px / scale);
        self.last_speed = speed;
        match self.current.as_mut() {
            None => {
                if speed.is_some_and(|sp| sp >= cfg.speed_high) {
                    // Include the window that showed the motion, so the start is kept.
                    self.current = Some(self.window.iter().copied().collect());
                    self.slow = 0;
                }
                None
            }
            Some(cur) => {
                cur.push(s);
                let start = cur.first().map(|f| f.t).unwrap_or(t);
                match speed {
                    Some(sp) if sp < cfg.speed_low => self.slow += 1,
                    Some(_) => self.slow = 0,
                    None => {}
                }
                if self.slow >= cfg.slow_frames {
                    self.finish(scale, EndReason::Slow)
                } else if t - start > cfg.max_gesture {
                    self.finish(scale, EndReason::TooLong)
                } else {
                    None
                }
            }
        }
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

    fn run(track: &[(f64, Option<[f64; 2]>)]) -> Vec<Gesture> {
        let cfg = Config::default();
        let mut s = Segmenter::new();
        let mut out = Vec::new();
        for &(t, h) in track {
            if let Some(g) = s.feed(t, h, 30.0, &cfg) {
                out.push(g);
            }
        }
        out
    }

    #[test]
    fn still_hand_makes_no_gesture() {
        let track: Vec<_> = (0..90)
            .map(|i| (i as f64 / 30.0, Some([100.0, 100.0])))
            .collect();
        assert!(run(&track).is_empty());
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
            g[0].t_start < 1.2 && g[0].t_end > 2.0 && g[0].t_end < 2.8,
            "{:?}",
            (g[0].t_start, g[0].t_end)
        );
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
        let cfg = Config::default();
        for k in [1.0, 0.5] {
            let mut s = Segmenter::new();
            let mut n = 0;
            for i in 0..150 {
                let t = i as f64 / 30.0;
                let x = if t < 1.0 {
                    0.0
                } else if t < 2.0 {
                    (t - 1.0) * 100.0
                } else {
                    100.0
                };
                if s.feed(t, Some([k * x, 0.0]), k * 30.0, &cfg).is_some() {
                    n += 1;
                }
            }
            assert_eq!(n, 1, "scale {k}");
        }
    }
}
