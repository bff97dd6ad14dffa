//! Benchmark of `gesturec circle` on one arena, phase by phase (read, parse,
//! run, report): `cargo run --release -p gesturec-circle --example bench_arena -- ARENA.json`.
//! The linear-time goal of docs/circle.md (1,000 robots under 1 s) is measured
//! with this and with `time gesturec circle`, never in a test.
use gesturec_circle::config::Config;
use gesturec_circle::input::parse_arena;
use gesturec_circle::robot::run_arena;
use gesturec_circle::store::MemoryStore;
use std::time::Instant;

fn main() {
    let path = std::env::args()
        .nth(1)
        .expect("usage: bench_arena ARENA.json");
    let t0 = Instant::now();
    let text = std::fs::read_to_string(&path).expect("read");
    let t1 = Instant::now();
    let arena = parse_arena(&text).expect("parse");
    let t2 = Instant::now();
    if std::env::var_os("BENCH_SERDE").is_some() {
        // The serde readers on the same text, for comparison.
        let t = Instant::now();
        let _ = gesturec_circle::input::parse_arena_serde(&text);
        eprintln!("serde readers: {:.3} s", t.elapsed().as_secs_f64());
    }
    let t2b = Instant::now();
    let run = run_arena(&arena, &Config::default(), &mut MemoryStore::new()).expect("run");
    let t3 = Instant::now();
    let out = serde_json::to_string_pretty(&run.report()).expect("report");
    let t4 = Instant::now();
    let frames: usize = arena.robots.iter().map(|r| r.frames.len()).sum();
    println!(
        "{} robots, {} frames: read {:.3} s, parse {:.3} s, run {:.3} s, report {:.3} s ({} bytes), total {:.3} s",
        arena.robots.len(),
        frames,
        (t1 - t0).as_secs_f64(),
        (t2 - t1).as_secs_f64(),
        (t3 - t2b).as_secs_f64(),
        (t4 - t3).as_secs_f64(),
        out.len(),
        (t4 - t0).as_secs_f64()
    );
}
