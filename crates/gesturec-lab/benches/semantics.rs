//! Benchmarks of the semantic stage and the simulator (not tests):
//! `cargo bench --bench semantics`.
//! - compile task 4 on the study scene (K-means group selection included);
//! - simulate a while loop unstacking a pile of 200 discs (200 picks, each a
//!   vertical ray cast against every object, and 200 drops, each a shape cast);
//! - issue 12's targets, the whole `gesturec compile` path (parse, resolve,
//!   state walk, line annotation, IR JSON): a 40,000-move script on the study
//!   scene; a 100-move script against a 40,000-object scene; a `loop palm`
//!   over 10,000 objects (K-means with the sampled silhouette, and the walk
//!   testing a branch on each of them).

use criterion::{criterion_group, criterion_main, Criterion};
use gesturec::simulate::{self, SimOptions};
use gesturec::world::scene::Scene;

fn study() -> Scene {
    Scene::from_json(include_str!("../../../examples/scenes/study.json")).expect("study scene")
}

fn pile(n: usize) -> Scene {
    let objs: Vec<String> = (0..n)
        .map(|i| {
            format!(
                r#"{{"id": "d{i}", "center": [0.30, -0.20, {}], "size": [0.05, 0.05, 0.001]}}"#,
                0.0005 + 0.001 * i as f64
            )
        })
        .collect();
    Scene::from_json(&format!(
        r#"{{"format": "gesturec-scene", "version": 1, "robot": {{"base": [0, 0, 0], "reach": 0.9}}, "objects": [{}]}}"#,
        objs.join(",")
    ))
    .expect("pile scene")
}

/// `n` small cubes on a grid of 0.05 m, in clumps of 100 (a large table).
fn many(n: usize) -> Scene {
    let side = (n as f64).sqrt().ceil() as usize;
    let objs: Vec<String> = (0..n)
        .map(|i| {
            let (gx, gy) = (i % side, i / side);
            // 10 x 10 clumps separated by gaps, so K-means finds groups
            let x = -5.0 + gx as f64 * 0.05 + (gx / 10) as f64 * 0.3;
            let y = -5.0 + gy as f64 * 0.05 + (gy / 10) as f64 * 0.3;
            format!(
                r#"{{"id": "c{i}", "center": [{x:.3}, {y:.3}, 0.01], "size": [0.02, 0.02, 0.02]}}"#
            )
        })
        .collect();
    Scene::from_json(&format!(
        r#"{{"format": "gesturec-scene", "version": 1, "robot": {{"base": [0, 0, 0], "reach": 20.0}}, "objects": [{}]}}"#,
        objs.join(",")
    ))
    .expect("large scene")
}

/// What `gesturec compile --scene` does with a script: the IR JSON.
fn compile_text(src: &str, scene: &Scene) -> usize {
    let program = gesturec::parse_script(src).expect("parses");
    let (mut ir, _) = gesturec::compile(&program, scene).expect("compiles");
    ir.annotate_lines(src);
    ir.to_json().len()
}

fn targets(c: &mut Criterion) {
    let mut g = c.benchmark_group("issue 12");
    g.sample_size(10);
    let study = study();
    let long: String = (0..20_000)
        .map(|_| "point @red point (0.30, 0.45)\npoint (0.30, 0.45) point (0.20, 0.30)\n")
        .collect();
    g.bench_function("compile a 40,000-move script (study scene)", |b| {
        b.iter(|| compile_text(&long, &study))
    });
    let big = many(40_000);
    let moves: String = (0..50)
        .map(|i| {
            format!(
                "point @c{} point (0.5, 0.5)\npoint (0.5, 0.5) point @c{}\n",
                i * 700,
                i * 700 + 1
            )
        })
        .collect();
    g.bench_function("compile 100 moves against 40,000 objects", |b| {
        b.iter(|| compile_text(&moves, &big))
    });
    let ten = many(10_000);
    // the walk visits every element and tests the branch on it (thumb-down:
    // the element is there, so the arm never runs and nothing piles up)
    let palm = "loop palm @c0\n  branch no\n    point @c0 point (12.0, 12.0)\n  end\nend\n";
    g.bench_function("compile a loop palm over 10,000 objects", |b| {
        b.iter(|| compile_text(palm, &ten))
    });
    g.finish();
}

fn bench(c: &mut Criterion) {
    let scene = study();
    let task4 =
        gesturec::parse_script(include_str!("../../../examples/tasks/task4.gest")).expect("task4");
    c.bench_function("compile task4 on the study scene", |b| {
        b.iter(|| gesturec::compile(&task4, &scene).expect("compiles"))
    });

    let pile = pile(200);
    let unstack = gesturec::parse_script("loop yes point (0.30, -0.20) point (0.55, 0.10) end")
        .expect("unstack");
    let (ir, _) = gesturec::compile(&unstack, &pile).expect("compiles");
    let opts = SimOptions {
        max_iterations: 1000,
        ..SimOptions::default()
    };
    c.bench_function("simulate unstacking 200 discs", |b| {
        b.iter(|| {
            let out = simulate::run(&ir, &pile, &opts).expect("runs");
            assert_eq!(out.trace.len(), 200);
        })
    });
}

criterion_group!(benches, bench, targets);
criterion_main!(benches);
