//! Arena: the synthesizer of test arenas (a seeded simulation of the thesis's
//! set-up, chapter 4).
//!
//! Takes: a seed, a robot layout, the block of robots to circle, the command
//! and the tracker model (pixel noise, dropouts, outliers, frame jitter). Gives:
//! an arena in the input format plus its ground truth. A user (eye height, arm
//! length) stands at the origin facing +y (the user's right is +x); robots
//! stand on the floor on a polar grid in front of the user, each with a pinhole
//! camera low on its body looking up at the user. The hand is always on the
//! eye-hand line of the point being aimed at: during the selection the aimed
//! point runs once around a closed curve that contains the intended robots'
//! cameras and no other camera (so the line sweeps a closed curve on the floor
//! around them), then the hand points to a target on the user's left or right.
//! Face and hand are projected into every robot's image. Never: reads the
//! clock or OS randomness (same seed, same arena), or leaks the ground truth
//! into the frames.

use crate::command::Direction;
use crate::input::{Arena, Face, Frame, RobotInput};
use crate::rng::Rng;
use serde::Serialize;
use std::f64::consts::{PI, TAU};

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn mul(a: V3, k: f64) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross3(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
fn unit(a: V3) -> V3 {
    let n = norm(a);
    if n > 0.0 {
        mul(a, 1.0 / n)
    } else {
        a
    }
}
fn lerp(a: V3, b: V3, s: f64) -> V3 {
    add(a, mul(sub(b, a), s))
}
/// Minimum-jerk progress 0 -> 1.
fn minjerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// Robots on a polar grid around the user: `rows` arcs at radii r0, r0+dr, ...,
/// `cols` robots per arc at azimuths spaced `dphi` radians, centred on the
/// user's forward direction. Column 0 is farthest to the user's left.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Layout {
    pub rows: usize,
    pub cols: usize,
    pub r0: f64,
    pub dr: f64,
    pub dphi: f64,
}

impl Layout {
    /// The thesis's four robots side by side, 2 m in front of the user, about
    /// 0.6 m apart (Table 4.1; robot 1 is farthest to the user's left).
    pub fn thesis() -> Self {
        Layout {
            rows: 1,
            cols: 4,
            r0: 2.0,
            dr: 0.8,
            dphi: 0.3,
        }
    }
    /// 20 robots: two arcs of ten.
    pub fn twenty() -> Self {
        Layout {
            rows: 2,
            cols: 10,
            r0: 1.5,
            dr: 0.5,
            dphi: 0.19,
        }
    }
    /// 100 robots: five arcs of twenty.
    pub fn hundred() -> Self {
        Layout {
            rows: 5,
            cols: 20,
            r0: 1.3,
            dr: 0.35,
            dphi: 0.125,
        }
    }
    pub fn count(&self) -> usize {
        self.rows * self.cols
    }
    pub fn id(&self, row: usize, col: usize) -> String {
        format!("r{}", row * self.cols + col + 1)
    }
}

/// The tracker and camera model.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Sensor {
    pub width: f64,
    pub height: f64,
    pub focal_px: f64,
    /// Camera height above the floor (m).
    pub camera_height: f64,
    /// Gaussian pixel noise (sigma, px) on hand and face positions.
    pub noise_px: f64,
    /// Relative noise on the face box size.
    pub size_noise: f64,
    pub hand_dropout: f64,
    pub face_dropout: f64,
    /// Probability that the hand tracker jumps to a wrong blob: half of these
    /// outliers are the face, half anywhere in the image.
    pub outlier_rate: f64,
    /// Probability that the face detector fires somewhere else (a random
    /// place and size).
    pub face_outlier_rate: f64,
    /// Frame rate and timing jitter (s), probability a frame is dropped.
    pub rate_hz: f64,
    pub jitter_s: f64,
    pub frame_drop: f64,
    /// Robot position jitter on the floor (m, uniform +-).
    pub position_jitter: f64,
    /// Variant knobs (issue 16, sixth session: what an independent arena
    /// builder could choose). All off by default, and off they leave every
    /// random draw as it was (the same seed gives the same arena).
    /// AR(1) coefficient per frame of the detection noise (0 = white); the
    /// stationary sigma stays `noise_px`.
    pub noise_ar: f64,
    /// A constant offset of the hand detector's box centre against the face
    /// detector's (in face sizes, +u right, +v down in the image).
    pub hand_bias: [f64; 2],
    /// Gaussian error of the frame's time stamp against its capture time (s).
    pub stamp_jitter_s: f64,
    /// Probability per frame that the hand tracker starts a dropout of
    /// `burst_len` frames (inclusive range).
    pub burst_rate: f64,
    pub burst_len: (usize, usize),
}

impl Default for Sensor {
    fn default() -> Self {
        Sensor {
            width: 640.0,
            height: 480.0,
            focal_px: 500.0,
            camera_height: 0.3,
            noise_px: 3.0,
            size_noise: 0.04,
            hand_dropout: 0.05,
            face_dropout: 0.05,
            outlier_rate: 0.005,
            face_outlier_rate: 0.0,
            rate_hz: 30.0,
            jitter_s: 0.004,
            frame_drop: 0.02,
            position_jitter: 0.03,
            noise_ar: 0.0,
            hand_bias: [0.0, 0.0],
            stamp_jitter_s: 0.0,
            burst_rate: 0.0,
            burst_len: (5, 10),
        }
    }
}

/// What to synthesize.
#[derive(Debug, Clone, Serialize)]
pub struct Scenario {
    pub seed: u64,
    pub layout: Layout,
    pub sensor: Sensor,
    /// Inclusive row and column ranges of the circled block.
    pub rows: (usize, usize),
    pub cols: (usize, usize),
    pub command: Direction,
    /// How long the user waits after circling before pointing (s); the
    /// robots' selection interval should fit in it.
    pub wait_after_circle: f64,
    /// The user's motion.
    pub user: UserModel,
}

/// How the user draws and points.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct UserModel {
    /// Turns of the circle (uniform in this range).
    pub turns: (f64, f64),
    /// Half-axes of the curve in grid steps beyond the block's half-size
    /// (uniform in +-this, independently per axis: eccentricity and size vary
    /// while the curve still passes between the block and its neighbours).
    pub axis_play: f64,
    /// Probability of a pause mid-circle and (separately) mid-pointing.
    pub hesitate: f64,
    /// Seconds per turn of the circle (uniform in this range) instead of the
    /// default drawing speed of 0.3-0.5 m/s at the hand.
    pub turn_time: Option<(f64, f64)>,
}

impl Default for UserModel {
    fn default() -> Self {
        UserModel {
            turns: (0.94, 1.12),
            axis_play: 0.0,
            hesitate: 0.0,
            turn_time: None,
        }
    }
}

impl UserModel {
    /// The harder user of issue 16: 1 to 1.5 turns, sizes and eccentricities
    /// that vary, pauses.
    pub fn hard() -> Self {
        UserModel {
            turns: (1.0, 1.5),
            axis_play: 0.2,
            hesitate: 0.5,
            turn_time: None,
        }
    }
}

impl Sensor {
    /// The harder tracker of issue 16 (the noise and the frame rate are set
    /// by the caller): 10 % dropped detections, 2 % outliers (hand to the face
    /// or elsewhere; face elsewhere).
    pub fn hard(noise_px: f64, rate_hz: f64, camera_height: f64) -> Self {
        Sensor {
            noise_px,
            rate_hz,
            camera_height,
            hand_dropout: 0.10,
            face_dropout: 0.10,
            outlier_rate: 0.02,
            face_outlier_rate: 0.02,
            ..Sensor::default()
        }
    }
}

/// The ground truth of a synthesized arena.
#[derive(Debug, Clone, Serialize)]
pub struct Truth {
    pub selected: Vec<String>,
    pub command: Direction,
    pub seed: u64,
    pub eye_height: f64,
    pub arm_length: f64,
    /// Robot floor positions (x to the user's right, y forward), in id order.
    pub positions: Vec<(String, [f64; 2])>,
    /// When the circle was drawn and when the pointing ended.
    pub circle: (f64, f64),
    pub point: (f64, f64),
}

struct Camera {
    c: V3,
    r: V3,
    d: V3,
    f: V3,
}

impl Camera {
    fn looking_at(c: V3, target: V3) -> Camera {
        let f = unit(sub(target, c));
        let r = unit(cross3(f, [0.0, 0.0, 1.0]));
        let d = cross3(f, r);
        Camera { c, r, d, f }
    }
    /// Pixel position and depth, if in front of the camera.
    fn project(&self, p: V3, s: &Sensor) -> Option<(f64, f64, f64)> {
        let q = sub(p, self.c);
        let z = dot(q, self.f);
        if z < 0.05 {
            return None;
        }
        let u = s.width / 2.0 + s.focal_px * dot(q, self.r) / z;
        let v = s.height / 2.0 + s.focal_px * dot(q, self.d) / z;
        Some((u, v, z))
    }
}

/// The superellipse exponent: as round as possible while the corner robots of
/// the block stay well inside.
fn exponent(kr: usize, kc: usize) -> f64 {
    let x = (kr as f64 - 1.0) / kr as f64;
    let y = (kc as f64 - 1.0) / kc as f64;
    let mut p = 3.0;
    while p < 24.0 && x.powf(p) + y.powf(p) > 0.55 {
        p += 0.5;
    }
    p
}

/// Synthesize an arena and its ground truth.
pub fn synthesize(sc: &Scenario) -> (Arena, Truth) {
    let lay = sc.layout;
    let sen = sc.sensor;
    let mut rng = Rng::derive(sc.seed, 1);
    let eye_h = rng.range(1.5, 1.75);
    let arm = rng.range(0.6, 0.72);
    let eye: V3 = [0.0, 0.0, eye_h];
    let face_pt: V3 = [0.0, 0.02, eye_h - 0.02];
    let ch = sen.camera_height;

    // Robots.
    let mut robots: Vec<(String, V3)> = Vec::new();
    for row in 0..lay.rows {
        for col in 0..lay.cols {
            let r = lay.r0 + lay.dr * row as f64;
            let phi = (col as f64 - (lay.cols as f64 - 1.0) / 2.0) * lay.dphi;
            let j = sen.position_jitter;
            let x = r * phi.sin() + rng.range(-j, j);
            let y = r * phi.cos() + rng.range(-j, j);
            robots.push((lay.id(row, col), [x, y, ch]));
        }
    }
    let (ra, rb) = (
        sc.rows.0.min(lay.rows - 1),
        sc.rows.1.min(lay.rows - 1).max(sc.rows.0.min(lay.rows - 1)),
    );
    let (ca, cb) = (
        sc.cols.0.min(lay.cols - 1),
        sc.cols.1.min(lay.cols - 1).max(sc.cols.0.min(lay.cols - 1)),
    );
    let kr = rb - ra + 1;
    let kc = cb - ca + 1;
    let rc = lay.r0 + lay.dr * (ra + rb) as f64 / 2.0;
    let um = sc.user;
    let play = um.axis_play.clamp(0.0, 0.45);
    // With a single row the radial size is free (no neighbours behind or in front).
    let hr = if lay.rows == 1 {
        lay.dr * rng.range(0.5 - 0.75 * play, 0.5 + play)
    } else {
        lay.dr * (kr as f64 / 2.0 + rng.range(-play, play))
    };
    let phic = ((ca + cb) as f64 / 2.0 - (lay.cols as f64 - 1.0) / 2.0) * lay.dphi;
    let hphi = lay.dphi * (kc as f64 / 2.0 + rng.range(-play, play));
    let p = exponent(kr, kc);
    // Hand-drawn wobble: a low-frequency radial perturbation, small against
    // the half spacing between robots.
    let wob_a = [rng.range(-0.04, 0.04), rng.range(-0.04, 0.04)];
    let wob_ph = [rng.range(0.0, TAU), rng.range(0.0, TAU)];
    let curve = |tau: f64| -> V3 {
        let (c, s) = (tau.cos(), tau.sin());
        let g = |x: f64| x.signum() * x.abs().powf(2.0 / p);
        let w = 1.0
            + wob_a[0] * (2.0 * tau + wob_ph[0]).sin()
            + wob_a[1] * (3.0 * tau + wob_ph[1]).sin();
        let r = rc + hr * g(c) * w;
        let phi = phic + hphi * g(s) * w;
        [r * phi.sin(), r * phi.cos(), ch]
    };
    // Aimed point -> hand on the eye-hand line, at (nearly) arm's length.
    let reach_wobble = rng.range(0.0, TAU);
    let hand_on_line = |q: V3, t: f64| -> V3 {
        let s = arm * (0.93 + 0.04 * (1.3 * t + reach_wobble).sin());
        add(eye, mul(unit(sub(q, eye)), s))
    };

    // Timeline.
    let rest: V3 = [0.22, 0.06, eye_h - 0.78];
    let t_raise = rng.range(1.2, 1.8);
    let d_raise = rng.range(0.5, 0.75);
    let aim_hold = rng.range(0.0, 0.4);
    let tau0 = rng.range(0.0, TAU);
    let dir = if rng.chance(0.5) { 1.0 } else { -1.0 };
    let turns = rng.range(um.turns.0, um.turns.1.max(um.turns.0));
    // Hesitations: (progress where the pause begins, its duration).
    let pause_c = if rng.chance(um.hesitate) {
        (rng.range(0.3, 0.7), rng.range(0.2, 0.6))
    } else {
        (0.5, 0.0)
    };
    let pause_p = if rng.chance(um.hesitate) {
        (rng.range(0.35, 0.65), rng.range(0.2, 0.5))
    } else {
        (0.5, 0.0)
    };
    // Loop length at the hand, to set a natural drawing speed.
    let mut hand_len = 0.0;
    let mut prev = hand_on_line(curve(tau0), 0.0);
    for k in 1..=200 {
        let h = hand_on_line(curve(tau0 + dir * TAU * k as f64 / 200.0), 0.0);
        hand_len += norm(sub(h, prev));
        prev = h;
    }
    let speed = rng.range(0.3, 0.5);
    let d_circle = match um.turn_time {
        // The same draw, used as a uniform variate for the time per turn.
        Some((a, b)) => turns * (a + (b - a).max(0.0) * (speed - 0.3) / 0.2),
        None => (turns * hand_len / speed).clamp(1.5, 5.0),
    } + pause_c.1;
    let t_c0 = t_raise + d_raise + aim_hold;
    let t_c1 = t_c0 + d_circle;
    let t_p0 = t_c1 + sc.wait_after_circle + rng.range(0.0, 0.4);
    let d_point = rng.range(0.5, 0.8) + pause_p.1;
    let t_p1 = t_p0 + d_point;
    let t_l0 = t_p1 + rng.range(1.0, 1.5);
    let t_l1 = t_l0 + rng.range(0.6, 0.8);
    let t_end = t_l1 + 3.0;
    let side = match sc.command {
        Direction::Left => -1.0,
        Direction::Right => 1.0,
    };
    let target: V3 = [side * rng.range(1.8, 2.6), rng.range(-0.2, 0.4), 0.0];
    let point_hand = add(eye, mul(unit(sub(target, eye)), arm * 0.95));
    let circle_at = |s: f64, t: f64| -> V3 {
        let pr = 0.8 * s + 0.2 * (s - (TAU * s).sin() / TAU);
        hand_on_line(curve(tau0 + dir * TAU * turns * pr), t)
    };
    // Time warp of a motion of duration d with a pause (at progress a, for p s).
    let warp = |x: f64, d: f64, (a, p): (f64, f64)| -> f64 {
        let x = x.clamp(0.0, 1.0);
        let moving = (d - p).max(1e-6);
        let e = x * d;
        let ta = a * moving;
        if e < ta {
            e / moving
        } else if e < ta + p {
            a
        } else {
            (e - p) / moving
        }
    };
    let start_hand = circle_at(0.0, t_c0);
    let end_hand = circle_at(1.0, t_c1);
    let hand_at = |t: f64| -> V3 {
        if t < t_raise {
            rest
        } else if t < t_raise + d_raise {
            lerp(rest, start_hand, minjerk((t - t_raise) / d_raise))
        } else if t < t_c0 {
            start_hand
        } else if t < t_c1 {
            circle_at(warp((t - t_c0) / d_circle, d_circle, pause_c), t)
        } else if t < t_p0 {
            end_hand
        } else if t < t_p1 {
            lerp(
                end_hand,
                point_hand,
                minjerk(warp((t - t_p0) / d_point, d_point, pause_p)),
            )
        } else if t < t_l0 {
            point_hand
        } else if t < t_l1 {
            lerp(point_hand, rest, minjerk((t - t_l0) / (t_l1 - t_l0)))
        } else {
            rest
        }
    };

    // Frames per robot.
    let aim: V3 = [0.0, 0.0, eye_h - 0.25];
    let mut inputs = Vec::new();
    for (ri, (id, c)) in robots.iter().enumerate() {
        let mut rr = Rng::derive(sc.seed, 1000 + ri as u64);
        let cam = Camera::looking_at(*c, aim);
        let face_latency = rr.range(0.2, 1.0);
        let offset = rr.range(0.0, 1.0 / sen.rate_hz);
        let mut frames: Vec<Frame> = Vec::new();
        let n = (t_end * sen.rate_hz).ceil() as usize;
        // The variant knobs draw from their own stream, so with them off the
        // arena is the same as before they existed.
        let mut vr = Rng::derive(sc.seed, 50_000 + ri as u64);
        let a = sen.noise_ar.clamp(0.0, 0.999);
        let innov = (1.0 - a * a).sqrt();
        // AR(1) noise of face u, v and hand u, v, advanced every frame.
        let mut ar = [0.0f64; 4];
        if a > 0.0 {
            for e in ar.iter_mut() {
                *e = vr.gauss(sen.noise_px);
            }
        }
        let mut burst_left = 0usize;
        let mut last_true_t = f64::NEG_INFINITY;
        for k in 0..n {
            if a > 0.0 {
                for e in ar.iter_mut() {
                    *e = a * *e + innov * vr.gauss(sen.noise_px);
                }
            }
            let in_burst = if burst_left > 0 {
                burst_left -= 1;
                true
            } else if sen.burst_rate > 0.0 && vr.chance(sen.burst_rate) {
                let (lo, hi) = (
                    sen.burst_len.0.max(1),
                    sen.burst_len.1.max(sen.burst_len.0.max(1)),
                );
                burst_left = lo + vr.below(hi - lo + 1) - 1;
                true
            } else {
                false
            };
            if rr.chance(sen.frame_drop) {
                continue;
            }
            let mut t = offset + k as f64 / sen.rate_hz + rr.gauss(sen.jitter_s);
            if sen.stamp_jitter_s > 0.0 {
                // Capture time in order; the stamp carries the error.
                let tc = t.max(last_true_t + 1e-3).max(0.0);
                last_true_t = tc;
                t = tc;
            } else if let Some(last) = frames.last() {
                t = t.max(last.t + 1e-3);
            }
            t = t.max(0.0);
            let stamp = if sen.stamp_jitter_s > 0.0 {
                let s = t + vr.gauss(sen.stamp_jitter_s);
                match frames.last() {
                    Some(l) => s.max(l.t + 1e-3),
                    None => s.max(0.0),
                }
            } else {
                t
            };
            let fp = cam.project(face_pt, &sen);
            let hp = cam.project(hand_at(t), &sen);
            let in_img = |u: f64, v: f64| u >= 0.0 && v >= 0.0 && u < sen.width && v < sen.height;
            let face_seen = t >= face_latency && !rr.chance(sen.face_dropout);
            let face_wrong = rr.chance(sen.face_outlier_rate);
            let face = match fp {
                Some((_, _, z)) if face_seen && face_wrong => Some(Face {
                    u: rr.range(0.0, sen.width),
                    v: rr.range(0.0, sen.height),
                    size: (sen.focal_px * 0.16 / z) * rr.range(0.5, 1.5),
                }),
                Some((u, v, z)) if in_img(u, v) && face_seen => {
                    let (nu, nv) = (rr.gauss(sen.noise_px), rr.gauss(sen.noise_px));
                    let (nu, nv) = if a > 0.0 { (ar[0], ar[1]) } else { (nu, nv) };
                    Some(Face {
                        u: u + nu,
                        v: v + nv,
                        size: (sen.focal_px * 0.16 / z) * (1.0 + rr.gauss(sen.size_noise)),
                    })
                }
                _ => None,
            };
            // The hand detector's box centre offset, in face sizes at the
            // face's distance.
            let bias = match fp {
                Some((_, _, z)) => {
                    let fs = sen.focal_px * 0.16 / z;
                    [sen.hand_bias[0] * fs, sen.hand_bias[1] * fs]
                }
                None => [0.0, 0.0],
            };
            let hp = hp.map(|(u, v, z)| (u + bias[0], v + bias[1], z));
            let hand = match hp {
                Some(_) if in_burst => None,
                Some((u, v, _)) if in_img(u, v) && !rr.chance(sen.hand_dropout) => {
                    if rr.chance(sen.outlier_rate) {
                        match fp {
                            Some((fu, fv, _)) if rr.chance(0.5) => {
                                Some([fu + rr.gauss(sen.noise_px), fv + rr.gauss(sen.noise_px)])
                            }
                            _ => Some([rr.range(0.0, sen.width), rr.range(0.0, sen.height)]),
                        }
                    } else {
                        let (nu, nv) = (rr.gauss(sen.noise_px), rr.gauss(sen.noise_px));
                        let (nu, nv) = if a > 0.0 { (ar[2], ar[3]) } else { (nu, nv) };
                        Some([u + nu, v + nv])
                    }
                }
                _ => None,
            };
            frames.push(Frame {
                t: stamp,
                face,
                hand,
            });
        }
        inputs.push(RobotInput {
            id: id.clone(),
            frames,
            skipped: Vec::new(),
        });
    }
    let mut selected = Vec::new();
    for row in ra..=rb {
        for col in ca..=cb {
            selected.push(lay.id(row, col));
        }
    }
    let truth = Truth {
        selected,
        command: sc.command,
        seed: sc.seed,
        eye_height: eye_h,
        arm_length: arm,
        positions: robots
            .iter()
            .map(|(id, c)| (id.clone(), [c[0], c[1]]))
            .collect(),
        circle: (t_c0, t_c1),
        point: (t_p0, t_p1),
    };
    let _ = PI;
    (
        Arena {
            width: sen.width,
            height: sen.height,
            robots: inputs,
        },
        truth,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sc(seed: u64) -> Scenario {
        Scenario {
            seed,
            layout: Layout::thesis(),
            sensor: Sensor::default(),
            rows: (0, 0),
            cols: (1, 2),
            command: Direction::Left,
            wait_after_circle: 1.3,
            user: UserModel::default(),
        }
    }

    #[test]
    fn deterministic_for_a_seed() {
        let (a, _) = synthesize(&sc(5));
        let (b, _) = synthesize(&sc(5));
        assert_eq!(a, b);
        let (c, _) = synthesize(&sc(6));
        assert_ne!(a, c);
    }

    #[test]
    fn frames_are_in_time_order_and_faces_scale_with_distance() {
        let (a, t) = synthesize(&sc(1));
        assert_eq!(t.selected, vec!["r2".to_string(), "r3".to_string()]);
        for r in &a.robots {
            assert!(r.frames.windows(2).all(|w| w[0].t < w[1].t));
            let faces: Vec<f64> = r
                .frames
                .iter()
                .filter_map(|f| f.face.map(|x| x.size))
                .collect();
            assert!(faces.len() > 100);
            let mean = faces.iter().sum::<f64>() / faces.len() as f64;
            // 0.16 m face, 500 px focal length, about 2.4 m away
            assert!(mean > 25.0 && mean < 45.0, "{mean}");
        }
    }

    /// The variant knobs: AR(1) noise keeps its sigma and is correlated
    /// frame to frame; a dropout burst removes runs of hand detections.
    #[test]
    fn correlated_noise_and_dropout_bursts() {
        let mut s = sc(3);
        s.sensor.noise_px = 5.0;
        s.sensor.hand_dropout = 0.0;
        s.sensor.face_dropout = 0.0;
        s.sensor.frame_drop = 0.0;
        s.sensor.outlier_rate = 0.0;
        s.sensor.size_noise = 0.0;
        let face_devs = |s: &Scenario| -> Vec<f64> {
            let (a, _) = synthesize(s);
            let r = &a.robots[0];
            let us: Vec<f64> = r
                .frames
                .iter()
                .filter_map(|f| f.face.map(|x| x.u))
                .collect();
            let m = us.iter().sum::<f64>() / us.len() as f64;
            us.iter().map(|u| u - m).collect()
        };
        let stats = |d: &[f64]| {
            let var = d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64;
            let lag1 = d.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / (d.len() - 1) as f64;
            (var.sqrt(), lag1 / var)
        };
        let (sd0, rho0) = stats(&face_devs(&s));
        assert!((sd0 - 5.0).abs() < 0.6 && rho0.abs() < 0.15, "{sd0} {rho0}");
        s.sensor.noise_ar = 0.8;
        let (sd1, rho1) = stats(&face_devs(&s));
        assert!(
            (sd1 - 5.0).abs() < 1.5 && (rho1 - 0.8).abs() < 0.12,
            "{sd1} {rho1}"
        );
        s.sensor.noise_ar = 0.0;
        s.sensor.burst_rate = 0.02;
        s.sensor.burst_len = (5, 10);
        let (a, _) = synthesize(&s);
        let mut longest = 0;
        let mut run = 0;
        for f in &a.robots[1].frames {
            run = if f.hand.is_none() { run + 1 } else { 0 };
            longest = longest.max(run);
        }
        assert!((5..=30).contains(&longest), "{longest}");
    }

    #[test]
    fn users_left_shows_on_image_right() {
        let mut s = sc(2);
        s.sensor.noise_px = 0.0;
        s.sensor.hand_dropout = 0.0;
        s.sensor.outlier_rate = 0.0;
        let (a, t) = synthesize(&s);
        // While pointing to the user's left, a robot in front sees the hand to
        // the right of the face.
        let r = &a.robots[1];
        let f = r
            .frames
            .iter()
            .find(|f| f.t > t.point.1 + 0.2 && f.face.is_some() && f.hand.is_some())
            .unwrap();
        assert!(f.hand.unwrap()[0] > f.face.unwrap().u);
    }
}
