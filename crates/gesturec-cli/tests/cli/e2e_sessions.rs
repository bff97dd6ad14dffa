//! End to end: a synthesized landmark session → tokens → program → simulated
//! final scene, compared with the expected final scene (examples/expected,
//! checked by hand computation in tests/semantics_tasks.rs). Every study task,
//! from its bundled session (examples/sessions, through the CLI) and from
//! sessions synthesized here with several other seeds (through the library).

use gesturec::hands::check::Tolerance;
use gesturec::hands::classify::OnnxClassifier;
use gesturec::hands::pipeline::{tokens_from_reader, PipelineOptions};
use gesturec::simulate::{run, SimOptions};
use gesturec::world::scene::Scene;
use gesturec_lab::synth::{synth_session_from_script, SessionConfig};
use std::process::Command;

/// Seeds of the synthesized sessions (the bundled ones use seeds 1 to 4).
const SEEDS: [u64; 10] = [11, 12, 13, 14, 15, 16, 17, 18, 19, 20];

fn centers(v: &serde_json::Value) -> Vec<(String, [f64; 3])> {
    v["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            let c = o["center"].as_array().unwrap();
            (
                o["id"].as_str().unwrap().to_string(),
                [
                    c[0].as_f64().unwrap(),
                    c[1].as_f64().unwrap(),
                    c[2].as_f64().unwrap(),
                ],
            )
        })
        .collect()
}

fn root() -> &'static str {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../..")
}

fn expected(n: u32) -> serde_json::Value {
    serde_json::from_str(
        &std::fs::read_to_string(format!("{}/examples/expected/task{n}.json", root())).unwrap(),
    )
    .unwrap()
}

/// Every object ends within the evaluation's table-point tolerance (4 cm,
/// `pipeline::eval::Tolerance`) of where it should: placements on objects are exact,
/// table points found by a pointing ray measured from landmarks are not.
fn same_places(what: &str, got: &serde_json::Value, want: &serde_json::Value) {
    let (got, want) = (centers(got), centers(want));
    assert_eq!(got.len(), want.len(), "{what}");
    for ((gi, gc), (wi, wc)) in got.iter().zip(&want) {
        assert_eq!(gi, wi, "{what}");
        let d = gc
            .iter()
            .zip(wc)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            d < Tolerance::default().table,
            "{what}: {gi} ends at {gc:?}, expected {wc:?}"
        );
    }
}

/// Synthesizes task `n` with `seed`, and runs landmarks → tokens → AST → IR → simulation.
fn session_final_scene(
    n: u32,
    seed: u64,
    clf: &mut OnnxClassifier,
    scene: &Scene,
) -> Result<serde_json::Value, String> {
    let script =
        std::fs::read_to_string(format!("{}/examples/tasks/task{n}.gest", root())).unwrap();
    let mut session = Vec::new();
    synth_session_from_script(
        &script,
        Some(scene),
        &SessionConfig::new(seed),
        &mut session,
    )
    .map_err(|e| format!("synth: {e}"))?;
    let toks = tokens_from_reader(&session[..], "session", clf, &PipelineOptions::default())
        .map_err(|e| format!("pipeline: {e:?}"))?;
    let shown: Vec<String> = toks.tokens.iter().map(|t| t.to_gest()).collect();
    let ast = gesturec::parse_tokens(toks.tokens).map_err(|d| format!("parse {shown:?}: {d:?}"))?;
    let (ir, _warnings) =
        gesturec::compile(&ast, scene).map_err(|d| format!("compile {shown:?}: {d:?}"))?;
    let out = run(&ir, scene, &SimOptions::default())
        .map_err(|d| format!("simulate {shown:?}: {d:?}"))?;
    Ok(serde_json::from_str(&out.final_scene.to_json()).unwrap())
}

fn check_seeds(n: u32) {
    let scene = Scene::from_json(
        &std::fs::read_to_string(format!("{}/examples/scenes/study.json", root())).unwrap(),
    )
    .unwrap();
    let mut clf = OnnxClassifier::embedded().expect("embedded model");
    let want = expected(n);
    for seed in SEEDS {
        let what = format!("task{n} seed {seed}");
        let got = session_final_scene(n, seed, &mut clf, &scene)
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        same_places(&what, &got, &want);
    }
}

fn check_task(n: u32) {
    let out = Command::new(env!("CARGO_BIN_EXE_gesturec"))
        .current_dir(root())
        .args([
            "simulate",
            &format!("examples/sessions/task{n}.jsonl"),
            "--scene",
            "examples/scenes/study.json",
        ])
        .output()
        .expect("run gesturec");
    assert_eq!(
        out.status.code(),
        Some(0),
        "task{n}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got: serde_json::Value = serde_json::from_slice(&out.stdout).expect("final scene JSON");
    same_places(&format!("bundled task{n}"), &got, &expected(n));
}

#[test]
fn task1_sequence_session_reaches_the_expected_scene() {
    check_task(1);
}

#[test]
fn task2_repeat_session_reaches_the_expected_scene() {
    check_task(2);
}

#[test]
fn task3_for_each_session_reaches_the_expected_scene() {
    check_task(3);
}

#[test]
fn task4_conditional_for_each_session_reaches_the_expected_scene() {
    check_task(4);
}

#[test]
fn task1_sessions_of_other_seeds_reach_the_expected_scene() {
    check_seeds(1);
}

#[test]
fn task2_sessions_of_other_seeds_reach_the_expected_scene() {
    check_seeds(2);
}

#[test]
fn task3_sessions_of_other_seeds_reach_the_expected_scene() {
    check_seeds(3);
}

#[test]
fn task4_sessions_of_other_seeds_reach_the_expected_scene() {
    check_seeds(4);
}
