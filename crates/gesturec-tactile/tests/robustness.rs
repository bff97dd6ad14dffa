//! The "Done when" scenarios under the variations an outside operator may
//! bring: sample rates, amplitudes (5–30 N), durations (0.2–1 s), sizes,
//! directions (toward the missing corner, toward the diagonal, along the
//! side's normal), and places along the hypotenuse. Streams are built here
//! by hand from the contract's geometry (the crate's `trajectory` is used
//! only to know where the robot is, including after a change: the new path
//! starts at its point nearest to the robot).
//!
//! A quick subset runs by default; the full sweep is
//! `cargo test --release -p gesturec-tactile --test robustness -- --ignored`.

use gesturec_tactile::agents::Config;
use gesturec_tactile::engine::{Event, RunOptions, Session};
use gesturec_tactile::forces::Sample;
use gesturec_tactile::trajectory::{Params, Robot, Shape};

/// One hand-placed impulse, aimed by a rule evaluated when it starts.
#[derive(Clone, Copy)]
enum Aim {
    /// Pull from the robot toward the top-right corner of the bounding box.
    TowardTopRight,
    /// Pull along (1, 1).
    Diagonal,
    /// Pull along the hypotenuse's outward normal (h, w).
    HypNormal,
    /// Push from the robot toward the centre.
    TowardCentre,
    /// Push toward the top-left corner.
    TowardTopLeft,
    /// Horizontal, away from the centre.
    OutX,
}

struct Variation {
    rate: f64,
    amp: f64,
    dur: f64,
    w: f64,
    h: f64,
    aim: Aim,
    /// Fraction along the hypotenuse for the triangle pulls.
    u: f64,
    per_lap: bool,
    /// 0 half sine, 1 trapezoid (10% ramps), 2 square pulse.
    profile: u8,
}

struct Sim {
    session: Session,
    shadow: Robot,
    t: f64,
    rate: f64,
    profile: u8,
    events: Vec<Event>,
    all: Vec<Event>,
}

impl Sim {
    fn new(shape: Shape, p: Params, rate: f64) -> Sim {
        Sim {
            session: Session::new(shape, p, &Config::default_config(), RunOptions::default())
                .unwrap(),
            shadow: Robot::new(shape, p),
            t: 0.0,
            rate,
            profile: 0,
            events: Vec::new(),
            all: Vec::new(),
        }
    }
    fn step(&mut self, f: [f64; 2]) {
        let s = Sample { t: self.t, f };
        self.session.push_sample(&s, &mut self.events);
        // the outside operator's own model of the robot: the contract geometry
        // and the changes it has seen announced
        self.shadow.advance_to(self.t);
        for e in &self.events {
            match e {
                Event::Shape { to, .. } => {
                    let p = *self.shadow.params();
                    self.shadow.change(*to, p);
                }
                Event::Param { name, to, .. } => {
                    let mut p = *self.shadow.params();
                    match name.as_str() {
                        "width" => p.width = *to,
                        "height" => p.height = *to,
                        _ => p.thickness = *to,
                    }
                    let s = self.shadow.shape();
                    self.shadow.change(s, p);
                }
                _ => {}
            }
        }
        self.all.append(&mut self.events);
        self.t += 1.0 / self.rate;
    }
    fn idle_until(&mut self, t: f64) {
        while self.t < t {
            let ripple = [0.3 * (self.t * 41.0).sin(), 0.3 * (self.t * 29.0).cos()];
            self.step(ripple);
        }
    }
    /// Waits until `pred(position)` holds, then applies a half-sine impulse
    /// centred `dur/2` later with the direction `dir(position)`.
    fn nudge_when(
        &mut self,
        pred: impl Fn([f64; 2]) -> bool,
        dir: impl Fn([f64; 2]) -> [f64; 2],
        amp: f64,
        dur: f64,
    ) -> Result<(), String> {
        let limit = self.t + 60.0;
        while !pred(self.shadow.predict(self.t + dur / 2.0).pos) {
            self.idle_until(self.t + 1.0 / self.rate);
            if self.t > limit {
                return Err(format!(
                    "position never reached on the {}",
                    self.shadow.shape()
                ));
            }
        }
        let mid = self.shadow.predict(self.t + dur / 2.0).pos;
        let d = dir(mid);
        let k = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let t0 = self.t;
        while self.t < t0 + dur {
            let u = (self.t - t0) / dur;
            let a = amp
                * match self.profile {
                    0 => (std::f64::consts::PI * u).sin(),
                    1 => (u / 0.1).min(1.0).min((1.0 - u) / 0.1),
                    _ => 1.0,
                };
            self.step([a * d[0] / k + 0.2, a * d[1] / k]);
        }
        self.idle_until(self.t + 0.5);
        Ok(())
    }
    fn finish(mut self) -> Vec<Event> {
        self.session.finish(&mut self.all);
        self.all
    }
    fn shape(&self) -> Shape {
        self.session.robot().shape()
    }
}

fn near(a: [f64; 2], b: [f64; 2], r: f64) -> bool {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt() < r
}

/// Triangle → rectangle → triangle in one stream, as in the seed's figure 8.
fn seed_round_trip(v: &Variation) -> Result<(), String> {
    let p = Params {
        width: v.w,
        height: v.h,
        ..Params::default()
    };
    let (a, b) = (v.w / 2.0, v.h / 2.0);
    let mut sim = Sim::new(Shape::Triangle, p, v.rate);
    sim.profile = v.profile;
    sim.idle_until(1.0);
    let hyp_point = [a - v.u * v.w, -b + v.u * v.h];
    let aim = v.aim;
    let outward = move |pos: [f64; 2]| match aim {
        Aim::TowardTopRight => [a - pos[0], b - pos[1]],
        Aim::Diagonal => [1.0, 1.0],
        _ => [v.h, v.w],
    };
    for k in 0..2 {
        if sim.shape() == Shape::Rectangle {
            break;
        }
        let u = if v.per_lap {
            v.u
        } else {
            v.u + 0.25 * k as f64 - 0.1
        };
        let target = [a - u * v.w, -b + u * v.h];
        sim.nudge_when(|pos| near(pos, target, 0.01), outward, v.amp, v.dur)?;
    }
    let _ = hyp_point;
    sim.idle_until(sim.t + 1.0);
    if sim.shape() != Shape::Rectangle {
        let log: Vec<String> = sim
            .all
            .iter()
            .filter(|e| matches!(e, Event::Shape { .. } | Event::Nudge { .. }))
            .map(|e| match e {
                Event::Nudge {
                    at,
                    force,
                    features,
                    ..
                } => format!(
                    "at {at:?} f {force:?} {}",
                    [
                        "outward",
                        "oblique_side",
                        "corner",
                        "points_in",
                        "perp_vel",
                        "against_vel",
                        "strong",
                        "diagonal"
                    ]
                    .iter()
                    .map(|k| format!("{k}={:.2}", features.get(*k).copied().unwrap_or(-1.0)))
                    .collect::<Vec<_>>()
                    .join(" ")
                ),
                e => e.to_json(),
            })
            .collect();
        return Err(format!(
            "triangle→rectangle failed: {:?} {log:?}",
            sim.shape()
        ));
    }
    // inward push at the top-right corner, then pushes toward the top-left from the bottom-right corner
    let diagonal = matches!(v.aim, Aim::Diagonal);
    sim.nudge_when(
        |pos| near(pos, [a, b], 0.01),
        move |pos| {
            if diagonal {
                [-1.0, -1.0]
            } else {
                [-pos[0], -pos[1]]
            }
        },
        v.amp,
        v.dur,
    )?;
    for _ in 0..2 {
        if sim.shape() == Shape::Triangle {
            break;
        }
        sim.nudge_when(
            |pos| near(pos, [a, -b], 0.01),
            move |pos| {
                if diagonal {
                    [-1.0, 1.0]
                } else {
                    [-a - pos[0], b - pos[1]]
                }
            },
            v.amp,
            v.dur,
        )?;
    }
    sim.idle_until(sim.t + 3.0);
    let ev = sim.finish();
    let changes: Vec<String> = ev
        .iter()
        .filter_map(|e| match e {
            Event::Shape { from, to, .. } => Some(format!("{from}->{to}")),
            Event::Param { name, .. } => Some(name.clone()),
            _ => None,
        })
        .collect();
    if changes != ["triangle->rectangle", "rectangle->triangle"] {
        return Err(format!("changes {changes:?}"));
    }
    Ok(())
}

fn widen(v: &Variation) -> Result<(), String> {
    let p = Params {
        width: v.w,
        height: v.h,
        ..Params::default()
    };
    let (a, b) = (v.w / 2.0, v.h / 2.0);
    // pull at the middle of the side, or 40% of the way toward a corner
    let z = (v.u - 0.5) * 2.0 * b;
    let mut sim = Sim::new(Shape::Rectangle, p, v.rate);
    sim.profile = v.profile;
    sim.idle_until(1.0);
    for k in 0..2 {
        let side = if k % 2 == 0 { 1.0 } else { -1.0 };
        sim.nudge_when(
            move |pos| (pos[0] - side * a).abs() < 0.005 && (pos[1] - z).abs() < 0.01,
            move |_| [side, 0.0],
            v.amp,
            v.dur,
        )?;
    }
    sim.idle_until(sim.t + 3.0);
    let ev = sim.finish();
    match ev.last() {
        Some(Event::Final {
            shape: Shape::Rectangle,
            width,
            ..
        }) if *width > v.w + 0.01 => Ok(()),
        other => Err(format!("not widened: {other:?}")),
    }
}

fn variations(full: bool) -> Vec<Variation> {
    let mut out = Vec::new();
    let rates: &[f64] = if full {
        &[25.0, 50.0, 100.0, 333.0, 1000.0]
    } else {
        &[50.0, 200.0]
    };
    let amps: &[f64] = if full {
        &[5.0, 8.0, 15.0, 30.0]
    } else {
        &[6.0, 25.0]
    };
    let durs: &[f64] = if full {
        &[0.2, 0.4, 0.7, 1.0]
    } else {
        &[0.25, 0.9]
    };
    let sizes: &[(f64, f64)] = if full {
        &[
            (0.30, 0.20),
            (0.20, 0.20),
            (0.40, 0.20),
            (0.50, 0.30),
            (0.25, 0.35),
        ]
    } else {
        &[(0.30, 0.20), (0.40, 0.25)]
    };
    let aims: &[Aim] = if full {
        &[Aim::TowardTopRight, Aim::Diagonal, Aim::HypNormal]
    } else {
        &[Aim::TowardTopRight]
    };
    let us: &[f64] = if full { &[0.3, 0.5, 0.7] } else { &[0.5] };
    let mut i = 0;
    for &rate in rates {
        for &amp in amps {
            for &dur in durs {
                for &(w, h) in sizes {
                    for &aim in aims {
                        for &u in us {
                            i += 1;
                            out.push(Variation {
                                rate,
                                amp,
                                dur,
                                w,
                                h,
                                aim,
                                u,
                                per_lap: i % 2 == 0,
                                profile: (i / 2 % 3) as u8,
                            });
                        }
                    }
                }
            }
        }
    }
    let _ = (Aim::TowardCentre, Aim::TowardTopLeft, Aim::OutX);
    out
}

fn sweep(full: bool) {
    let vs = variations(full);
    let mut fails = Vec::new();
    for v in &vs {
        for (name, r) in [("round trip", seed_round_trip(v)), ("widen", widen(v))] {
            if let Err(e) = r {
                fails.push(format!(
                    "{name}: rate {} amp {} dur {} size {}x{} u {} per_lap {} profile {}: {e}",
                    v.rate, v.amp, v.dur, v.w, v.h, v.u, v.per_lap, v.profile
                ));
            }
        }
    }
    println!("{} variations, {} failures", vs.len(), fails.len());
    for f in fails.iter() {
        println!("{f}");
    }
    assert!(
        fails.is_empty(),
        "{} of {} variations failed",
        fails.len(),
        2 * vs.len()
    );
}

#[test]
fn quick_sweep() {
    sweep(false);
}

#[test]
#[ignore]
fn full_sweep() {
    sweep(true);
}

/// Steady runs with rough sensor noise (about 1 N per axis), an offset and a
/// slow drift: no nudge, no change.
#[test]
fn noisy_steady_runs_change_nothing() {
    for (shape, rate) in [
        (Shape::Triangle, 1000.0),
        (Shape::Rectangle, 50.0),
        (Shape::Cross, 200.0),
    ] {
        let p = Params::default();
        let mut sim = Sim::new(shape, p, rate);
        // a small deterministic generator (xorshift) for the noise
        let mut x: u64 = 0x9E3779B97F4A7C15;
        let mut uni = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        while sim.t < 60.0 {
            let g = |u: &mut dyn FnMut() -> f64| (0..6).map(|_| u()).sum::<f64>() - 3.0; // ~N(0, 0.7)
            let drift = 1.5 + 0.02 * sim.t;
            let f = [1.4 * g(&mut uni) + drift, 1.4 * g(&mut uni) - 0.8];
            sim.step(f);
        }
        let ev = sim.finish();
        let n = ev
            .iter()
            .filter(|e| matches!(e, Event::Nudge { .. }))
            .count();
        let ch = ev
            .iter()
            .filter(|e| matches!(e, Event::Shape { .. } | Event::Param { .. }))
            .count();
        assert_eq!((n, ch), (0, 0), "{shape} at {rate} Hz");
    }
}
