//! The study's four tasks (and the unstacking while loop) end to end on the
//! study scene: compile, simulate, compare with `examples/expected/*.json`
//! (written with UPDATE_GOLDEN=1) AND with positions computed by hand here,
//! so the expected files are not just the simulator's own output.

use gesturec::simulate::{self, SimOptions};
use gesturec::world::scene::Scene;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn study() -> Scene {
    Scene::from_json(&std::fs::read_to_string(root().join("examples/scenes/study.json")).unwrap())
        .unwrap()
}

fn run(task: &str) -> Scene {
    let src = std::fs::read_to_string(root().join(format!("examples/tasks/{task}.gest"))).unwrap();
    let program = gesturec::parse_script(&src).unwrap();
    let scene = study();
    let (ir, warnings) = gesturec::compile(&program, &scene).unwrap();
    assert!(warnings.is_empty(), "{task}: {warnings}");
    simulate::run(&ir, &scene, &SimOptions::default())
        .unwrap()
        .final_scene
}

fn at(s: &Scene, id: &str) -> [f64; 3] {
    s.object(id).unwrap_or_else(|| panic!("no {id}")).center
}

fn close(a: [f64; 3], b: [f64; 3]) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6)
}

/// Checks the moved objects against hand-computed positions and that every
/// other object stayed where it was; then compares with the expected file.
fn check(task: &str, moved: &[(&str, [f64; 3])]) {
    let fin = run(task);
    let start = study();
    for o in &start.objects {
        let want = moved
            .iter()
            .find(|(id, _)| *id == o.id)
            .map(|(_, p)| *p)
            .unwrap_or(o.center);
        let got = at(&fin, &o.id);
        assert!(
            close(got, want),
            "{task}: {} is at {got:?}, expected {want:?}",
            o.id
        );
    }
    let path = root().join(format!("examples/expected/{task}.json"));
    if crate::golden::blessing() {
        std::fs::write(&path, fin.to_json() + "\n").unwrap();
    }
    let expected = Scene::from_json(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(expected.objects.len(), fin.objects.len());
    for (e, f) in expected.objects.iter().zip(&fin.objects) {
        assert_eq!(e.id, f.id);
        assert!(
            close(e.center, f.center),
            "{task}: {} differs from {}",
            e.id,
            path.display()
        );
    }
}

#[test]
fn task1_sequence_of_pick_and_place() {
    // red: ray straight down at (0.20, 0.30) picks it; the target ray from
    // (0.60, 0.40, 0.40) along (0, -0.25, -1) meets z = 0 at λ = 0.4: (0.60, 0.30).
    // blue onto the tray (top 0.01): centre z = 0.01 + 0.02.
    // green on red, which is now at (0.60, 0.30) (top 0.04): z = 0.06.
    check(
        "task1",
        &[
            ("red", [0.60, 0.30, 0.02]),
            ("blue", [0.05, -0.55, 0.03]),
            ("green", [0.60, 0.30, 0.06]),
        ],
    );
}

#[test]
fn task2_repeat_three_times_moves_the_pile() {
    // The pile at (0.55, -0.15), plates 0.02 high: the top one first, each
    // placed on the previous at (0.60, 0.20): the pile comes out inverted.
    check(
        "task2",
        &[
            ("plate_3", [0.60, 0.20, 0.01]),
            ("plate_2", [0.60, 0.20, 0.03]),
            ("plate_1", [0.60, 0.20, 0.05]),
        ],
    );
}

#[test]
fn task3_for_each_moves_the_group() {
    // The group under the palm at (0.25, 0.32) is red, blue, green (all equally
    // high: scene order). Each goes onto the tray (top 0.01), stacking: 0.03, 0.07, 0.11.
    check(
        "task3",
        &[
            ("red", [0.05, -0.55, 0.03]),
            ("blue", [0.05, -0.55, 0.07]),
            ("green", [0.05, -0.55, 0.11]),
        ],
    );
}

#[test]
fn task4_for_each_with_a_pinch_condition() {
    // Group: block_large (0.07 wide, top 0.06, visited first), cube_small
    // (0.04), cube_mid (0.035). pinch 0.04 ± 0.01 holds for the two cubes:
    // onto the box (top 0.10): cube_small at 0.12, cube_mid on it at 0.14 + 0.0175.
    check(
        "task4",
        &[
            ("cube_small", [0.30, -0.35, 0.12]),
            ("cube_mid", [0.30, -0.35, 0.1575]),
        ],
    );
}

#[test]
fn while_loop_unstacks_the_pile() {
    check(
        "unstack",
        &[
            ("plate_3", [0.60, 0.20, 0.01]),
            ("plate_2", [0.60, 0.20, 0.03]),
            ("plate_1", [0.60, 0.20, 0.05]),
        ],
    );
}

#[test]
fn every_task_emits_well_formed_bt_and_valid_ir() {
    for task in ["task1", "task2", "task3", "task4", "unstack"] {
        let src =
            std::fs::read_to_string(root().join(format!("examples/tasks/{task}.gest"))).unwrap();
        let (ir, _) = gesturec::compile(&gesturec::parse_script(&src).unwrap(), &study()).unwrap();
        let xml = gesturec::emit::bt::emit(&ir, &Default::default());
        roxmltree::Document::parse(&xml).unwrap_or_else(|e| panic!("{task}: {e}"));
        let back = gesturec::ir::Program::from_json(&ir.to_json()).unwrap();
        assert_eq!(back, ir, "{task}: the IR does not read back the same");
    }
}

#[test]
fn the_study_scene_has_the_documented_groups() {
    // What the session synthesiser and docs rely on: four groups (the highest
    // silhouette puts the two containers, 0.32 m apart, together).
    let s = study();
    let points: Vec<[f64; 2]> = s
        .objects
        .iter()
        .map(|o| [o.center[0], o.center[1]])
        .collect();
    let c = gesturec::semantics::groups::cluster(&points);
    let mut groups: Vec<Vec<&str>> = c
        .groups
        .iter()
        .map(|g| {
            let mut ids: Vec<&str> = g.iter().map(|&i| s.objects[i].id.as_str()).collect();
            ids.sort();
            ids
        })
        .collect();
    groups.sort();
    assert_eq!(
        groups,
        vec![
            vec!["block_large", "cube_mid", "cube_small"],
            vec!["blue", "green", "red"],
            vec!["box", "tray"],
            vec!["plate_1", "plate_2", "plate_3"],
        ]
    );
    // palm @ID selects the same group as the palm point of task 4
    let by_point =
        gesturec::parse_script("loop palm (0.42, 0.10) point @cube_small point @box end").unwrap();
    let by_id =
        gesturec::parse_script("loop palm @cube_mid point @cube_small point @box end").unwrap();
    let group = |p| match gesturec::compile(&p, &s).unwrap().0.program.remove(0) {
        gesturec::ir::Node::ForEach { group, .. } => group.members,
        other => panic!("{other:?}"),
    };
    assert_eq!(group(by_point), group(by_id));
}
