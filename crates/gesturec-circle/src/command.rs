//! Command: the lateral pointing gesture and the group's weighted vote.
//!
//! Takes: the robot's filtered hand track since the selection interval began
//! (see `track`), the face point and size (pixels, image not mirrored) and the
//! tracker's pixel noise; or the command records of a round. Gives: a reading
//! in the *user's* left/right from the hand's displacement over the pointing
//! phase (from the hold where the circle ended to the first lateral hold
//! after it) with a confidence, and the vote: the sign of the sum of
//! confidence-weighted readings. Because the camera faces the user, image
//! right (+u) is the user's left. Never: reads the store itself or changes
//! robot state.

use crate::config::Config;
use crate::input::Face;
use crate::track::TrackPoint;
use serde::{Deserialize, Serialize};

/// A direction in the user's own frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    Left,
    Right,
}

impl Direction {
    pub fn as_str(self) -> &'static str {
        match self {
            Direction::Left => "left",
            Direction::Right => "right",
        }
    }
}

/// One robot's reading of a command gesture.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CommandReading {
    /// Signed lateral distance of the pointing hand from the face in face
    /// sizes, positive towards the user's left (image right).
    pub lateral: f64,
    /// Signed lateral displacement of the hand over the pointing phase, in
    /// face sizes (positive towards the user's left).
    #[serde(default)]
    pub displacement: f64,
    /// 0..1: how sure this reading is (see `read_pointing`).
    #[serde(default)]
    pub confidence: f64,
    /// Weight of this reading in the vote: |displacement| x confidence.
    pub weight: f64,
    pub direction: Direction,
    /// When the pointing hold was recognised.
    pub t: f64,
}

/// A hold of the hand: where, how many detections it averages, when recognised.
#[derive(Debug, Clone, Copy)]
struct Hold {
    u: f64,
    v: f64,
    n: usize,
    t: f64,
}

enum Verdict {
    Reading(CommandReading),
    /// Too small a displacement: keep waiting from the same anchor.
    Small,
    /// Not lateral (e.g. the hand dropped to the hip): a new anchor.
    NotLateral,
}

fn judge(a: Hold, p: Hold, face: Face, sigma: f64, cfg: &Config) -> Verdict {
    let scale = face.size;
    let du = (p.u - a.u) / scale;
    let dv = (p.v - a.v) / scale;
    if du.abs() < cfg.min_command_motion {
        return Verdict::Small;
    }
    if du.abs() < cfg.command_lateral_ratio * dv.abs() {
        return Verdict::NotLateral;
    }
    let lateral = (p.u - face.u) / scale;
    // Agreement with the thesis's reading (the hand out to that side of the face).
    let agree = if lateral.abs() < cfg.min_lateral {
        0.5
    } else if lateral.signum() == du.signum() {
        1.0
    } else {
        0.25
    };
    // Significance of the displacement given the noise of the two hold means.
    let sd = (sigma / scale) * (1.0 / a.n.max(1) as f64 + 1.0 / p.n.max(1) as f64).sqrt();
    let z = du.abs() / sd.max(1e-9);
    let significance = 1.0 - (-0.5 * z * z).exp();
    let confidence = agree * significance;
    Verdict::Reading(CommandReading {
        lateral,
        displacement: du,
        confidence,
        weight: du.abs() * confidence,
        direction: if du > 0.0 {
            Direction::Left
        } else {
            Direction::Right
        },
        t: p.t,
    })
}

/// Read the pointing command from the filtered hand track `points` (in time
/// order), starting at `t_from`: the first hold (the hold test of `track`
/// passing for `command_hold` s) is the anchor, where the circle ended; the first later
/// hold that lies at least `min_command_motion` face sizes to one side of it,
/// mostly sideways, is the pointing. If the hand leaves the image after
/// moving, its last position counts as the pointing hold. A hold that moved
/// mostly vertically (the hand dropped to the hip) becomes the new anchor.
/// Confidence = agreement with the hand's side of the face (1, 0.5 if it is
/// within `min_lateral` of the face, 0.25 if on the other side) x the
/// displacement's significance given the noise.
pub fn read_pointing(
    points: &[TrackPoint],
    t_from: f64,
    face: Face,
    sigma: f64,
    cfg: &Config,
) -> Option<CommandReading> {
    if !(face.size.is_finite() && face.size > 0.0) {
        return None;
    }
    let start = points.partition_point(|p| p.t < t_from);
    let pts = &points[start..];
    let mut anchor: Option<Hold> = None;
    let mut run: Option<usize> = None;
    let mut consumed = false;
    let mut moved = false;
    let hold_of = |lo: usize, hi: usize| -> Hold {
        let ms: Vec<[f64; 2]> = pts[lo..=hi].iter().filter_map(|p| p.meas).collect();
        let (u, v, n) = if ms.is_empty() {
            (pts[hi].u, pts[hi].v, 1)
        } else {
            let n = ms.len();
            (
                ms.iter().map(|m| m[0]).sum::<f64>() / n as f64,
                ms.iter().map(|m| m[1]).sum::<f64>() / n as f64,
                n,
            )
        };
        Hold {
            u,
            v,
            n,
            t: pts[hi].t,
        }
    };
    for k in 0..pts.len() {
        let p = pts[k];
        if k > 0 && p.t - pts[k - 1].t > cfg.max_gap {
            // The hand was lost: if it had moved, where it was last seen counts.
            if let (Some(a), true) = (anchor, moved) {
                let last = hold_of(k - 1, k - 1);
                if let Verdict::Reading(r) = judge(a, last, face, sigma, cfg) {
                    return Some(r);
                }
            }
            anchor = None;
            run = None;
            consumed = false;
            moved = false;
        }
        if p.hold == Some(true) {
            let lo = *run.get_or_insert(k);
            if !consumed && p.t - pts[lo].t >= cfg.command_hold {
                consumed = true;
                let h = hold_of(lo, k);
                match anchor {
                    None => anchor = Some(h),
                    Some(a) => match judge(a, h, face, sigma, cfg) {
                        Verdict::Reading(r) => return Some(r),
                        Verdict::Small => {}
                        Verdict::NotLateral => anchor = Some(h),
                    },
                }
                moved = false;
            }
        } else {
            run = None;
            consumed = false;
            if anchor.is_some() {
                moved = true;
            }
        }
    }
    None
}

/// The weighted vote: sum of weight times sign; None on a tie or no readings.
pub fn vote<'a, I: IntoIterator<Item = &'a CommandReading>>(readings: I) -> Option<Direction> {
    let total: f64 = readings
        .into_iter()
        .map(|r| match r.direction {
            Direction::Left => r.weight,
            Direction::Right => -r.weight,
        })
        .sum();
    if total > 0.0 {
        Some(Direction::Left)
    } else if total < 0.0 {
        Some(Direction::Right)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use crate::track::HandTrack;

    const FACE: Face = Face {
        u: 300.0,
        v: 150.0,
        size: 30.0,
    };

    /// A filtered track of a hand path given as a function of time.
    fn track(
        rate: f64,
        secs: f64,
        sigma: f64,
        seed: u64,
        f: impl Fn(f64) -> [f64; 2],
    ) -> Vec<TrackPoint> {
        let cfg = Config::default();
        let mut rng = Rng::new(seed);
        let mut h = HandTrack::new();
        (0..(secs * rate) as usize)
            .filter_map(|k| {
                let t = k as f64 / rate;
                let p = f(t);
                let z = [p[0] + rng.gauss(sigma), p[1] + rng.gauss(sigma)];
                h.step(t, Some(z), sigma.max(0.5), 30.0, &cfg).1
            })
            .collect()
    }

    fn ramp(t: f64, t0: f64, t1: f64, a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        let s = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let k = 0.5 - 0.5 * (std::f64::consts::PI * s).cos();
        [a[0] + (b[0] - a[0]) * k, a[1] + (b[1] - a[1]) * k]
    }

    #[test]
    fn image_right_is_users_left_at_every_noise_level() {
        let cfg = Config::default();
        for (sigma, seed) in [(0.0, 1), (3.0, 2), (8.0, 3), (10.0, 4)] {
            for (to_u, want) in [(420.0, Direction::Left), (180.0, Direction::Right)] {
                let pts = track(15.0, 5.0, sigma, seed, |t| {
                    ramp(t, 1.5, 2.2, [300.0, 200.0], [to_u, 190.0])
                });
                let r = read_pointing(&pts, 0.0, FACE, sigma.max(0.5), &cfg)
                    .unwrap_or_else(|| panic!("{sigma} px: no reading"));
                assert_eq!(r.direction, want, "{sigma} px: {r:?}");
                assert!(r.confidence > 0.9 && r.weight > 3.0, "{r:?}");
            }
        }
    }

    #[test]
    fn the_displacement_counts_not_where_the_circle_ended() {
        // The circle ended far to the image right; the user points to their
        // right (image left), the hand stops still right of the face.
        let cfg = Config::default();
        let pts = track(15.0, 5.0, 3.0, 7, |t| {
            ramp(t, 1.5, 2.2, [460.0, 200.0], [340.0, 190.0])
        });
        let r = read_pointing(&pts, 0.0, FACE, 3.0, &cfg).unwrap();
        assert_eq!(r.direction, Direction::Right);
        assert!(r.confidence < 0.5, "{r:?}");
    }

    #[test]
    fn dropping_the_hand_is_not_a_command_and_a_hesitation_is_no_reading_yet() {
        let cfg = Config::default();
        // Straight down to the hip: no reading.
        let pts = track(15.0, 5.0, 3.0, 8, |t| {
            ramp(t, 1.5, 2.2, [300.0, 200.0], [290.0, 330.0])
        });
        assert!(read_pointing(&pts, 0.0, FACE, 3.0, &cfg).is_none());
        // Down to the hip, then out to the image right: read from the hip.
        let pts = track(15.0, 6.0, 3.0, 9, |t| {
            if t < 3.0 {
                ramp(t, 1.5, 2.2, [300.0, 200.0], [290.0, 330.0])
            } else {
                ramp(t, 3.2, 3.9, [290.0, 330.0], [430.0, 220.0])
            }
        });
        let r = read_pointing(&pts, 0.0, FACE, 3.0, &cfg).unwrap();
        assert_eq!(r.direction, Direction::Left);
        // A small move (under a face size) is no command.
        let pts = track(15.0, 5.0, 3.0, 10, |t| {
            ramp(t, 1.5, 2.2, [300.0, 200.0], [315.0, 200.0])
        });
        assert!(read_pointing(&pts, 0.0, FACE, 3.0, &cfg).is_none());
    }

    #[test]
    fn one_sure_robot_outweighs_two_unsure() {
        let mk = |d: f64, c: f64| CommandReading {
            lateral: d,
            displacement: d,
            confidence: c,
            weight: d.abs() * c,
            direction: if d > 0.0 {
                Direction::Left
            } else {
                Direction::Right
            },
            t: 0.0,
        };
        let rs = [mk(1.2, 0.5), mk(1.1, 0.5), mk(-4.0, 1.0)];
        assert_eq!(vote(&rs), Some(Direction::Right));
        let rs = [mk(3.0, 0.25), mk(-1.5, 1.0)];
        assert_eq!(vote(&rs), Some(Direction::Right));
        assert_eq!(vote(&[]), None);
    }
}
