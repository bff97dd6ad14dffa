//! Evaluation: many seeded trials of the simulated operator against the agents.
//!
//! Takes: a trial count, a seed, the agent configuration and operator noise settings.
//! Gives: a [`Report`] — the share of trials ending in the desired shape and
//! parameters, the mean number of nudges per change (overall, for shape
//! changes, for parameter steps), a per-category breakdown, and the false
//! changes counted over steady runs without nudges (sensor noise and
//! task contacts that the `contact` agent filters).
//! Must never: hard-code or adjust a figure; every number comes from running the trials.

use crate::agents::{AgentConfig, Config};
use crate::engine::{Event, RunOptions, Session};
use crate::forces::Sample;
use crate::nudge::{ContactFilter, Region, VectorSpec};
use crate::operator::{Goal, Operator, OperatorConfig};
use crate::trajectory::{Params, Shape};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use serde::Serialize;
use std::collections::BTreeMap;

#[derive(Debug, Clone)]
pub struct EvalOptions {
    pub trials: usize,
    pub seed: u64,
    pub steady_runs: usize,
    pub steady_seconds: f64,
    /// A trial gives up after this many nudges.
    pub max_nudges: usize,
    /// Seconds the operator keeps watching (hands off) once the goal is reached.
    pub settle: f64,
    pub config: Config,
    pub operator: OperatorConfig,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions {
            trials: 400,
            seed: 1,
            steady_runs: 20,
            steady_seconds: 120.0,
            max_nudges: 20,
            settle: 5.0,
            config: Config::default_config(),
            operator: OperatorConfig::default(),
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct TrialResult {
    pub category: String,
    pub start: Shape,
    pub goal: Goal,
    pub rate: f64,
    pub success: bool,
    pub nudges: usize,
    pub changes_needed: usize,
    pub changes_made: usize,
    /// The changes as they happened, e.g. "12.3 shape triangle->rectangle".
    pub log: Vec<String>,
    pub final_shape: Shape,
    pub final_width: f64,
    pub final_height: f64,
    pub final_thickness: f64,
    pub seconds: f64,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct CategoryStats {
    pub trials: usize,
    pub correct: usize,
    pub nudges: usize,
    pub changes: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct SteadyStats {
    pub runs: usize,
    pub seconds: f64,
    pub task_contacts: usize,
    pub filtered: usize,
    pub false_changes: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub seed: u64,
    pub trials: usize,
    pub correct: usize,
    pub correct_share: f64,
    /// Over the correct trials: operator nudges / changes needed.
    pub nudges_per_change: f64,
    pub nudges_per_shape_change: f64,
    pub nudges_per_param_step: f64,
    /// Changes made beyond those needed, over all trials.
    pub extra_changes: usize,
    pub by_category: BTreeMap<String, CategoryStats>,
    pub steady: SteadyStats,
}

const SHAPES: [Shape; 5] = Shape::ALL;
const RATES: [f64; 5] = [50.0, 100.0, 200.0, 250.0, 500.0];

/// Draws one trial's start, parameters, goal and category.
fn draw(rng: &mut ChaCha8Rng, op: &OperatorConfig) -> (Shape, Params, Goal, String, usize) {
    let params = Params {
        center: [rng.random_range(-0.2..0.2), rng.random_range(-0.2..0.2)],
        width: rng.random_range(0.25..0.40),
        height: rng.random_range(0.15..0.30),
        thickness: rng.random_range(0.04..0.07),
        speed: rng.random_range(0.08..0.12),
    };
    let mut goal = Goal {
        shape: Shape::Rectangle,
        width: params.width,
        height: params.height,
        thickness: params.thickness,
    };
    if rng.random_bool(0.6) {
        let a = SHAPES[rng.random_range(0..5usize)];
        let mut b = SHAPES[rng.random_range(0..4usize)];
        if b == a {
            b = Shape::Null;
        }
        goal.shape = b;
        (a, params, goal, format!("shape {a}->{b}"), 1)
    } else {
        let which = rng.random_range(0..5usize);
        let grow = rng.random_bool(0.5);
        let k = rng.random_range(1..=2usize);
        let sign = if grow { 1.0 } else { -1.0 };
        let moving = [
            Shape::Rectangle,
            Shape::Triangle,
            Shape::Pickplace,
            Shape::Cross,
        ];
        let shape = moving[rng.random_range(0..4usize)];
        let (shape, name) = match which {
            // goals stay reachable: dimensions >= 0.1 m, thickness >= 0.02 m
            // and below the other dimensions
            0 | 1 => {
                goal.width = params.width + sign * k as f64 * op.length_step;
                (shape, "width")
            }
            2 | 3 => {
                goal.height = params.height + sign * k as f64 * op.length_step;
                if goal.height < 0.1 {
                    goal.height = params.height + k as f64 * op.length_step;
                }
                (shape, "height")
            }
            _ => {
                goal.thickness = params.thickness + sign * k as f64 * op.thickness_step;
                if goal.thickness < 0.02 + 1e-9 {
                    goal.thickness = params.thickness + k as f64 * op.thickness_step;
                }
                (Shape::Cross, "thickness")
            }
        };
        goal.shape = shape;
        let grew = goal.width > params.width
            || goal.height > params.height
            || goal.thickness > params.thickness;
        let cat = format!("{name}{} {shape}", if grew { "+" } else { "-" });
        (shape, params, goal, cat, k)
    }
}

fn count_changes(events: &[Event]) -> usize {
    events
        .iter()
        .filter(|e| matches!(e, Event::Shape { .. } | Event::Param { .. }))
        .count()
}

/// Runs one closed-loop trial.
#[allow(clippy::too_many_arguments)]
pub fn run_trial(
    start: Shape,
    params: Params,
    goal: Goal,
    category: &str,
    changes_needed: usize,
    rate: f64,
    seed: u64,
    opts: &EvalOptions,
) -> Result<TrialResult, String> {
    let mut session = Session::new(start, params, &opts.config, RunOptions::default())?;
    let mut op = Operator::new(goal, opts.operator.clone(), seed);
    let mut events = Vec::new();
    let mut changes = 0;
    let mut log = Vec::new();
    let mut done_at: Option<f64> = None;
    let mut i = 0usize;
    let t_max = 600.0;
    loop {
        let t = i as f64 / rate;
        i += 1;
        let f = op.force(t, session.robot());
        session.push_sample(&Sample { t, f }, &mut events);
        changes += count_changes(&events);
        for e in &events {
            match e {
                Event::Shape { t, from, to, .. } => log.push(format!("{t:.2} shape {from}->{to}")),
                Event::Param {
                    t, name, from, to, ..
                } => log.push(format!("{t:.2} {name} {from:.3}->{to:.3}")),
                _ => {}
            }
        }
        events.clear();
        let idle = !op.busy() && !session.in_impulse();
        if idle
            && done_at.is_none()
            && (op.satisfied(session.robot()) || op.nudges >= opts.max_nudges)
        {
            done_at = Some(t);
        }
        if let Some(d) = done_at {
            if t - d >= opts.settle {
                break;
            }
            // the operator got its way but something changed again: keep going
            if !op.satisfied(session.robot()) && op.nudges < opts.max_nudges {
                done_at = None;
            }
        }
        if t > t_max {
            break;
        }
    }
    session.finish(&mut events);
    let (fs, fw, fh, ft, secs) = match events.last() {
        Some(Event::Final {
            shape,
            width,
            height,
            thickness,
            t,
            ..
        }) => (*shape, *width, *height, *thickness, *t),
        _ => return Err("no final event".into()),
    };
    let close = |a: f64, b: f64| (a - b).abs() < 1e-3;
    let success = fs == goal.shape
        && (fs == Shape::Null || (close(fw, goal.width) && close(fh, goal.height)))
        && (fs != Shape::Cross || close(ft, goal.thickness));
    Ok(TrialResult {
        category: category.to_string(),
        start,
        goal,
        rate,
        success,
        nudges: op.nudges,
        changes_needed,
        changes_made: changes,
        log,
        final_shape: fs,
        final_width: fw,
        final_height: fh,
        final_thickness: ft,
        seconds: secs,
    })
}

/// A steady run: no nudges, sensor noise, and task contacts at the
/// bottom-left corner that the `contact` agent is configured to filter.
pub fn steady_run(
    shape: Shape,
    params: Params,
    seconds: f64,
    rate: f64,
    seed: u64,
    opts: &EvalOptions,
) -> Result<(usize, usize, usize), String> {
    let mut cfg = opts.config.clone();
    // the fixture sits at the path's start point (bottom-left corner for most families)
    let corner = crate::trajectory::Path::new(shape, params).points[0];
    let filter = ContactFilter {
        region: Some(Region::Circle {
            center: corner,
            radius: 0.06,
        }),
        vector: Some(VectorSpec {
            direction: [0.0, 1.0],
            tolerance_deg: 40.0,
            min_force: None,
            max_force: None,
        }),
    };
    for a in cfg.agents.iter_mut() {
        if let AgentConfig::Contact { filters, .. } = a {
            filters.push(filter.clone());
        }
    }
    let mut session = Session::new(shape, params, &cfg, RunOptions::default())?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = opts.operator.noise_sd;
    let mut events = Vec::new();
    let mut changes = 0;
    let mut filtered = 0;
    let mut contacts = 0;
    let mut contact_until = -1.0;
    let mut last_contact_lap = usize::MAX;
    let lap = session.robot().path().length() / params.speed;
    let n = (seconds * rate) as usize;
    for i in 0..=n {
        let t = i as f64 / rate;
        let mut f = [
            noise * (rng.random::<f64>() * 2.0 - 1.0) * 1.7,
            noise * (rng.random::<f64>() * 2.0 - 1.0) * 1.7,
        ];
        // the task touches a fixture at the bottom-left corner once a lap
        let lap_i = if lap > 0.0 { (t / lap) as usize } else { 0 };
        let at_corner = shape != Shape::Null && session.robot().arc() < 0.005 && t > 1.0;
        if at_corner && lap_i != last_contact_lap {
            last_contact_lap = lap_i;
            contact_until = t + 0.3;
            contacts += 1;
        }
        if t < contact_until {
            f[1] += 12.0;
        }
        session.push_sample(&Sample { t, f }, &mut events);
        for e in &events {
            match e {
                Event::Shape { .. } | Event::Param { .. } => changes += 1,
                Event::Filtered { .. } => filtered += 1,
                _ => {}
            }
        }
        events.clear();
    }
    Ok((changes, contacts, filtered))
}

/// Runs the whole evaluation.
pub fn evaluate(opts: &EvalOptions) -> Result<(Report, Vec<TrialResult>), String> {
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut results = Vec::with_capacity(opts.trials);
    for _ in 0..opts.trials {
        let (start, params, goal, cat, needed) = draw(&mut rng, &opts.operator);
        let rate = RATES[rng.random_range(0..RATES.len())];
        let seed = rng.random::<u64>();
        results.push(run_trial(
            start, params, goal, &cat, needed, rate, seed, opts,
        )?);
    }
    let mut steady = SteadyStats {
        runs: 0,
        seconds: 0.0,
        task_contacts: 0,
        filtered: 0,
        false_changes: 0,
    };
    for r in 0..opts.steady_runs {
        let shape = SHAPES[r % SHAPES.len()];
        let params = Params {
            width: rng.random_range(0.25..0.40),
            height: rng.random_range(0.15..0.30),
            ..Params::default()
        };
        let rate = RATES[rng.random_range(0..RATES.len())];
        let (ch, contacts, filtered) = steady_run(
            shape,
            params,
            opts.steady_seconds,
            rate,
            rng.random::<u64>(),
            opts,
        )?;
        steady.runs += 1;
        steady.seconds += opts.steady_seconds;
        steady.false_changes += ch;
        steady.task_contacts += contacts;
        steady.filtered += filtered;
    }
    let mut by_category: BTreeMap<String, CategoryStats> = BTreeMap::new();
    let (
        mut correct,
        mut n_all,
        mut c_all,
        mut n_shape,
        mut c_shape,
        mut n_param,
        mut c_param,
        mut extra,
    ) = (0, 0, 0, 0, 0, 0, 0, 0);
    for r in &results {
        let e = by_category.entry(r.category.clone()).or_default();
        e.trials += 1;
        extra += r.changes_made.saturating_sub(r.changes_needed);
        if r.success {
            correct += 1;
            e.correct += 1;
            e.nudges += r.nudges;
            e.changes += r.changes_needed;
            n_all += r.nudges;
            c_all += r.changes_needed;
            if r.category.starts_with("shape") {
                n_shape += r.nudges;
                c_shape += r.changes_needed;
            } else {
                n_param += r.nudges;
                c_param += r.changes_needed;
            }
        }
    }
    let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    Ok((
        Report {
            seed: opts.seed,
            trials: results.len(),
            correct,
            correct_share: ratio(correct, results.len()),
            nudges_per_change: ratio(n_all, c_all),
            nudges_per_shape_change: ratio(n_shape, c_shape),
            nudges_per_param_step: ratio(n_param, c_param),
            extra_changes: extra,
            by_category,
            steady,
        },
        results,
    ))
}

/// A human-readable summary.
pub fn summary(r: &Report) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "trials {}  correct {} ({:.1}%)  nudges/change {:.2} (shape {:.2}, param step {:.2})  extra changes {}\n",
        r.trials,
        r.correct,
        100.0 * r.correct_share,
        r.nudges_per_change,
        r.nudges_per_shape_change,
        r.nudges_per_param_step,
        r.extra_changes
    ));
    s.push_str(&format!(
        "steady runs {} ({:.0} s): false changes {}, task contacts {}, filtered {}\n",
        r.steady.runs,
        r.steady.seconds,
        r.steady.false_changes,
        r.steady.task_contacts,
        r.steady.filtered
    ));
    for (k, c) in &r.by_category {
        s.push_str(&format!(
            "  {:<24} {:>3}/{:<3} correct, {:.2} nudges/change\n",
            k,
            c.correct,
            c.trials,
            if c.changes == 0 {
                0.0
            } else {
                c.nudges as f64 / c.changes as f64
            }
        ));
    }
    s
}
