//! A simulated operator who nudges the robot toward a desired trajectory.
//!
//! Takes: the robot as it currently runs (shape, parameters, position) and
//! the goal (shape, width, height, thickness), a seed, and noise settings.
//! Gives: a force sample for every sample time — sensor noise plus, now and
//! then, a half-sine nudge placed the way the seed's operator does it: pull
//! outward where a missing corner should be, push inward to collapse a
//! corner or along the intended hypotenuse, push back against the motion,
//! pull (or push) alternately on opposite sides to change a dimension, or
//! push along a side to elongate it. Timing, place, direction and strength
//! are noisy. The operator watches the robot between nudges (closed loop).
//! Must never: read the agents' internal state or the blackboard — it only
//! sees what a person would see, the robot's motion.

use crate::forces::Sample;
use crate::trajectory::{add, norm, scale, sub, Path, Robot, Shape, V2};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

/// What the operator wants the robot to do.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Goal {
    pub shape: Shape,
    pub width: f64,
    pub height: f64,
    pub thickness: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default)]
pub struct OperatorConfig {
    /// Nudge amplitude range (N).
    pub amplitude: [f64; 2],
    /// Nudge duration range (s).
    pub duration: [f64; 2],
    /// Duration range of a hold (pause gesture) (s).
    pub hold: [f64; 2],
    /// Standard deviation of the timing error (s).
    pub timing_sd: f64,
    /// Standard deviation of the place error along the path (m).
    pub place_sd: f64,
    /// Standard deviation of the direction error (degrees).
    pub direction_sd: f64,
    /// Pause after a nudge before planning the next one (s).
    pub gap: [f64; 2],
    /// Sensor noise per axis (N, standard deviation).
    pub noise_sd: f64,
    /// Parameter steps the agents use (to know when a dimension is reached).
    pub length_step: f64,
    pub thickness_step: f64,
}

impl Default for OperatorConfig {
    fn default() -> Self {
        OperatorConfig {
            amplitude: [6.0, 25.0],
            duration: [0.2, 0.8],
            hold: [2.0, 2.6],
            timing_sd: 0.1,
            place_sd: 0.01,
            direction_sd: 10.0,
            gap: [0.4, 1.5],
            noise_sd: 0.3,
            length_step: 0.05,
            thickness_step: 0.02,
        }
    }
}

/// A nudge the operator has decided on.
#[derive(Debug, Clone, Copy)]
struct Planned {
    start: f64,
    duration: f64,
    amplitude: f64,
    dir: V2,
}

/// The gesture before noise: where (arc on the current path, or now) and which way.
#[derive(Debug, Clone, Copy)]
struct Gesture {
    /// Arc length on the current path to aim at; `None` = right away (robot paused).
    at: Option<f64>,
    dir: V2,
    hold: bool,
}

pub struct Operator {
    pub goal: Goal,
    pub config: OperatorConfig,
    rng: ChaCha8Rng,
    planned: Option<Planned>,
    next_plan: f64,
    /// Counts gestures made toward the current sub-goal (for alternation).
    k: usize,
    /// Nudges applied so far.
    pub nudges: usize,
    /// Sub-goal the last gesture served (reset the alternation when it changes).
    last_kind: Option<(u8, Shape)>,
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-12);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn rotate(v: V2, deg: f64) -> V2 {
    let (s, c) = deg.to_radians().sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// Arc length at the middle-ish (fraction `u`) of segment `i`.
fn on_segment(path: &Path, i: usize, u: f64) -> f64 {
    let (a, b) = path.segment(i);
    path.segment_start(i) + u * norm(sub(b, a))
}

impl Operator {
    pub fn new(goal: Goal, config: OperatorConfig, seed: u64) -> Operator {
        Operator {
            goal,
            config,
            rng: ChaCha8Rng::seed_from_u64(seed),
            planned: None,
            next_plan: 0.5,
            k: 0,
            nudges: 0,
            last_kind: None,
        }
    }

    /// True when the robot runs the goal trajectory.
    pub fn satisfied(&self, robot: &Robot) -> bool {
        self.what_next(robot).is_none()
    }

    /// True while a nudge is planned or under way.
    pub fn busy(&self) -> bool {
        self.planned.is_some()
    }

    /// 0 shape, 1 width, 2 height, 3 thickness; with grow/shrink.
    fn what_next(&self, robot: &Robot) -> Option<(u8, bool)> {
        let p = robot.params();
        let g = &self.goal;
        if robot.shape() != g.shape {
            return Some((0, true));
        }
        let half = self.config.length_step / 2.0;
        if robot.shape() != Shape::Null {
            if (p.width - g.width).abs() > half {
                return Some((1, g.width > p.width));
            }
            if (p.height - g.height).abs() > half {
                return Some((2, g.height > p.height));
            }
            if robot.shape() == Shape::Cross
                && (p.thickness - g.thickness).abs() > self.config.thickness_step / 2.0
            {
                return Some((3, g.thickness > p.thickness));
            }
        }
        None
    }

    fn pick<T: Copy>(&mut self, xs: &[T]) -> Option<T> {
        if xs.is_empty() {
            None
        } else {
            Some(xs[self.k % xs.len()])
        }
    }

    fn u(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.rng.random::<f64>()
    }

    /// The gesture for a sub-goal, before noise.
    fn gesture(&mut self, robot: &Robot, kind: u8, grow: bool) -> Option<Gesture> {
        let path = robot.path().clone();
        let p = *robot.params();
        let c = p.center;
        let (w, h) = (p.width, p.height);
        let cur = robot.shape();
        let vertex = |i: usize| path.points[i % path.points.len()];
        let seg_dir = |i: usize| {
            let (a, b) = path.segment(i);
            let d = sub(b, a);
            scale(d, 1.0 / norm(d).max(1e-12))
        };
        let mid = self.u(0.35, 0.65);
        let at_vertex = |i: usize| path.segment_start(i);
        match kind {
            0 => {
                let goal = self.goal.shape;
                if cur == Shape::Null {
                    let sgn = if self.k.is_multiple_of(2) { 1.0 } else { -1.0 };
                    let dir = match goal {
                        Shape::Rectangle => [sgn, sgn],
                        Shape::Triangle => [-sgn, sgn],
                        Shape::Cross => [sgn, 0.0],
                        Shape::Pickplace => [0.0, sgn],
                        Shape::Null => return None,
                    };
                    return Some(Gesture {
                        at: None,
                        dir,
                        hold: false,
                    });
                }
                match goal {
                    Shape::Null => {
                        // hold the robot against its motion in the middle of a long side
                        let seg = self.longest_segments(&path);
                        let i = self.pick(&seg)?;
                        Some(Gesture {
                            at: Some(on_segment(&path, i, 0.3)),
                            dir: scale(seg_dir(i), -1.0),
                            hold: true,
                        })
                    }
                    Shape::Rectangle => {
                        if cur == Shape::Triangle {
                            // pull out on the hypotenuse toward the missing corner
                            let s = on_segment(&path, 1, self.u(0.3, 0.7));
                            let here = path.pose(s).pos;
                            let corner = add(c, [w / 2.0, h / 2.0]);
                            Some(Gesture {
                                at: Some(s),
                                dir: sub(corner, here),
                                hold: false,
                            })
                        } else {
                            // tug outward at corners (toward the corners of the rectangle)
                            let idx: Vec<usize> = match cur {
                                Shape::Cross => vec![3, 4, 6, 7, 9, 10, 0, 1],
                                _ => (0..path.points.len().min(4)).collect(),
                            };
                            let i = self.pick(&idx)?;
                            let v = vertex(i);
                            let r = sub(v, c);
                            // toward the corners of a very large square
                            let dir = [r[0].signum(), r[1].signum()];
                            Some(Gesture {
                                at: Some(at_vertex(i)),
                                dir,
                                hold: false,
                            })
                        }
                    }
                    Shape::Triangle => {
                        // collapse / push along the hypotenuse at corners not in quadrant III
                        let n = path.points.len();
                        let idx: Vec<usize> = (0..n)
                            .filter(|&i| {
                                let r = sub(vertex(i), c);
                                let outer = r[0].abs() > 0.4 * w || r[1].abs() > 0.4 * h;
                                outer && !(r[0] < 0.0 && r[1] < 0.0)
                            })
                            .collect();
                        let i = self.pick(&idx)?;
                        // inward along the diagonal toward the opposite corner
                        // (from bottom-right: toward top-left, along the hypotenuse)
                        let r = sub(vertex(i), c);
                        let dir = [-r[0].signum() * w, -r[1].signum() * h];
                        Some(Gesture {
                            at: Some(at_vertex(i)),
                            dir,
                            hold: false,
                        })
                    }
                    Shape::Cross => {
                        // notch the bottom-left corner inward
                        let n = path.points.len();
                        let i = (0..n).find(|&i| {
                            let r = sub(vertex(i), c);
                            r[0] < -0.4 * w && r[1] < -0.4 * h
                        })?;
                        Some(Gesture {
                            at: Some(at_vertex(i)),
                            dir: sub(c, vertex(i)),
                            hold: false,
                        })
                    }
                    Shape::Pickplace => {
                        // push back against the motion along a side
                        let seg = self.longest_segments(&path);
                        let i = self.pick(&seg)?;
                        Some(Gesture {
                            at: Some(on_segment(&path, i, mid)),
                            dir: scale(seg_dir(i), -1.0),
                            hold: false,
                        })
                    }
                }
            }
            1 | 2 => {
                let horizontal = kind == 1;
                let out = if grow { 1.0 } else { -1.0 };
                // sides perpendicular to the dimension: vertical sides for width
                let n = path.points.len();
                let mut sides: Vec<(usize, V2)> = Vec::new();
                for i in 0..n {
                    let (a, b) = path.segment(i);
                    let d = sub(b, a);
                    let m = scale(add(a, b), 0.5);
                    let r = sub(m, c);
                    let vertical_side = d[0].abs() < 1e-9;
                    let horizontal_side = d[1].abs() < 1e-9;
                    if horizontal && vertical_side && r[0].abs() > 0.4 * w {
                        sides.push((i, [r[0].signum() * out, 0.0]));
                    }
                    if !horizontal && horizontal_side && r[1].abs() > 0.4 * h {
                        sides.push((i, [0.0, r[1].signum() * out]));
                    }
                }
                // one class per side of the centre, alternating between them
                let mut classes: Vec<Vec<(usize, V2)>> = Vec::new();
                let pos: Vec<(usize, V2)> = sides
                    .iter()
                    .copied()
                    .filter(|(_, d)| d[0] + d[1] > 0.0)
                    .collect();
                let neg: Vec<(usize, V2)> = sides
                    .iter()
                    .copied()
                    .filter(|(_, d)| d[0] + d[1] < 0.0)
                    .collect();
                for cl in [pos, neg] {
                    if !cl.is_empty() {
                        classes.push(cl);
                    }
                }
                if grow && classes.len() < 2 {
                    // only one such side (the triangle): alternate with a push
                    // further along a side in the direction of motion (force A)
                    let mut a_class = Vec::new();
                    for i in 0..n {
                        let (a, b) = path.segment(i);
                        let d = sub(b, a);
                        let along_axis = if horizontal {
                            d[1].abs() < 1e-9
                        } else {
                            d[0].abs() < 1e-9
                        };
                        if along_axis && norm(d) > 0.5 * w.min(h) {
                            a_class.push((i, seg_dir(i)));
                        }
                    }
                    if !a_class.is_empty() {
                        classes.push(a_class);
                    }
                }
                let class = self
                    .pick(&classes.iter().map(|c| c.as_slice()).collect::<Vec<_>>())?
                    .to_vec();
                let (i, dir) = self.soonest(robot, &class, mid)?;
                Some(Gesture {
                    at: Some(on_segment(&path, i, mid)),
                    dir,
                    hold: false,
                })
            }
            _ => {
                // thickness: pull an arm's edge away from (or push toward) its axis
                if cur != Shape::Cross {
                    return None;
                }
                let out = if grow { 1.0 } else { -1.0 };
                let choice = [(2usize, [0.0, -out]), (8usize, [0.0, out])];
                let (i, dir) = self.pick(&choice)?;
                Some(Gesture {
                    at: Some(on_segment(&path, i, mid)),
                    dir,
                    hold: false,
                })
            }
        }
    }

    /// The candidate the robot reaches first (at fraction `u` of its segment).
    fn soonest(&self, robot: &Robot, cands: &[(usize, V2)], u: f64) -> Option<(usize, V2)> {
        let path = robot.path();
        cands.iter().copied().min_by(|a, b| {
            let da = path.wrap(on_segment(path, a.0, u) - robot.arc() - 0.1);
            let db = path.wrap(on_segment(path, b.0, u) - robot.arc() - 0.1);
            da.total_cmp(&db)
        })
    }

    fn longest_segments(&self, path: &Path) -> Vec<usize> {
        let n = path.points.len();
        let lens: Vec<f64> = (0..n)
            .map(|i| {
                let (a, b) = path.segment(i);
                norm(sub(b, a))
            })
            .collect();
        let max = lens.iter().copied().fold(0.0, f64::max);
        (0..n).filter(|&i| lens[i] >= 0.6 * max).collect()
    }

    fn plan(&mut self, t: f64, robot: &Robot) {
        let Some((kind, grow)) = self.what_next(robot) else {
            return;
        };
        let key = (kind * 2 + grow as u8, robot.shape());
        if self.last_kind != Some(key) {
            self.last_kind = Some(key);
            self.k = self.rng.random_range(0..4usize);
        }
        let Some(g) = self.gesture(robot, kind, grow) else {
            return;
        };
        let cfg = self.config.clone();
        let duration = if g.hold {
            self.u(cfg.hold[0], cfg.hold[1])
        } else {
            self.u(cfg.duration[0], cfg.duration[1])
        };
        let amplitude = self.u(cfg.amplitude[0], cfg.amplitude[1]);
        let dir = rotate(g.dir, cfg.direction_sd * gauss(&mut self.rng));
        let v = robot.params().speed;
        let centre_time = match g.at {
            None => t + 0.3,
            Some(s) => {
                let s = s + cfg.place_sd * gauss(&mut self.rng);
                let path = robot.path();
                let l = path.length();
                let mut ds = path.wrap(s - robot.arc());
                // a hold is centred a bit after the aim point; leave time to get ready
                let lead = duration / 2.0 + 0.2;
                while ds / v < lead {
                    ds += l;
                }
                t + ds / v
            }
        };
        let start = centre_time - duration / 2.0 + cfg.timing_sd * gauss(&mut self.rng);
        self.planned = Some(Planned {
            start: start.max(t),
            duration,
            amplitude,
            dir: scale(dir, 1.0 / norm(dir).max(1e-12)),
        });
    }

    /// The force the sensor reads at time `t` (call with increasing `t`).
    pub fn force(&mut self, t: f64, robot: &Robot) -> V2 {
        let noise = [
            self.config.noise_sd * gauss(&mut self.rng),
            self.config.noise_sd * gauss(&mut self.rng),
        ];
        if self.planned.is_none() && t >= self.next_plan {
            self.plan(t, robot);
        }
        let mut f = noise;
        if let Some(p) = self.planned {
            let u = (t - p.start) / p.duration;
            if u >= 1.0 {
                self.planned = None;
                self.nudges += 1;
                self.k += 1;
                let gap = self.u(self.config.gap[0], self.config.gap[1]);
                self.next_plan = t + gap;
            } else if u >= 0.0 {
                // a hold ramps up and stays; a nudge is a half sine
                let shape = if p.duration > 1.5 {
                    (u / 0.1).min(1.0).min((1.0 - u) / 0.1)
                } else {
                    (std::f64::consts::PI * u).sin()
                };
                f = add(f, scale(p.dir, p.amplitude * shape));
            }
        }
        f
    }
}

/// Writes a stand-alone stream: the operator nudging an open-loop copy of the
/// robot (so the stream can be replayed by `gesturec tactile`).
#[allow(clippy::too_many_arguments)]
/// With several goals the operator moves on to the next one 3 s after the
/// robot runs the current one.
pub fn synthesize(
    robot_shape: Shape,
    params: crate::trajectory::Params,
    goals: &[Goal],
    config: &crate::agents::Config,
    op: OperatorConfig,
    seed: u64,
    rate: f64,
    duration: f64,
) -> Result<Vec<Sample>, String> {
    let first = *goals.first().ok_or("no goal given")?;
    let mut session = crate::engine::Session::new(
        robot_shape,
        params,
        config,
        crate::engine::RunOptions::default(),
    )?;
    let mut operator = Operator::new(first, op, seed);
    let mut next_goal = 1;
    let mut reached_at: Option<f64> = None;
    let mut out = Vec::new();
    let mut events = Vec::new();
    let n = (duration * rate).ceil() as usize;
    for i in 0..=n {
        let t = i as f64 / rate;
        if next_goal < goals.len() && !operator.busy() && operator.satisfied(session.robot()) {
            let since = *reached_at.get_or_insert(t);
            if t - since >= 3.0 {
                operator.goal = goals[next_goal];
                next_goal += 1;
                reached_at = None;
            }
        } else {
            reached_at = None;
        }
        let f = operator.force(t, session.robot());
        let s = Sample { t, f };
        session.push_sample(&s, &mut events);
        events.clear();
        out.push(s);
    }
    Ok(out)
}
