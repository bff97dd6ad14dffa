//! The simulator on fresh ("held-out" style) scenes and scripts written here in
//! the contract formats, with final positions computed by hand in comments.

use gesturec::simulate::{self, SimOptions};
use gesturec::world::scene::Scene;

fn scene(json: &str) -> Scene {
    Scene::from_json(json).unwrap_or_else(|e| panic!("{e}"))
}

fn sim(scene: &Scene, src: &str) -> simulate::SimOutcome {
    let (ir, _) = gesturec::compile(&gesturec::parse_script(src).unwrap(), scene)
        .unwrap_or_else(|e| panic!("{e}"));
    // the IR read back from JSON runs the same
    let back = gesturec::ir::Program::from_json(&ir.to_json()).unwrap();
    let a = simulate::run(&ir, scene, &SimOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let b = simulate::run(&back, scene, &SimOptions::default()).unwrap();
    assert_eq!(a, b);
    a
}

fn assert_at(s: &Scene, id: &str, want: [f64; 3]) {
    let got = s.object(id).unwrap().center;
    assert!(
        got.iter().zip(want).all(|(g, w)| (g - w).abs() < 1e-6),
        "{id} at {got:?}, expected {want:?}"
    );
}

/// A raised table (z = 0.75), the robot off the origin, a rotated brick.
const WORKBENCH: &str = r#"{"format": "gesturec-scene", "version": 1,
  "table": {"z": 0.75},
  "robot": {"base": [0.1, 0.0, 0.75], "reach": 0.7},
  "objects": [
    {"id": "peg_a", "label": "peg", "center": [0.40, 0.20, 0.77], "size": [0.02, 0.02, 0.04]},
    {"id": "peg_b", "label": "peg", "center": [0.45, 0.22, 0.77], "size": [0.035, 0.035, 0.04], "yaw": 0.2},
    {"id": "brick", "label": "brick", "center": [0.42, 0.16, 0.775], "size": [0.08, 0.05, 0.05], "yaw": 1.5707963267948966},
    {"id": "bin", "label": "bin", "center": [0.10, -0.40, 0.80], "size": [0.16, 0.16, 0.10]},
    {"id": "base_plate", "label": "plate", "center": [-0.30, 0.20, 0.76], "size": [0.20, 0.10, 0.02]}
  ]}"#;

#[test]
fn for_each_with_an_if_else_if_else_chain_on_pinch_widths() {
    let s = scene(WORKBENCH);
    let src = "loop palm (0.43, 0.19)
  branch pinch 0.02
    point @peg_a point @bin
  end
  branch pinch 0.035
    point @peg_a point @base_plate
  end
  branch
    point @peg_a point (0.30, 0.35)
  end
end";
    let out = sim(&s, src);
    // Visiting order: brick (top 0.80) first, then peg_a and peg_b (top 0.79, scene order).
    // brick: width 0.05 (its smaller horizontal side; yaw does not change it):
    //   not in [0.01, 0.03] nor [0.025, 0.045]: the else puts it on the table at
    //   (0.30, 0.35), centre z = 0.75 + 0.025.
    assert_at(&out.final_scene, "brick", [0.30, 0.35, 0.775]);
    // peg_a: width 0.02 in [0.01, 0.03]: into the bin (top 0.85): z = 0.85 + 0.02.
    assert_at(&out.final_scene, "peg_a", [0.10, -0.40, 0.87]);
    // peg_b: width 0.035 in [0.025, 0.045]: onto the base plate (top 0.77): z = 0.79.
    assert_at(&out.final_scene, "peg_b", [-0.30, 0.20, 0.79]);
    assert_eq!(out.trace.len(), 3);
    assert_eq!(
        out.trace
            .iter()
            .map(|e| e.object.as_str())
            .collect::<Vec<_>>(),
        ["brick", "peg_a", "peg_b"]
    );
    // the final scene is a valid scene in the same format, orientation kept
    let again = scene(&out.final_scene.to_json());
    assert_eq!(
        again.object("brick").unwrap().yaw,
        s.object("brick").unwrap().yaw
    );
}

#[test]
fn a_ray_target_meets_the_raised_table() {
    let s = scene(WORKBENCH);
    // pick peg_b with a ray from above-front; target ray from (0.2, 0.3, 1.05)
    // along (0, 0.1, -1): meets z = 0.75 at λ = 0.3, (0.20, 0.33).
    let out = sim(
        &s,
        "point (0.45, 0.10, 1.0) -> (0, 0.48, -0.92) point (0.2, 0.3, 1.05) -> (0, 0.1, -1)",
    );
    assert_eq!(out.trace[0].object, "peg_b");
    assert_at(&out.final_scene, "peg_b", [0.20, 0.33, 0.77]);
}

/// A thin pile of 12 discs 0.01 high, a free spot, and two blocks.
fn discs() -> Scene {
    let mut objs = Vec::new();
    for i in 0..12 {
        objs.push(format!(
            r#"{{"id": "d{i:02}", "label": "disc", "center": [0.30, -0.20, {:.3}], "size": [0.05, 0.05, 0.01]}}"#,
            0.005 + 0.01 * i as f64
        ));
    }
    objs.push(r#"{"id": "a", "center": [0.20, 0.30, 0.03], "size": [0.06, 0.06, 0.06]}"#.into());
    objs.push(r#"{"id": "b", "center": [0.40, 0.30, 0.02], "size": [0.04, 0.04, 0.04]}"#.into());
    scene(&format!(
        r#"{{"format": "gesturec-scene", "version": 1, "robot": {{"base": [0, 0, 0], "reach": 0.9}}, "objects": [{}]}}"#,
        objs.join(",\n")
    ))
}

#[test]
fn repeat_counts_ten_and_five() {
    let s = discs();
    // ten: the top 10 discs move, the pile comes out inverted at (0.5, 0.0)
    let out = sim(&s, "loop point (0.30, -0.20) point (0.50, 0.0) end ten yes");
    assert_eq!(out.trace.len(), 10);
    for i in 0..12 {
        let id = format!("d{i:02}");
        if i < 2 {
            assert_at(&out.final_scene, &id, s.object(&id).unwrap().center);
        } else {
            // d11 moved first (z 0.005), d02 last (z 0.095)
            assert_at(
                &out.final_scene,
                &id,
                [0.50, 0.0, 0.005 + 0.01 * (11 - i) as f64],
            );
        }
    }
    // palm as the digit 5, and ten + three = 13 (more than the pile: the 13th pick finds nothing)
    assert_eq!(
        sim(
            &s,
            "loop point (0.30, -0.20) point (0.50, 0.0) end palm yes"
        )
        .trace
        .len(),
        5
    );
    // The checker walks the 13 iterations too: the 13th pick finds nothing on
    // every path, so it rejects the program (E0404); the simulator agrees.
    let program =
        gesturec::parse_script("loop point (0.30, -0.20) point (0.50, 0.0) end ten three yes")
            .unwrap();
    let rejected = gesturec::compile(&program, &s).unwrap_err();
    assert_eq!(rejected.0[0].code, "E0404", "{rejected}");
    let (ir, _) = gesturec::semantics::check(&program, &s, &Default::default());
    let err = simulate::run(&ir.unwrap(), &s, &SimOptions::default()).unwrap_err();
    assert_eq!(err.0[0].code, "E0501");
    assert!(
        err.0[0].message.starts_with("step 13:"),
        "{}",
        err.0[0].message
    );
}

#[test]
fn while_unstacks_the_whole_pile_then_stops() {
    let s = discs();
    let out = sim(&s, "loop yes point (0.30, -0.20) point (0.50, 0.0) end");
    assert_eq!(out.trace.len(), 12);
    assert_at(&out.final_scene, "d00", [0.50, 0.0, 0.115]);
    // the guard: 11 iterations are not enough for 12 discs
    let (ir, _) = gesturec::compile(
        &gesturec::parse_script("loop yes point (0.30, -0.20) point (0.50, 0.0) end").unwrap(),
        &s,
    )
    .unwrap();
    let err = simulate::run(
        &ir,
        &s,
        &SimOptions {
            max_iterations: 11,
            ..SimOptions::default()
        },
    )
    .unwrap_err();
    assert_eq!(err.0[0].code, "E0502");
    let ok = simulate::run(
        &ir,
        &s,
        &SimOptions {
            max_iterations: 12,
            ..SimOptions::default()
        },
    )
    .unwrap();
    assert_eq!(ok.trace.len(), 12);
}

#[test]
fn branches_guard_picks_of_objects_that_are_gone() {
    let s = discs();
    // b goes away first; then "if b is (still) there, move it" does not run and
    // the else stacks a (0.06 high) on b at (0.5, 0.2): z = 0.04 + 0.03.
    let src = "point @b point (0.50, 0.20)
branch yes
  point @b point (0.10, 0.40)
end
branch
  point @a point @b
end";
    let out = sim(&s, src);
    assert_eq!(out.trace.len(), 2);
    assert_at(&out.final_scene, "b", [0.50, 0.20, 0.02]);
    assert_at(&out.final_scene, "a", [0.50, 0.20, 0.07]);
    // thumb-down: "if b is not there" holds now
    let src = "point @b point (0.50, 0.20)
branch no
  point @a point (0.10, 0.40)
end";
    // the subject is what the body's first move picks: a, which is there, so nothing happens
    assert_eq!(sim(&s, src).trace.len(), 1);
}

#[test]
fn for_each_element_presence_and_nested_loops() {
    let s = discs();
    // for each object of the group around a and b: move it twice with a
    // repeat... a repeat of the element's move puts it at the same target twice
    // (the second time it lands on the table again at the same spot).
    let src = "loop palm @a
  loop
    point @a point (0.10, 0.50)
  end two yes
  branch yes
    point @a point (0.60, 0.10)
  end
end";
    let out = sim(&s, src);
    // group {a, b}: a (top 0.06) first. Element presence: the element is "there"
    // while its footprint still contains where it stood when its iteration began;
    // after the repeat it is at (0.10, 0.50), so the branch does not run.
    assert_at(&out.final_scene, "a", [0.10, 0.50, 0.03]);
    // b: the repeat puts it on a (top 0.06): z = 0.08; again the branch does not run.
    assert_at(&out.final_scene, "b", [0.10, 0.50, 0.08]);
    assert_eq!(out.trace.len(), 4);
}

#[test]
fn trace_describes_each_move() {
    let s = discs();
    let out = sim(&s, "point @a point @b");
    assert_eq!(
        out.trace[0].describe(),
        "step 1 (bytes 0..17): a (0.200, 0.300, 0.030) -> (0.400, 0.300, 0.070) on b"
    );
}

#[test]
fn a_hand_written_ir_cannot_run_forever() {
    let s = discs();
    let (ir, _) = gesturec::compile(
        &gesturec::parse_script("loop branch no point @a point (0.6, 0.0) end end two yes")
            .unwrap(),
        &s,
    )
    .unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&ir.to_json()).unwrap();
    v["program"][0]["count"] = serde_json::json!(1_000_000_000_000u64);
    let ir = gesturec::ir::Program::from_json(&v.to_string()).unwrap();
    let err = simulate::run(
        &ir,
        &s,
        &SimOptions {
            max_nodes: 10_000,
            ..SimOptions::default()
        },
    )
    .unwrap_err();
    assert_eq!(err.0[0].code, "E0507");
    // and an IR of another version is refused
    v["version"] = serde_json::json!(2);
    assert_eq!(
        gesturec::ir::Program::from_json(&v.to_string())
            .unwrap_err()
            .0[0]
            .code,
        "E0506"
    );
}
