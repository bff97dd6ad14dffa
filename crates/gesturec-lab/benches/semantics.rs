//! Benchmarks of the semantic stage and the simulator (not tests):
//! `cargo bench --bench semantics`.
//! - compile task 4 on the study scene (K-means group selection included);
//! - simulate a while loop unstacking a pile of 200 discs (200 picks, each a
//!   vertical ray cast against every object, and 200 drops, each a shape cast).

use criterion::{criterion_group, criterion_main, Criterion};
use gesturec::world::scene::Scene;
use gesturec::simulate::{self, SimOptions};

fn study() -> Scene {
    Scene::from_json(include_str!("../examples/scenes/study.json")).expect("study scene")
}

fn pile(n: usize) -> Scene {
    let objs: Vec<String> = (0..n)
        .map(|i| format!(r#"{{"id": "d{i}", "center": [0.30, -0.20, {}], "size": [0.05, 0.05, 0.001]}}"#, 0.0005 + 0.001 * i as f64))
        .collect();
    Scene::from_json(&format!(
        r#"{{"format": "gesturec-scene", "version": 1, "robot": {{"base": [0, 0, 0], "reach": 0.9}}, "objects": [{}]}}"#,
        objs.join(",")
    ))
    .expect("pile scene")
}

fn bench(c: &mut Criterion) {
    let scene = study();
    let task4 = gesturec::parse_script(include_str!("../examples/tasks/task4.gest")).expect("task4");
    c.bench_function("compile task4 on the study scene", |b| b.iter(|| gesturec::compile(&task4, &scene).expect("compiles")));

    let pile = pile(200);
    let unstack = gesturec::parse_script("loop yes point (0.30, -0.20) point (0.55, 0.10) end").expect("unstack");
    let (ir, _) = gesturec::compile(&unstack, &pile).expect("compiles");
    let opts = SimOptions { max_iterations: 1000, ..SimOptions::default() };
    c.bench_function("simulate unstacking 200 discs", |b| {
        b.iter(|| {
            let out = simulate::run(&ir, &pile, &opts).expect("runs");
            assert_eq!(out.trace.len(), 200);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
