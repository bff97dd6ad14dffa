//! `gesturec eval-tokens`: token accuracy, latency and false tokens of the
//! landmark pipeline on synthesized sessions (the figures in docs/session.md).
//!
//! Takes: a session count, a seed, idle minutes, the model and dwell options.
//! Gives: a report on stdout (and every failing session with its script and
//! both token streams with `--show-failures`).
//! Must never: change a figure after the fact (it prints what the run measured).

use crate::eval::{describe_phase, eval_idle, eval_scene, eval_session, EvalVariant};
use clap::Args;
use gesturec::diagnostics::Error;
use gesturec::hands::check::{PayloadKind, Tolerance};
use gesturec::options::Failure;
use gesturec::options::{load_classifier, DwellArgs, ModelArgs};
use gesturec::util::{median_of as median, percentile};

#[derive(Args, Debug)]
pub struct EvalTokensArgs {
    /// Synthesized sessions (random scripts covering every construct, natural-behaviour noise).
    #[arg(long, default_value_t = 200)]
    pub sessions: u64,
    /// Seed of the scripts and the sessions.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Minutes of synthetic idle and thinking motion for the false-token rate (0: skip).
    #[arg(long, default_value_t = 10.0)]
    pub idle_minutes: f64,
    /// Print every failing session (script, scripted and measured terminals, problems).
    #[arg(long)]
    pub show_failures: bool,
    /// Evaluate on what a webcam across the table sees (MediaPipe image frame; only the
    /// terminals are compared, image frames carry no payloads): `plain` or `mirrored`.
    #[arg(long, value_name = "plain|mirrored")]
    pub webcam: Option<super::synth::WebcamView>,
    /// Landmark jitter of the synthesized sessions, σ per coordinate in metres (default:
    /// the synthesizer's 0.002; docs/session.md compares it with a real MediaPipe video).
    #[arg(long, value_name = "METRES", value_parser = parse_jitter)]
    pub jitter: Option<f64>,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub dwell: DwellArgs,
}

fn parse_jitter(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("`{s}` is not a number of metres"))?;
    if v.is_finite() && (0.0..=0.05).contains(&v) {
        Ok(v)
    } else {
        Err(format!("jitter {s} m is outside 0 to 0.05 m"))
    }
}

fn fail(e: Error) -> Failure {
    match e {
        Error::Io(d) => Failure::Io(d),
        // A synthesized session must always be accepted: this is a bug of the lab.
        Error::Rejected(d) => Failure::usage(format!("a synthesized session was rejected: {d}")),
    }
}

pub fn run(a: EvalTokensArgs) -> Result<(), Failure> {
    let mut clf = load_classifier(a.model.model.as_deref())?;
    let opts = a.dwell.options(&a.model)?;
    let scene = eval_scene();
    let tol = Tolerance::default();
    let variant = EvalVariant {
        webcam: a.webcam.map(|w| w.webcam()),
        jitter: a.jitter,
    };
    let mut exact = 0u64;
    let mut terminals_ok = 0u64;
    let mut tokens = 0usize;
    let mut frames = 0u64;
    let mut lat: Vec<f64> = Vec::new();
    let mut devs: std::collections::BTreeMap<PayloadKind, Vec<f64>> = Default::default();
    let mut failures = Vec::new();
    let started = std::time::Instant::now();
    let bar = crate::progress::bar(a.sessions, "sessions");
    for i in 0..a.sessions {
        let o = eval_session(a.seed, i, clf.as_mut(), &opts, &scene, &tol, &variant);
        let o = o.map_err(|e| {
            bar.finish_and_clear();
            fail(e)
        })?;
        tokens += o.expected.len();
        frames += o.frames;
        lat.extend(&o.latencies);
        for (k, d) in &o.deviations {
            devs.entry(*k).or_default().push(*d);
        }
        if o.expected == o.got {
            terminals_ok += 1;
        }
        if o.exact() {
            exact += 1;
        } else {
            failures.push(o);
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let n = a.sessions.max(1) as f64;
    println!(
        "gesturec eval-tokens --sessions {} --seed {} --idle-minutes {}{}{}",
        a.sessions,
        a.seed,
        a.idle_minutes,
        match a.webcam {
            Some(super::synth::WebcamView::Plain) => " --webcam plain",
            Some(super::synth::WebcamView::Mirrored) => " --webcam mirrored",
            None => "",
        },
        a.jitter
            .map(|j| format!(" --jitter {j}"))
            .unwrap_or_default()
    );
    println!(
        "dwell: window {} s, threshold {}, dwell {} s, release {}, rearm {} s, min frames {}, pair wait {} s, pair threshold {}, two-hand {}",
        opts.dwell.window, opts.dwell.threshold, opts.dwell.dwell, opts.dwell.release, opts.dwell.rearm, opts.dwell.min_frames, opts.dwell.pair_wait, opts.dwell.pair_threshold, opts.dwell.two_hand
    );
    println!(
        "sessions: {} ({} scripted tokens, {} frames, {:.1} min of landmarks)",
        a.sessions,
        tokens,
        frames,
        frames as f64 / 30.0 / 60.0
    );
    // The sampling interval of the share: 200 sessions at a true 98.6 % fall below 98 % about
    // one seed in seven (docs/session.md, "Session 20").
    let (lo, hi) = gesturec::util::wilson_interval(exact, a.sessions, gesturec::util::Z95);
    println!(
        "token accuracy (exact scripted sequence, payloads within tolerance): {exact}/{} = {:.1}% (95 %: {:.1}..{:.1}%)",
        a.sessions,
        100.0 * exact as f64 / n,
        100.0 * lo,
        100.0 * hi
    );
    println!(
        "terminal accuracy (same terminals, payloads not checked): {terminals_ok}/{} = {:.1}%",
        a.sessions,
        100.0 * terminals_ok as f64 / n
    );
    let mut sorted = lat.clone();
    sorted.sort_by(|x, y| x.total_cmp(y));
    let pct = |p: f64| percentile(&sorted, p);
    println!(
        "latency (pose stable -> token decided): median {:.0} ms, p10 {:.0} ms, p90 {:.0} ms, max {:.0} ms over {} tokens",
        1000.0 * median(&lat),
        1000.0 * pct(0.1),
        1000.0 * pct(0.9),
        1000.0 * pct(1.0),
        lat.len()
    );
    for (k, v) in &mut devs {
        v.sort_by(f64::total_cmp);
        let (unit, f) = k.unit();
        let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize] * f;
        println!(
            "payload deviation, {} ({} tokens): median {:.1} {unit}, p90 {:.1} {unit}, p99 {:.1} {unit}, max {:.1} {unit}",
            k.name(),
            v.len(),
            q(0.5),
            q(0.9),
            q(0.99),
            q(1.0)
        );
    }
    if a.idle_minutes > 0.0 {
        let (toks, f) = eval_idle(a.seed, a.idle_minutes * 60.0, clf.as_mut(), &opts, &variant)
            .map_err(fail)?;
        println!(
            "false tokens on {:.1} min of idle/thinking motion ({} frames): {} ({:.2} per minute){}",
            a.idle_minutes,
            f,
            toks.len(),
            toks.len() as f64 / a.idle_minutes,
            if toks.is_empty() { String::new() } else { format!(": {}", toks.iter().map(|(t, ph)| format!("{} at {}{}", t.terminal, t.span.describe(), ph.map(|p| format!(" ({})", describe_phase(p))).unwrap_or_default())).collect::<Vec<_>>().join(", ")) }
        );
    }
    println!("evaluation time: {:.1} s", started.elapsed().as_secs_f64());
    if !failures.is_empty() {
        println!(
            "failing sessions: {}",
            failures
                .iter()
                .map(|o| o.index.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if a.show_failures {
        for o in &failures {
            println!("--- session {} ---\n{}problems:", o.index, o.script);
            for p in &o.problems {
                println!("  {p}");
            }
        }
    }
    Ok(())
}
