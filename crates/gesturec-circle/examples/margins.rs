//! Diagnostic: every robot's inside-test margin over the thesis protocol
//! (intended or not), to see a bias. `margins SEED0 SEED1 NOISE RATE [hard]`
use gesturec_circle::arena::{synthesize, Layout, Scenario};
use gesturec_circle::command::Direction;
use gesturec_circle::config::Config;
use gesturec_circle::eval::{Spec, THESIS_CASES};
use gesturec_circle::robot::run_arena;
use gesturec_circle::store::MemoryStore;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let s0: u64 = a[1].parse().unwrap();
    let s1: u64 = a[2].parse().unwrap();
    let noise: f64 = a[3].parse().unwrap();
    let rate: f64 = a[4].parse().unwrap();
    let hard = a.get(5).is_some_and(|x| x == "hard");
    let cfg = Config::from_env_sets("GC_SET").unwrap();
    let spec = Spec::from_args(noise, rate, hard);
    for seed in s0..=s1 {
        for (ci, &(c0, c1)) in THESIS_CASES.iter().enumerate() {
            for k in 0..5u64 {
                let s = seed
                    .wrapping_mul(1_000_003)
                    .wrapping_add(ci as u64 * 100 + k);
                let (sensor, user) = spec.draw(s);
                let sc = Scenario {
                    seed: s,
                    layout: Layout::thesis(),
                    sensor,
                    rows: (0, 0),
                    cols: (c0, c1),
                    command: if k % 2 == 0 {
                        Direction::Left
                    } else {
                        Direction::Right
                    },
                    wait_after_circle: cfg.selection_interval + 0.3,
                    user,
                };
                let (arena, truth) = synthesize(&sc);
                let mut store = MemoryStore::new();
                let run = run_arena(&arena, &cfg, &mut store).unwrap();
                for r in &run.robots {
                    let intended = truth.selected.contains(&r.id);
                    match r.selection_reading(0) {
                        Some(x) => println!(
                            "{} {} {} {:.4} {:.4} {:.3}",
                            s,
                            r.id,
                            intended as u8,
                            x.margin.unwrap_or(f64::NAN),
                            x.shrink.unwrap_or(0.0),
                            x.closure_gap.unwrap_or(f64::NAN)
                        ),
                        None => println!("{} {} {} nan 0 nan", s, r.id, intended as u8),
                    }
                }
            }
        }
    }
}
