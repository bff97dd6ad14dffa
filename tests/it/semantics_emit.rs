//! Emitters and the IR schema: golden BT XML and listings for every example
//! (tests/data/golden/emit/, bless with UPDATE_GOLDEN=1), well-formed XML whose
//! custom nodes are all declared in TreeNodesModel, and every emitted IR
//! valid against docs/ir.schema.json.

use gesturec::emit::{bt, listing};
use gesturec::world::scene::Scene;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn study() -> Scene {
    Scene::from_json(&std::fs::read_to_string(root().join("examples/scenes/study.json")).unwrap())
        .unwrap()
}

/// Programs covering every construct (compiled on the study scene).
fn programs() -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = ["task1", "task2", "task3", "task4", "unstack"]
        .iter()
        .map(|t| {
            (
                t.to_string(),
                std::fs::read_to_string(root().join(format!("examples/tasks/{t}.gest"))).unwrap(),
            )
        })
        .collect();
    v.push((
        "chain".into(),
        "# if / else-if / else, nested in a repeat, a while with two conditions\n\
         loop\n  branch pinch 0.07\n    point @block_large point @tray\n  end\n  branch yes\n    point (0.55, -0.15) point (0.6, 0.2)\n  end\n  branch\n    point @red point @box\n  end\nend two yes\n\
         loop yes pinch 0.04\n  point @cube_small point (0.1, 0.4)\nend\n"
            .into(),
    ));
    v.push(("empty".into(), "# nothing\n".into()));
    // issue 12: programs that point where an object will be, and a pile
    v.push((
        "natural_move_then_take".into(),
        "point @red point (0.30, 0.45)\npoint (0.30, 0.45) point @tray\n".into(),
    ));
    v.push(("natural_round_trip".into(), "loop\n  point @red point (0.30, 0.45)\n  point (0.30, 0.45) point (0.20, 0.30)\nend three yes\n".into()));
    v.push((
        "natural_pick_after_branch".into(),
        "branch yes\n  point @blue point (0.30, 0.45)\nend\npoint (0.30, 0.45) point @tray\n"
            .into(),
    ));
    v.push((
        "pile".into(),
        "point @plate_1 point (0.60, 0.20)\npoint @plate_1 point (0.60, 0.20)\n".into(),
    ));
    v
}

fn compile(src: &str) -> gesturec::ir::Program {
    let (mut ir, _) = gesturec::compile(&gesturec::parse_script(src).unwrap(), &study()).unwrap();
    ir.annotate_lines(src);
    ir
}

use crate::golden::assert_golden as golden;

#[test]
fn bt_and_listing_golden() {
    for (name, src) in programs() {
        let ir = compile(&src);
        golden(
            &root().join(format!("tests/data/golden/emit/{name}.bt.xml")),
            &bt::emit(&ir, &bt::BtOptions::default()),
        );
        golden(
            &root().join(format!("tests/data/golden/emit/{name}.listing.txt")),
            &listing::emit(&ir),
        );
    }
}

const BUILTIN: &[&str] = &[
    "Sequence",
    "Fallback",
    "Repeat",
    "IfThenElse",
    "KeepRunningUntilFailure",
    "Inverter",
    "Script",
    "ScriptCondition",
    "LoopString",
    "AlwaysSuccess",
];

#[test]
fn bt_xml_is_well_formed_and_declares_every_custom_node() {
    for (name, src) in programs() {
        let xml = bt::emit(&compile(&src), &bt::BtOptions::default());
        let doc = roxmltree::Document::parse(&xml).unwrap_or_else(|e| panic!("{name}: {e}\n{xml}"));
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "root");
        assert_eq!(root.attribute("BTCPP_format"), Some("4"));
        let main = root.attribute("main_tree_to_execute").unwrap();
        let trees: Vec<_> = root
            .children()
            .filter(|n| n.has_tag_name("BehaviorTree"))
            .collect();
        assert_eq!(trees.len(), 1, "{name}");
        assert_eq!(trees[0].attribute("ID"), Some(main));
        let model = root
            .children()
            .find(|n| n.has_tag_name("TreeNodesModel"))
            .expect("TreeNodesModel");
        let declared: std::collections::HashMap<&str, Vec<&str>> = model
            .children()
            .filter(|n| n.is_element())
            .map(|n| {
                (
                    n.attribute("ID").unwrap(),
                    n.children()
                        .filter(|p| p.is_element())
                        .filter_map(|p| p.attribute("name"))
                        .collect(),
                )
            })
            .collect();
        for node in trees[0]
            .descendants()
            .filter(|n| n.is_element() && *n != trees[0])
        {
            let tag = node.tag_name().name();
            if BUILTIN.contains(&tag) {
                continue;
            }
            let ports = declared
                .get(tag)
                .unwrap_or_else(|| panic!("{name}: <{tag}> is not declared in TreeNodesModel"));
            for a in node.attributes() {
                assert!(
                    a.name() == "name" || ports.contains(&a.name()),
                    "{name}: <{tag}> has undeclared port {}",
                    a.name()
                );
            }
        }
        // every control node has children (BehaviorTree.CPP refuses empty ones)
        for node in trees[0].descendants().filter(|n| n.is_element()) {
            if [
                "Sequence",
                "Fallback",
                "Repeat",
                "IfThenElse",
                "KeepRunningUntilFailure",
                "Inverter",
                "LoopString",
            ]
            .contains(&node.tag_name().name())
            {
                assert!(
                    node.children().any(|c| c.is_element()),
                    "{name}: empty <{}>",
                    node.tag_name().name()
                );
            }
        }
    }
}

#[test]
fn if_chain_maps_to_nested_if_then_else() {
    let xml = bt::emit(&compile(&programs()[5].1), &bt::BtOptions::default());
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let outer = doc
        .descendants()
        .find(|n| n.has_tag_name("IfThenElse"))
        .unwrap();
    let kids: Vec<_> = outer.children().filter(|n| n.is_element()).collect();
    assert_eq!(kids.len(), 3);
    assert_eq!(kids[0].tag_name().name(), "WidthWithin");
    assert_eq!(
        kids[2].tag_name().name(),
        "IfThenElse",
        "else-if nests in the else slot"
    );
    let inner: Vec<_> = kids[2].children().filter(|n| n.is_element()).collect();
    assert_eq!(inner[0].tag_name().name(), "ObjectPresent");
    assert_eq!(
        inner[2].tag_name().name(),
        "Sequence",
        "the final else is the last arm's body"
    );
    let repeat = doc
        .descendants()
        .find(|n| n.has_tag_name("Repeat"))
        .unwrap();
    assert_eq!(repeat.attribute("num_cycles"), Some("2"));
}

#[test]
fn every_emitted_ir_is_valid_against_the_schema() {
    let schema: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root().join("docs/ir.schema.json")).unwrap())
            .unwrap();
    let validator = jsonschema::validator_for(&schema).expect("the schema itself is valid");
    for (name, src) in programs() {
        for annotate in [false, true] {
            let (mut ir, _) =
                gesturec::compile(&gesturec::parse_script(&src).unwrap(), &study()).unwrap();
            if annotate {
                ir.annotate_lines(&src);
            }
            let v: serde_json::Value = serde_json::from_str(&ir.to_json()).unwrap();
            let errors: Vec<String> = validator
                .iter_errors(&v)
                .map(|e| format!("{} at {}", e, e.instance_path()))
                .collect();
            assert!(errors.is_empty(), "{name}: {errors:#?}");
        }
    }
    // and the schema rejects what it should
    let mut bad: serde_json::Value =
        serde_json::from_str(&compile(&programs()[0].1).to_json()).unwrap();
    bad["version"] = serde_json::json!(2);
    assert!(!validator.is_valid(&bad));
    let mut bad: serde_json::Value =
        serde_json::from_str(&compile(&programs()[1].1).to_json()).unwrap();
    bad["program"][0]["count"] = serde_json::json!(0);
    assert!(!validator.is_valid(&bad));
}

#[test]
fn session_spans_validate_too() {
    use gesturec::language::token::{Deixis, Payload, Span, Terminal, Token};
    let ses = |f| Span::Session {
        frame_start: f,
        frame_end: f + 20,
        t_start: f as f64 / 30.0,
        t_end: (f + 20) as f64 / 30.0,
    };
    let toks = vec![
        Token::with_payload(
            Terminal::Point,
            Payload::Deixis {
                deixis: Deixis::Ray {
                    origin: [0.2, 0.3, 0.4],
                    direction: [0.0, 0.0, -1.0],
                },
            },
            ses(0),
        ),
        Token::with_payload(
            Terminal::Point,
            Payload::Deixis {
                deixis: Deixis::Table { x: 0.6, y: 0.2 },
            },
            ses(40),
        ),
    ];
    let (ir, _) = gesturec::compile(&gesturec::parse_tokens(toks).unwrap(), &study()).unwrap();
    let schema: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root().join("docs/ir.schema.json")).unwrap())
            .unwrap();
    let v: serde_json::Value = serde_json::from_str(&ir.to_json()).unwrap();
    assert!(jsonschema::is_valid(&schema, &v));
    assert_eq!(v["program"][0]["span"]["kind"], "session");
    let xml = bt::emit(&ir, &bt::BtOptions::default());
    assert!(xml.contains("name=\"move f0-60\""), "{xml}");
}

/// Runs `tools/bt_cpp_run.py` (real BehaviorTree.CPP through `behaviortreepy`) on an
/// emitted tree; `None` when the bindings are not installed outside CI.
fn run_in_btcpp(xml: &str, successes: u32) -> Option<serde_json::Value> {
    let probe = std::process::Command::new("python3")
        .args(["-c", "import behaviortreepy"])
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must install behaviortreepy (.ci/run)"
        );
        eprintln!("python3 with behaviortreepy not found (pip install behaviortreepy==0.1.4): BehaviorTree.CPP run skipped");
        return None;
    }
    let dir = std::env::temp_dir().join(format!("gesturec-btcpp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("tree-{successes}-{}.xml", xml.len()));
    std::fs::write(&file, xml).unwrap();
    let out = std::process::Command::new("python3")
        .arg(root().join("tools/bt_cpp_run.py"))
        .arg(&file)
        .args(["--successes", &successes.to_string()])
        .output()
        .expect("run python3");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|_| panic!("{}", String::from_utf8_lossy(&out.stderr)));
    assert!(
        out.status.success() && v.get("error").is_none(),
        "BehaviorTree.CPP rejected the tree: {v}\n{xml}"
    );
    Some(v)
}

/// What BehaviorTree.CPP did: its final status and the custom actions in tick order.
fn btcpp_actions(name: &str, src: &str, successes: u32) -> Option<(String, Vec<String>)> {
    let xml = bt::emit(&compile(src), &bt::BtOptions::default());
    let v = run_in_btcpp(&xml, successes)?;
    let acts = v["ticks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t[0].as_str().unwrap().to_string())
        .filter(|k| k == "Pick" || k == "Place")
        .collect();
    let status = v["status"].as_str().unwrap().to_string();
    eprintln!(
        "{name} (conditions succeed {successes} times): {status}, {} actions",
        v["ticks"].as_array().unwrap().len()
    );
    Some((status, acts))
}

#[test]
fn every_tree_loads_and_runs_in_behaviortree_cpp() {
    let progs = programs();
    let src = |n: &str| progs.iter().find(|(k, _)| k == n).unwrap().1.clone();
    let moves = |acts: &[String]| {
        assert!(acts.chunks(2).all(|c| c == ["Pick", "Place"]), "{acts:?}");
        acts.len() / 2
    };
    // (program, condition successes, final status, moves): sequences, repeat 3, a
    // for-each over the three cubes of the palm's group, a for-each whose branch
    // holds always or never, a while loop that runs 3 times or into its guard (100).
    let cases: &[(&str, u32, &str, usize)] = &[
        ("task1", 0, "SUCCESS", 3),
        ("task2", 0, "SUCCESS", 3),
        ("task3", 0, "SUCCESS", 3),
        ("task4", 1000, "SUCCESS", 3),
        ("task4", 0, "SUCCESS", 0),
        ("unstack", 3, "SUCCESS", 3),
        ("unstack", 1000, "FAILURE", 100),
        ("empty", 0, "SUCCESS", 0),
        ("natural_move_then_take", 0, "SUCCESS", 2),
        ("natural_round_trip", 0, "SUCCESS", 6),
        ("natural_pick_after_branch", 1000, "SUCCESS", 2),
        ("natural_pick_after_branch", 0, "SUCCESS", 1),
        ("pile", 0, "SUCCESS", 2),
    ];
    for &(name, successes, status, n) in cases {
        let Some((got_status, acts)) = btcpp_actions(name, &src(name), successes) else {
            return;
        };
        assert_eq!(
            (got_status.as_str(), moves(&acts)),
            (status, n),
            "{name} with {successes} condition successes"
        );
    }
    // Every program, every condition outcome: BehaviorTree.CPP accepts and finishes it.
    for (name, s) in &progs {
        for successes in [0, 2] {
            btcpp_actions(name, s, successes);
        }
    }
}
