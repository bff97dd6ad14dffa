//! Diagnostic: replay one thesis-protocol trial of `circle-eval` (by its trial
//! seed, as listed in the failures of `--json`) and print every robot's
//! readings. `cargo run --release --example replay -- SEED A B left|right NOISE RATE [hard|plain] [20|100 R0 R1]`
use gesturec_circle::arena::{Layout, Scenario, Sensor, UserModel};
use gesturec_circle::command::Direction;
use gesturec_circle::config::Config;
use gesturec_circle::eval::{run_trial, Spec};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let seed: u64 = a[1].parse().unwrap();
    let (c0, c1): (usize, usize) = (a[2].parse().unwrap(), a[3].parse().unwrap());
    let cmd = if a[4] == "left" {
        Direction::Left
    } else {
        Direction::Right
    };
    let noise: f64 = a[5].parse().unwrap();
    let rate: f64 = a[6].parse().unwrap();
    let hard = a.get(7).is_some_and(|x| x == "hard");
    let cfg = Config::from_env_sets("GC_SET").unwrap();
    let mut spec = Spec::from_args(noise, rate, hard);
    // GC_VARIANT=k=v,...: the arena variations of `circle-eval --set arena.k=v`.
    if let Ok(vs) = std::env::var("GC_VARIANT") {
        for kv in vs.split(',').filter(|kv| !kv.is_empty()) {
            spec.variant.set(kv).unwrap();
        }
    }
    let (sensor, user): (Sensor, UserModel) = spec.draw(seed);
    let sc = Scenario {
        seed,
        layout: match a.get(8).map(|x| x.as_str()) {
            Some("20") => Layout::twenty(),
            Some("100") => Layout::hundred(),
            _ => spec.variant.thesis_layout(),
        },
        sensor,
        rows: if a.len() > 10 {
            (a[9].parse().unwrap(), a[10].parse().unwrap())
        } else {
            (0, 0)
        },
        cols: (c0, c1),
        command: cmd,
        wait_after_circle: cfg.selection_interval + 0.3,
        user,
    };
    if let Ok(path) = std::env::var("GC_ARENA") {
        let (arena, truth) = gesturec_circle::arena::synthesize(&sc);
        let v = gesturec_circle::input::arena_to_json(
            &arena,
            Some(serde_json::to_value(&truth).unwrap()),
        );
        std::fs::write(path, v.to_string()).unwrap();
    }
    let tr = run_trial(&sc, &cfg);
    println!("{}", serde_json::to_string_pretty(&tr).unwrap());
}
