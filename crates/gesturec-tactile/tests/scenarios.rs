//! The acceptance scenarios of docs/tactile.md ("Tests") on hand-crafted force streams (written
//! here from the contract's geometry, independently of the crate's simulated
//! operator): half-sine impulses placed by computing where the robot is.

use gesturec_tactile::agents::Config;
use gesturec_tactile::engine::{run_items, Event, RunOptions};
use gesturec_tactile::forces::{parse_all, Item};
use gesturec_tactile::trajectory::{Params, Shape};

/// A hand-written impulse: centred at `tc`, lasting `dur`, of `amp` newtons along `dir`.
struct Pulse {
    tc: f64,
    dur: f64,
    amp: f64,
    dir: [f64; 2],
}

fn pulse_toward(tc: f64, from: [f64; 2], to: [f64; 2], amp: f64) -> Pulse {
    let d = [to[0] - from[0], to[1] - from[1]];
    Pulse {
        tc,
        dur: 0.4,
        amp,
        dir: d,
    }
}

/// Writes the stream as JSON text at `rate` Hz with a small deterministic ripple.
fn stream(pulses: &[Pulse], t_end: f64, rate: f64) -> String {
    let mut s = String::new();
    let n = (t_end * rate) as usize;
    for i in 0..=n {
        let t = i as f64 / rate;
        let ripple = 0.2 * (t * 37.0).sin();
        let (mut fx, mut fz) = (ripple, 0.15 * (t * 23.0).cos());
        for p in pulses {
            let u = (t - (p.tc - p.dur / 2.0)) / p.dur;
            if (0.0..=1.0).contains(&u) {
                let k = (p.dir[0].powi(2) + p.dir[1].powi(2)).sqrt();
                let a = p.amp * (std::f64::consts::PI * u).sin();
                fx += a * p.dir[0] / k;
                fz += a * p.dir[1] / k;
            }
        }
        s.push_str(&format!("{{\"t\":{t:.4},\"f\":[{fx:.3},0.1,{fz:.3}]}}\n"));
    }
    s
}

fn run(shape: Shape, params: Params, text: &str) -> Vec<Event> {
    let (items, bad): (Vec<Item>, _) = parse_all(text);
    assert!(bad.is_empty());
    run_items(
        shape,
        params,
        &Config::default_config(),
        RunOptions::default(),
        &items,
        0,
    )
    .unwrap()
}

fn final_of(ev: &[Event]) -> (Shape, f64, f64) {
    match ev.last() {
        Some(Event::Final {
            shape,
            width,
            height,
            ..
        }) => (*shape, *width, *height),
        other => panic!("no final event: {other:?}"),
    }
}

fn shape_changes(ev: &[Event]) -> Vec<(Shape, Shape)> {
    ev.iter()
        .filter_map(|e| match e {
            Event::Shape { from, to, .. } => Some((*from, *to)),
            _ => None,
        })
        .collect()
}

fn dump(ev: &[Event]) -> String {
    ev.iter()
        .filter(|e| !matches!(e, Event::Trace { .. }))
        .map(|e| e.to_json())
        .collect::<Vec<_>>()
        .join("\n")
}

const W: f64 = 0.30;
const H: f64 = 0.20;

fn p() -> Params {
    Params {
        width: W,
        height: H,
        ..Params::default()
    }
}

/// Robot position on the triangle's hypotenuse at time t (before any change).
fn on_hyp(t: f64) -> [f64; 2] {
    let hyp = (W * W + H * H).sqrt();
    let u = (0.1 * t - W) / hyp;
    [W / 2.0 - u * W, -H / 2.0 + u * H]
}

#[test]
fn triangle_to_rectangle_by_outward_pulls_on_the_hypotenuse() {
    for rate in [50.0, 100.0, 500.0] {
        // two pulls toward the top-right while on the hypotenuse (t in 3.0..6.6 s)
        let pulses = vec![
            pulse_toward(3.9, on_hyp(3.9), [W / 2.0, H / 2.0], 15.0),
            pulse_toward(5.4, on_hyp(5.4), [W / 2.0, H / 2.0], 12.0),
        ];
        let ev = run(Shape::Triangle, p(), &stream(&pulses, 10.0, rate));
        assert_eq!(
            shape_changes(&ev),
            vec![(Shape::Triangle, Shape::Rectangle)],
            "rate {rate}\n{}",
            dump(&ev)
        );
        assert_eq!(final_of(&ev).0, Shape::Rectangle);
    }
}

#[test]
fn triangle_to_rectangle_one_pull_per_lap() {
    let lap = (W + H + (W * W + H * H).sqrt()) / 0.1;
    let pulses = vec![
        Pulse {
            tc: 4.6,
            dur: 0.5,
            amp: 20.0,
            dir: [1.0, 1.0],
        },
        Pulse {
            tc: 4.6 + lap,
            dur: 0.5,
            amp: 20.0,
            dir: [1.0, 1.0],
        },
    ];
    let ev = run(
        Shape::Triangle,
        p(),
        &stream(&pulses, 4.6 + lap + 3.0, 100.0),
    );
    assert_eq!(
        shape_changes(&ev),
        vec![(Shape::Triangle, Shape::Rectangle)],
        "{}",
        dump(&ev)
    );
}

#[test]
fn rectangle_to_triangle_by_corner_pushes() {
    // rectangle lap: BR corner at t = 3 s (+10 k), TR at 5 s, TL at 8 s
    let pulses = vec![
        pulse_toward(5.0, [W / 2.0, H / 2.0], [0.0, 0.0], 15.0),
        pulse_toward(13.0, [W / 2.0, -H / 2.0], [-W / 2.0, H / 2.0], 15.0),
        pulse_toward(23.0, [W / 2.0, -H / 2.0], [-W / 2.0, H / 2.0], 15.0),
    ];
    let ev = run(Shape::Rectangle, p(), &stream(&pulses, 26.0, 100.0));
    let ch = shape_changes(&ev);
    assert_eq!(
        ch,
        vec![(Shape::Rectangle, Shape::Triangle)],
        "{}",
        dump(&ev)
    );
}

#[test]
fn alternate_outward_pulls_widen_a_rectangle() {
    // right side middle at t = 4 s, left side middle at t = 9 s (lap 10 s)
    let pulses = vec![
        Pulse {
            tc: 4.0,
            dur: 0.4,
            amp: 15.0,
            dir: [1.0, 0.0],
        },
        Pulse {
            tc: 9.0,
            dur: 0.4,
            amp: 15.0,
            dir: [-1.0, 0.0],
        },
    ];
    let ev = run(Shape::Rectangle, p(), &stream(&pulses, 12.0, 100.0));
    let (shape, w, h) = final_of(&ev);
    assert_eq!(shape, Shape::Rectangle, "{}", dump(&ev));
    assert!(w > W + 1e-6, "width {w}\n{}", dump(&ev));
    assert!((h - H).abs() < 1e-9);
    assert!(shape_changes(&ev).is_empty());
}

#[test]
fn steady_run_without_nudges_changes_nothing() {
    let ev = run(Shape::Triangle, p(), &stream(&[], 60.0, 200.0));
    assert_eq!(final_of(&ev), (Shape::Triangle, W, H));
    assert!(ev.iter().all(|e| !matches!(
        e,
        Event::Nudge { .. } | Event::Shape { .. } | Event::Param { .. }
    )));
}
