//! Command: the lateral pointing gesture and the group's weighted vote.
//!
//! Takes: one gesture and the face point (pixels, image not mirrored), or the
//! command records of a round. Gives: a reading in the *user's* left/right with
//! its weight (how far, in face sizes, the hand travelled from the face
//! sideways, section 4.3.4), and the vote: the sign of the sum of weighted
//! readings. Because the camera faces the user, image right (+u) is the user's
//! left. Never: reads the store itself or changes robot state.

use crate::config::Config;
use crate::segment::Gesture;
use crate::selection::{despike, median};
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
    /// Signed lateral distance of the hand from the face in face sizes,
    /// positive towards the user's left (image right).
    pub lateral: f64,
    /// Weight of this reading in the vote: |lateral|.
    pub weight: f64,
    pub direction: Direction,
    /// When the gesture ended.
    pub t: f64,
}

/// Read a gesture as a command: the hand's lateral offset from the face where
/// the motion ends (median of the last `command_end_samples` samples, i.e.
/// the hold while pointing, or the last place the hand was seen before it
/// left the image). None if that is less than `min_lateral` face sizes to
/// either side.
pub fn read_command(g: &Gesture, face_u: f64, cfg: &Config) -> Option<CommandReading> {
    let scale = g.scale;
    if scale.is_nan() || scale <= 0.0 {
        return None;
    }
    let clean = despike(&g.samples, cfg.spike_distance * scale);
    if clean.len() < 3 {
        return None;
    }
    let k = cfg.command_end_samples.clamp(1, clean.len());
    let mut offs: Vec<f64> = clean[clean.len() - k..]
        .iter()
        .map(|s| (s.u - face_u) / scale)
        .collect();
    let lateral = median(&mut offs);
    if lateral.is_nan() || lateral.abs() < cfg.min_lateral {
        return None;
    }
    // It must be a real motion that ends there (not tracker noise while the
    // hand holds still, e.g. where the circle ended, seen from the side).
    let k0 = 3.min(clean.len());
    let mut su: Vec<f64> = clean[..k0].iter().map(|s| s.u).collect();
    let mut sv: Vec<f64> = clean[..k0].iter().map(|s| s.v).collect();
    let mut eu: Vec<f64> = clean[clean.len() - k..].iter().map(|s| s.u).collect();
    let mut ev: Vec<f64> = clean[clean.len() - k..].iter().map(|s| s.v).collect();
    let moved = ((median(&mut eu) - median(&mut su)).powi(2)
        + (median(&mut ev) - median(&mut sv)).powi(2))
    .sqrt()
        / scale;
    if moved.is_nan() || moved < cfg.min_command_motion {
        return None;
    }
    let direction = if lateral > 0.0 {
        Direction::Left
    } else {
        Direction::Right
    };
    Some(CommandReading {
        lateral,
        weight: lateral.abs(),
        direction,
        t: g.t_end,
    })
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

/// Median helper re-exported for callers that estimate the face point.
pub fn median_of(xs: &mut [f64]) -> f64 {
    median(xs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::{EndReason, Sample};

    fn g(us: &[f64]) -> Gesture {
        let samples = us
            .iter()
            .enumerate()
            .map(|(k, &u)| Sample {
                t: k as f64 / 30.0,
                u,
                v: 200.0,
            })
            .collect();
        Gesture {
            t_start: 0.0,
            t_end: (us.len() - 1) as f64 / 30.0,
            samples,
            scale: 20.0,
            ended: EndReason::Slow,
        }
    }

    #[test]
    fn image_right_is_users_left() {
        let us: Vec<f64> = (0..20).map(|k| 300.0 + 5.0 * k as f64).collect();
        let r = read_command(&g(&us), 300.0, &Config::default()).unwrap();
        assert_eq!(r.direction, Direction::Left);
        assert!(r.lateral > 3.0);
        let us: Vec<f64> = (0..20).map(|k| 300.0 - 5.0 * k as f64).collect();
        assert_eq!(
            read_command(&g(&us), 300.0, &Config::default())
                .unwrap()
                .direction,
            Direction::Right
        );
    }

    #[test]
    fn the_end_of_the_motion_counts_not_its_start() {
        // Starts far to the image right (where the circle ended), ends to the
        // image left: the user pointed to their right.
        let us: Vec<f64> = (0..30)
            .map(|k| 420.0 - 6.0 * k as f64)
            .chain(std::iter::repeat_n(246.0, 8))
            .collect();
        let r = read_command(&g(&us), 300.0, &Config::default()).unwrap();
        assert_eq!(r.direction, Direction::Right);
    }

    #[test]
    fn small_motion_is_no_command() {
        let us: Vec<f64> = (0..20).map(|k| 300.0 + 0.5 * k as f64).collect();
        assert!(read_command(&g(&us), 300.0, &Config::default()).is_none());
        // Far to the side but not really moving: no command either.
        let us: Vec<f64> = (0..20).map(|k| 400.0 + 0.2 * (k % 3) as f64).collect();
        assert!(read_command(&g(&us), 300.0, &Config::default()).is_none());
    }

    #[test]
    fn one_sure_robot_outweighs_two_unsure() {
        let mk = |lateral: f64| CommandReading {
            lateral,
            weight: lateral.abs(),
            direction: if lateral > 0.0 {
                Direction::Left
            } else {
                Direction::Right
            },
            t: 0.0,
        };
        let rs = [mk(1.2), mk(1.1), mk(-4.0)];
        assert_eq!(vote(&rs), Some(Direction::Right));
        assert_eq!(vote(&[]), None);
    }
}
