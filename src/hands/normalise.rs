//! Normalisation: 21 hand landmarks → a fixed-length feature row for the pose classifier.
//!
//! Takes: one hand's [`Landmarks`] in any frame (workspace metres, image-normalised,
//! camera metres) and the world's up direction in that frame ([`crate::hands::landmarks::FrameKind::up`]).
//! Gives: [`FEATURE_LEN`] `f32` values (layout version [`FEATURE_VERSION`], documented in
//! `docs/features.md`) that do not change when the hand is translated, scaled, rotated
//! about the up direction or mirrored (a left hand gives the features of the mirrored
//! right hand), but that do keep the hand's attitude to the world's up direction, so
//! thumb-up and thumb-down stay apart.
//! Must never: allocate (this runs per frame at >200k frames/s), read handedness labels
//! (they are unreliable: the MediaPipe APIs document opposite conventions and selfie
//! mirroring flips them), depend on metric scale, or panic on any input (NaN, zero-size
//! or collinear hands give `None` / `false`).
//!
//! ```
//! use gesturec::hands::normalise::{features, FEATURE_LEN};
//! let mut lm = [[0.0f64; 3]; 21];
//! for (i, p) in lm.iter_mut().enumerate() { *p = [0.01 * (i % 5) as f64, 0.02 * (i / 4) as f64, 0.001 * i as f64]; }
//! let f = features(&lm, [0.0, 0.0, 1.0]).expect("a hand with a palm has features");
//! assert_eq!(f.len(), FEATURE_LEN);
//! assert!(features(&[[0.0; 3]; 21], [0.0, 0.0, 1.0]).is_none());
//! ```

use crate::hands::landmarks::Landmarks;

/// Version of the feature layout; stored in the model metadata and checked when a model loads.
pub const FEATURE_VERSION: u32 = 1;

/// Landmarks 1..=20 in the hand frame (60), up in the hand frame (3), finger
/// straightness (5), fingertip distances (10), joint bend cosines (15).
pub const FEATURE_LEN: usize = 93;

/// Offsets of the feature groups in a row (see `docs/features.md`).
pub mod layout {
    /// Landmarks 1..=20, `[x, y, z]` each, in the canonical hand frame, divided by the palm size.
    pub const POINTS: usize = 0;
    /// The world's up direction in the canonical hand frame (unit vector).
    pub const UP: usize = 60;
    /// Per finger (thumb, index, middle, ring, pinky): base-to-tip distance / chain length.
    pub const STRAIGHTNESS: usize = 63;
    /// Distances between the 5 fingertips (10 pairs), divided by the palm size.
    pub const TIP_DISTANCES: usize = 68;
    /// Cosine of the angle between consecutive bones, 3 joints per finger.
    pub const BEND: usize = 78;
}

/// The five fingers' chains (thumb, index, middle, ring, pinky), base joint first.
pub const FINGERS: [[usize; 4]; 5] = [
    [1, 2, 3, 4],
    [5, 6, 7, 8],
    [9, 10, 11, 12],
    [13, 14, 15, 16],
    [17, 18, 19, 20],
];

#[inline]
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline]
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
#[inline]
fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// The canonical hand frame of a hand: origin at the wrist, axes as rows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HandFrame {
    /// x: radial (pinky → index side), y: distal (wrist → middle-finger knuckle),
    /// z: palmar (out of the palm), all in the input frame. Right-handed for a
    /// right hand; left-handed for a left hand, which mirrors it onto a right hand.
    pub axes: [[f64; 3]; 3],
    /// The palm size used as the unit of length (mean wrist-to-knuckle distance).
    pub palm: f64,
    /// True when the hand was mirrored (its geometry is that of a left hand).
    pub mirrored: bool,
}

/// Computes the canonical hand frame, or `None` for a degenerate hand.
///
/// Chirality is decided from the geometry only: with x = pinky→index and
/// y = wrist→knuckles, a right hand's palm side is x × y. The palm side is
/// recognised from where the thumb and the flexed fingers lie (both bend
/// towards the palm); when it is on the other side the hand is a left hand
/// and the x axis is reversed, which mirrors it onto a right hand.
pub fn hand_frame(lm: &Landmarks) -> Option<HandFrame> {
    for p in lm.iter() {
        if !(p[0].is_finite() && p[1].is_finite() && p[2].is_finite()) {
            return None;
        }
    }
    let w = lm[0];
    let palm =
        (norm(sub(lm[5], w)) + norm(sub(lm[9], w)) + norm(sub(lm[13], w)) + norm(sub(lm[17], w)))
            / 4.0;
    if palm.is_nan() || palm <= 1e-9 || !palm.is_finite() {
        return None;
    }
    // Distal axis: wrist → middle-finger knuckle.
    let y0 = sub(lm[9], w);
    let yn = norm(y0);
    if yn.is_nan() || yn <= 1e-6 * palm {
        return None;
    }
    let y = scale(y0, 1.0 / yn);
    // Radial axis: pinky knuckle → index knuckle, made orthogonal to y.
    let across = sub(lm[5], lm[17]);
    let xr = sub(across, scale(y, dot(across, y)));
    let xn = norm(xr);
    if xn.is_nan() || xn <= 1e-3 * palm {
        return None;
    }
    let x = scale(xr, 1.0 / xn);
    let mut z = cross(x, y);
    // Palm side: signed offsets of thumb and finger joints from the palm plane.
    // Thumb joints lie in front of the palm; flexed fingers curl towards it.
    let mut score = 0.0;
    for &i in &[2usize, 3, 4] {
        score += 1.0 * dot(sub(lm[i], w), z);
    }
    for f in &FINGERS[1..] {
        let base = lm[f[0]];
        for &i in &f[1..] {
            score += 1.0 * dot(sub(lm[i], base), z);
        }
    }
    let mirrored = score < 0.0;
    if mirrored {
        // A left hand: the palm side is -(x × y). Using z = palm side with x and y
        // unchanged gives a left-handed basis, i.e. the hand's coordinates are those
        // of its mirror image, a right hand.
        z = scale(z, -1.0);
    }
    Some(HandFrame {
        axes: [x, y, z],
        palm,
        mirrored,
    })
}

/// Writes the feature row of one hand into `out` (at least [`FEATURE_LEN`] values).
///
/// Returns false (and leaves `out` unspecified) for a degenerate hand or a
/// degenerate `up`, or when `out` is too short.
pub fn features_into(lm: &Landmarks, up: [f64; 3], out: &mut [f32]) -> bool {
    if out.len() < FEATURE_LEN {
        return false;
    }
    let upn = norm(up);
    if upn.is_nan() || upn <= 1e-12 || !upn.is_finite() {
        return false;
    }
    let Some(fr) = hand_frame(lm) else {
        return false;
    };
    let [x, y, z] = fr.axes;
    let inv = 1.0 / fr.palm;
    let w = lm[0];
    // Points in the hand frame.
    let mut p = [[0.0f64; 3]; 21];
    for i in 1..21 {
        let d = sub(lm[i], w);
        p[i] = [dot(d, x) * inv, dot(d, y) * inv, dot(d, z) * inv];
        let o = layout::POINTS + 3 * (i - 1);
        out[o] = p[i][0] as f32;
        out[o + 1] = p[i][1] as f32;
        out[o + 2] = p[i][2] as f32;
    }
    let u = scale(up, 1.0 / upn);
    out[layout::UP] = dot(u, x) as f32;
    out[layout::UP + 1] = dot(u, y) as f32;
    out[layout::UP + 2] = dot(u, z) as f32;
    // Straightness and bend cosines per finger (the chain starts at the wrist for the bend of the base joint).
    for (k, f) in FINGERS.iter().enumerate() {
        let chain = [p[0], p[f[0]], p[f[1]], p[f[2]], p[f[3]]];
        let mut len = 0.0;
        let mut bones = [[0.0f64; 3]; 4];
        let mut lens = [0.0f64; 4];
        for j in 0..4 {
            bones[j] = sub(chain[j + 1], chain[j]);
            lens[j] = norm(bones[j]);
        }
        for l in &lens[1..] {
            len += l;
        }
        let reach = norm(sub(chain[4], chain[1]));
        out[layout::STRAIGHTNESS + k] = if len > 1e-9 {
            (reach / len) as f32
        } else {
            0.0
        };
        for j in 0..3 {
            let (a, b) = (bones[j], bones[j + 1]);
            let n = lens[j] * lens[j + 1];
            out[layout::BEND + 3 * k + j] = if n > 1e-12 {
                (dot(a, b) / n) as f32
            } else {
                1.0
            };
        }
    }
    let tips = [4usize, 8, 12, 16, 20];
    let mut o = layout::TIP_DISTANCES;
    for a in 0..5 {
        for b in (a + 1)..5 {
            out[o] = norm(sub(p[tips[a]], p[tips[b]])) as f32;
            o += 1;
        }
    }
    out[..FEATURE_LEN].iter().all(|v| v.is_finite())
}

/// The feature row of one hand, or `None` for a degenerate hand (zero palm, NaN, collinear).
pub fn features(lm: &Landmarks, up: [f64; 3]) -> Option<[f32; FEATURE_LEN]> {
    let mut out = [0.0f32; FEATURE_LEN];
    if features_into(lm, up, &mut out) {
        Some(out)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plausible right hand: fingers up (+y), palm towards -z... built by hand.
    fn sample_hand() -> Landmarks {
        let mut lm = [[0.0; 3]; 21];
        lm[1] = [0.025, 0.02, 0.01];
        lm[2] = [0.045, 0.04, 0.02];
        lm[3] = [0.06, 0.06, 0.03];
        lm[4] = [0.07, 0.075, 0.035];
        let bases = [
            [0.025, 0.09, 0.0],
            [0.0, 0.095, 0.0],
            [-0.02, 0.09, 0.0],
            [-0.04, 0.08, 0.0],
        ];
        for (k, b) in bases.iter().enumerate() {
            let i = 5 + 4 * k;
            lm[i] = *b;
            // index straight, others curled towards +z
            let curled = k > 0;
            for j in 1..4 {
                let prev = lm[i + j - 1];
                lm[i + j] = if curled {
                    [
                        prev[0],
                        prev[1] + 0.02 * (1.0 - j as f64 * 0.45),
                        prev[2] + 0.02,
                    ]
                } else {
                    [prev[0], prev[1] + 0.025, prev[2]]
                };
            }
        }
        lm
    }

    #[test]
    fn degenerate_hands_give_none() {
        assert!(features(&[[0.0; 3]; 21], [0.0, 0.0, 1.0]).is_none());
        let mut lm = sample_hand();
        lm[7][1] = f64::NAN;
        assert!(features(&lm, [0.0, 0.0, 1.0]).is_none());
        assert!(features(&sample_hand(), [0.0, 0.0, 0.0]).is_none());
        let mut short = [0.0f32; 10];
        assert!(!features_into(&sample_hand(), [0.0, 0.0, 1.0], &mut short));
    }

    #[test]
    fn mirrored_hand_gives_same_features() {
        let lm = sample_hand();
        let a = features(&lm, [0.0, 0.0, 1.0]).unwrap();
        let mut m = lm;
        for p in m.iter_mut() {
            p[0] = -p[0];
        }
        let fr = hand_frame(&m).unwrap();
        assert_ne!(fr.mirrored, hand_frame(&lm).unwrap().mirrored);
        let b = features(&m, [0.0, 0.0, 1.0]).unwrap();
        for i in 0..FEATURE_LEN {
            assert!(
                (a[i] - b[i]).abs() < 1e-5,
                "feature {i}: {} vs {}",
                a[i],
                b[i]
            );
        }
    }
}
