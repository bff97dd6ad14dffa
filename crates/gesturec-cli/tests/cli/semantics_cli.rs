//! The `compile --scene --emit` and `simulate` commands: outputs and exit codes.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn gesturec(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gesturec"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

const SCENE: &str = "examples/scenes/study.json";

#[test]
fn compile_defaults_to_ir_with_a_scene() {
    let (code, out, err) = gesturec(&["compile", "examples/tasks/task4.gest", "--scene", SCENE]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["format"], "gesturec-ir");
    assert_eq!(v["program"][0]["op"], "for_each");
    assert_eq!(v["program"][0]["span"]["line"], 2);
    // without a scene: the AST, as before
    let (code, out, _) = gesturec(&["compile", "examples/tasks/task4.gest"]);
    assert_eq!(code, 0);
    assert!(out.starts_with("program\n  for-each"), "{out}");
    for emit in ["bt", "listing", "tokens", "ast"] {
        let (code, out, err) = gesturec(&[
            "compile",
            "examples/tasks/task4.gest",
            "--scene",
            SCENE,
            "--emit",
            emit,
        ]);
        assert_eq!(code, 0, "{emit}: {err}");
        assert!(!out.is_empty());
    }
}

#[test]
fn compile_exit_codes() {
    // ir without a scene: usage
    let (code, _, err) = gesturec(&["compile", "examples/tasks/task4.gest", "--emit", "ir"]);
    assert_eq!(code, 2);
    assert!(err.contains("--scene"), "{err}");
    // missing scene file: I/O
    assert_eq!(
        gesturec(&[
            "compile",
            "examples/tasks/task4.gest",
            "--scene",
            "no/such.json"
        ])
        .0,
        2
    );
    // a semantic error: rejected, located
    let dir = std::env::temp_dir().join(format!("gesturec-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.gest");
    std::fs::write(&bad, "point @nope point (0.5, 0.0)\n").unwrap();
    let (code, _, err) = gesturec(&["compile", bad.to_str().unwrap(), "--scene", SCENE]);
    assert_eq!(code, 1);
    assert!(err.contains("bad.gest:1:1: error[E0402]"), "{err}");
    // a bad scene: rejected, located in the scene file
    let scene = dir.join("scene.json");
    std::fs::write(&scene, "{\"format\": \"gesturec-scene\", \"version\": 1,\n \"robot\": {\"base\": [0, 0, 0], \"reach\": 0.85},\n \"objects\": [{\"id\": \"a\", \"center\": [0, 0, 0], \"size\": [0.1, 0, 0.1]}]}\n").unwrap();
    let (code, _, err) = gesturec(&[
        "compile",
        "examples/tasks/task4.gest",
        "--scene",
        scene.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("scene.json:3:"), "{err}");
}

#[test]
fn simulate_writes_the_final_scene_and_traces() {
    let dir = std::env::temp_dir().join(format!("gesturec-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fin = dir.join("final.json");
    let (code, out, err) = gesturec(&[
        "simulate",
        "examples/tasks/task4.gest",
        "--scene",
        SCENE,
        "-o",
        fin.to_str().unwrap(),
        "--trace",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.is_empty());
    assert_eq!(err.lines().count(), 2, "{err}");
    assert!(
        err.starts_with("step 1 (line 4, column 5): cube_small"),
        "{err}"
    );
    let written =
        gesturec::world::scene::Scene::from_json(&std::fs::read_to_string(&fin).unwrap()).unwrap();
    let expected = gesturec::world::scene::Scene::from_json(
        &std::fs::read_to_string(root().join("examples/expected/task4.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(written, expected);
    // the IR as input runs the same
    let ir = dir.join("task4.ir.json");
    assert_eq!(
        gesturec(&[
            "compile",
            "examples/tasks/task4.gest",
            "--scene",
            SCENE,
            "-o",
            ir.to_str().unwrap()
        ])
        .0,
        0
    );
    let (code, out, _) = gesturec(&["simulate", ir.to_str().unwrap(), "--scene", SCENE]);
    assert_eq!(code, 0);
    assert_eq!(
        gesturec::world::scene::Scene::from_json(&out).unwrap(),
        expected
    );
    // a runtime error: exit 1 with the step
    let guard = dir.join("guard.gest");
    std::fs::write(
        &guard,
        "loop yes\n  point (0.20, 0.30) point (0.20, 0.30)\nend\n",
    )
    .unwrap();
    let (code, _, err) = gesturec(&[
        "simulate",
        guard.to_str().unwrap(),
        "--scene",
        SCENE,
        "--max-iterations",
        "7",
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("W0402") && err.contains("E0502") && err.contains("after 7 iterations"),
        "{err}"
    );
}
