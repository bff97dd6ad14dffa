//! Live teaching latencies (`docs/live.md`), as percentiles over the bundled
//! sessions (examples/sessions, replayed `ROUNDS` times with the built-in model):
//!
//! 1. per-frame processing: `Live::push_frame` (track, normalise, classify one
//!    frame, dwell, and the events of any token it decides) plus serialising its
//!    events to JSON lines, split by the number of hands in the frame;
//! 2. stable pose → `token` event: session time from the frame where the pose
//!    became stable (the token span's start) to the frame whose push gave the
//!    token event, plus that push's wall time;
//! 3. token → `expect` / `program` events: `Teacher::push` for each token of the
//!    sessions' token streams, without and with the scene (`resolved` included).
//!
//! Run: `cargo bench -p gesturec-lab --bench live` (prints a table; no criterion).

use gesturec::hands::classify::OnnxClassifier;
use gesturec::hands::landmarks::Frame;
use gesturec::hands::session::{SessionOptions, SessionReader};
use gesturec::language::token::Span;
use gesturec::live::{Event, Live, LiveOptions, Teacher};
use gesturec::util::percentile;
use gesturec::world::scene::Scene;
use std::time::Instant;

const ROUNDS: usize = 5;

fn root() -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn frames(n: u32) -> Vec<Frame> {
    let text =
        std::fs::read_to_string(root().join(format!("examples/sessions/task{n}.jsonl"))).unwrap();
    let mut r = SessionReader::open(text.as_bytes(), "s", &SessionOptions::default()).unwrap();
    let mut v = Vec::new();
    while let Some(f) = r.next_frame() {
        v.push(f);
    }
    v
}

fn row(what: &str, mut v: Vec<f64>, unit: &str, scale: f64) {
    v.sort_by(f64::total_cmp);
    println!(
        "{what:<58} n={:<6} p50 {:>8.3} {unit}  p99 {:>8.3} {unit}  max {:>8.3} {unit}",
        v.len(),
        percentile(&v, 0.5) * scale,
        percentile(&v, 0.99) * scale,
        v.last().copied().unwrap_or(0.0) * scale
    );
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is ignored.
    let scene = Scene::from_json(
        &std::fs::read_to_string(root().join("examples/scenes/study.json")).unwrap(),
    )
    .unwrap();
    let sessions: Vec<Vec<Frame>> = (1..=4).map(frames).collect();
    let mut per_frame: [Vec<f64>; 3] = [vec![], vec![], vec![]];
    let mut pose_to_token = Vec::new();
    let mut token_push_wall = Vec::new();
    let mut streams = Vec::new();
    for round in 0..ROUNDS {
        for s in &sessions {
            let clf = OnnxClassifier::embedded().unwrap();
            let mut live =
                Live::new(Box::new(clf), &LiveOptions::default(), Some(scene.clone())).unwrap();
            let _ = live.start("bench", None);
            let mut tokens = Vec::new();
            for f in s {
                let hands = f.hands.len().min(2);
                let t_frame = f.t;
                let t0 = Instant::now();
                let events = live.push_frame(f.clone()).unwrap();
                let mut bytes = 0;
                for e in &events {
                    bytes += e.to_json().len();
                }
                let dt = t0.elapsed().as_secs_f64();
                std::hint::black_box(bytes);
                per_frame[hands].push(dt);
                for e in &events {
                    if let Event::Token(t) = e {
                        if let Span::Session { t_start, .. } = t.token.span {
                            pose_to_token.push(t_frame - t_start + dt);
                            token_push_wall.push(dt);
                        }
                        tokens.push(t.token.clone());
                    }
                }
            }
            let _ = live.end();
            if round == 0 {
                streams.push(tokens);
            }
        }
    }
    let mut push_plain = Vec::new();
    let mut push_scene = Vec::new();
    for _ in 0..20 * ROUNDS {
        for toks in &streams {
            for (out, sc) in [
                (&mut push_plain, None),
                (&mut push_scene, Some(scene.clone())),
            ] {
                let mut t = Teacher::new(sc);
                for tok in toks {
                    let t0 = Instant::now();
                    let ev = t.push(tok.clone(), None);
                    std::hint::black_box(&ev);
                    out.push(t0.elapsed().as_secs_f64());
                }
            }
        }
    }
    println!("live teaching latencies: examples/sessions/task1-4.jsonl x {ROUNDS}, built-in model (tract), one thread");
    row(
        "per frame, no hand (push_frame + JSON)",
        per_frame[0].clone(),
        "ms",
        1e3,
    );
    row(
        "per frame, one hand (push_frame + JSON)",
        per_frame[1].clone(),
        "ms",
        1e3,
    );
    row(
        "per frame, two hands (push_frame + JSON)",
        per_frame[2].clone(),
        "ms",
        1e3,
    );
    row(
        "stable pose -> token event (session time + push)",
        pose_to_token,
        "ms",
        1e3,
    );
    row(
        "  of which: the push of the deciding frame",
        token_push_wall,
        "ms",
        1e3,
    );
    row(
        "token -> expect + program (Teacher::push, no scene)",
        push_plain,
        "ms",
        1e3,
    );
    row(
        "token -> expect + program + resolved (with the scene)",
        push_scene,
        "ms",
        1e3,
    );
}
