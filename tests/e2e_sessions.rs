//! End to end: a synthesized landmark session (examples/sessions) → tokens →
//! program → simulated final scene, compared with the expected final scene
//! (examples/expected, checked by hand computation in tests/semantics_tasks.rs).
//!
//! Task 4 is not here yet: the classifier takes some resting hands for
//! thumb-down, which adds a condition to its branch (see docs/session.md).

use std::process::Command;

fn centers(v: &serde_json::Value) -> Vec<(String, [f64; 3])> {
    v["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            let c = o["center"].as_array().unwrap();
            (o["id"].as_str().unwrap().to_string(), [c[0].as_f64().unwrap(), c[1].as_f64().unwrap(), c[2].as_f64().unwrap()])
        })
        .collect()
}

fn check_task(n: u32) {
    let root = env!("CARGO_MANIFEST_DIR");
    let out = Command::new(env!("CARGO_BIN_EXE_gesturec"))
        .current_dir(root)
        .args(["simulate", &format!("examples/sessions/task{n}.jsonl"), "--scene", "examples/scenes/study.json"])
        .output()
        .expect("run gesturec");
    assert_eq!(out.status.code(), Some(0), "task{n}: {}", String::from_utf8_lossy(&out.stderr));
    let got: serde_json::Value = serde_json::from_slice(&out.stdout).expect("final scene JSON");
    let want: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(format!("{root}/examples/expected/task{n}.json")).unwrap()).unwrap();
    let (got, want) = (centers(&got), centers(&want));
    assert_eq!(got.len(), want.len());
    for ((gi, gc), (wi, wc)) in got.iter().zip(&want) {
        assert_eq!(gi, wi);
        // Pointing rays measured from landmarks land within 2 cm of the scripted spot.
        let d = gc.iter().zip(wc).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(d < 0.02, "task{n}: {gi} ends at {gc:?}, expected {wc:?}");
    }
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
