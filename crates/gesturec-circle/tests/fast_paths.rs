//! The fast paths of `gesturec circle` (issue 16: a 1,000-robot arena under
//! 1 s) decide exactly what the plain ones decide: the typed arena reader
//! against the JSON-tree reader, the single-writer read cache against the
//! plain memory store and against a cache that re-reads on every call, and
//! the decisions of a generated 100-robot arena against those recorded with
//! the binary before the fast paths. Timing is measured with the commands of
//! docs/circle.md, never asserted here.

use gesturec_circle::arena::{synthesize, Layout, Scenario, Sensor, UserModel};
use gesturec_circle::command::Direction;
use gesturec_circle::config::Config;
use gesturec_circle::input::{
    arena_to_json, parse_arena, parse_arena_general, parse_arena_scan, parse_arena_serde, Arena,
};
use gesturec_circle::robot::{run_arena, run_robots};
use gesturec_circle::store::{CachedStore, FailSoft, MemoryStore, RecordCheck};
use std::process::Command;

fn arena(seed: u64, layout: Layout, hard: bool, noise: f64) -> Arena {
    let sc = Scenario {
        seed,
        layout,
        sensor: Sensor {
            noise_px: noise,
            rate_hz: 15.0,
            hand_dropout: if hard { 0.1 } else { 0.05 },
            outlier_rate: if hard { 0.02 } else { 0.005 },
            face_outlier_rate: if hard { 0.02 } else { 0.0 },
            ..Sensor::default()
        },
        rows: (0, 0),
        cols: (1, 2),
        command: Direction::Right,
        wait_after_circle: 1.3,
        user: if hard {
            UserModel::hard()
        } else {
            UserModel::default()
        },
    };
    synthesize(&sc).0
}

fn check(a: &Arena) -> RecordCheck {
    RecordCheck {
        roster: Some(a.robots.iter().map(|r| r.id.clone()).collect()),
        t_window: Some((-3600.0, 3600.0)),
    }
}

#[test]
fn typed_reader_equals_tree_reader() {
    let a = arena(21, Layout::twenty(), true, 5.0);
    // Bad frames of every kind, which the fast reader must hand over to the
    // general rules with the same messages: NaN, too many elements, a string
    // time, an extra key holding JSON, a frame that is not an object, time
    // going back. Marked in the tree, spelled out in the text (whatever the
    // key order of the JSON writer).
    let mut doc = arena_to_json(&a, None);
    let frames = doc["robots"][0]["frames"].as_array_mut().unwrap();
    frames[3]["face"] = "MARK_NAN".into();
    frames[4]["hand"] = serde_json::json!([1, 2, 3]);
    frames[5]["t"] = "soon".into();
    frames[6]["extra"] = serde_json::json!([1, {"x": 2}]);
    frames[7] = 7.into();
    frames[9]["t"] = frames[2]["t"].clone();
    let text = doc.to_string().replace("\"MARK_NAN\"", "[NaN, 1, 30]");
    let fast = parse_arena(&text).expect("fast");
    let tree = parse_arena_general(&text).expect("tree");
    assert_eq!(fast, tree);
    let skipped: usize = fast.robots.iter().map(|r| r.skipped.len()).sum();
    assert_eq!(
        skipped, 5,
        "the edits made bad frames (the extra key is fine)"
    );
    // And a clean arena comes back frame for frame.
    let clean = arena_to_json(&a, None).to_string();
    assert_eq!(
        parse_arena(&clean).unwrap(),
        parse_arena_general(&clean).unwrap()
    );
}

/// The byte scanner reads synthesized arenas itself (compact and pretty,
/// with the truth) and gives the serde readers' arena frame for frame.
#[test]
fn byte_scanner_reads_plain_arenas_as_serde_does() {
    for (seed, layout, hard, noise) in [
        (41, Layout::thesis(), false, 3.0),
        (42, Layout::twenty(), true, 8.0),
    ] {
        let a = arena(seed, layout, hard, noise);
        let doc = arena_to_json(
            &a,
            Some(
                serde_json::json!({"truth": {"x": [1e-7, 12345678901234567890.5, -0.0, true, null, "s"]}}),
            ),
        );
        for text in [doc.to_string(), serde_json::to_string_pretty(&doc).unwrap()] {
            let scanned = parse_arena_scan(&text).expect("the scanner reads a plain arena");
            assert!(scanned == parse_arena_serde(&text), "seed {seed}");
            assert!(scanned == parse_arena_general(&text), "seed {seed}");
            let frames: usize = scanned.unwrap().robots.iter().map(|r| r.frames.len()).sum();
            assert_eq!(
                frames,
                a.robots.iter().map(|r| r.frames.len()).sum::<usize>()
            );
        }
    }
}

/// Whatever the scanner does with an unusual document (read it or leave it
/// to the serde paths), `parse_arena` gives what the serde paths give: the
/// same arena or the same rejection, bit for bit.
#[test]
fn byte_scanner_agrees_on_unusual_documents() {
    let head = r#"{"format":"gesturec-circle","version":1,"image":{"width":640,"height":480},"robots":[{"id":"r1","frames":["#;
    let tail = "]}]}";
    let frame = r#"{"t":0.5,"face":[320.25,100,40],"hand":[300,200.5]}"#;
    let frames = [
        r#"{"t":1e-1,"face":null,"hand":null}"#,
        r#"{"t":1.5E+1,"face":null,"hand":null}"#,
        r#"{"t":1234567890123456789.123,"face":null,"hand":null}"#,
        r#"{"t":0.1234567890123456,"face":[1.00000000000000001,2,3],"hand":null}"#,
        r#"{"t":-0,"face":null,"hand":null}"#,
        r#"{"t":-0.0,"face":null,"hand":[-0,0]}"#,
        r#"{"t":01,"face":null,"hand":null}"#,
        r#"{"t":1.,"face":null,"hand":null}"#,
        r#"{"t":.5,"face":null,"hand":null}"#,
        r#"{"t":-,"face":null,"hand":null}"#,
        r#"{"t":1e400,"face":null,"hand":null}"#,
        r#"{"t":2,"t":3,"face":null,"hand":null}"#,
        r#"{"t":2,"face":null,"hand":null,"x":1}"#,
        r#"{"t":2,"face":null,"hand":null}"#,
        r#"{"t":2,"face":[1,2],"hand":[1]}"#,
        r#"{"t":2,"face":[1,2,3,4],"hand":[]}"#,
        r#"{"t":2,"face":[1,2,-3],"hand":null}"#,
        r#"{"t":2,"face":[1,null,3],"hand":null}"#,
        r#"{"t":2,"face":null}"#,
        r#"{}"#,
        r#"7"#,
        r#"{"t":"2","face":null,"hand":null}"#,
        r#"{"t":2 ,"face" : null , "hand":[ 1 , 2 ] }"#,
        r#"{"t":2,"face":null,"hand":[1,2]"#,
        r#"{"t":0.25,"face":null,"hand":null}"#,
        r#"{"t":true,"face":null,"hand":null}"#,
        r#"{"t":2,"face":null,"hand":[1,2],}"#,
    ];
    let mut docs: Vec<String> = frames
        .iter()
        .map(|f| format!("{head}{frame},{f}{tail}"))
        .collect();
    let ok = format!("{head}{frame}{tail}");
    docs.push(ok.clone());
    docs.push(format!("{ok} x"));
    docs.push(format!("{ok}\n\t "));
    docs.push(ok.replace(r#""r1""#, r#""r\u0031""#));
    docs.push(ok.replace(r#""r1""#, "17"));
    docs.push(ok.replace(r#""version":1"#, r#""version":1.0"#));
    docs.push(ok.replace(r#""version":1"#, r#""version":1,"version":1"#));
    docs.push(ok.replace(r#""version":1,"#, ""));
    docs.push(ok.replace(
        r#""image":{"width":640,"height":480}"#,
        r#""image":{"width":640}"#,
    ));
    docs.push(ok.replace(
        r#""robots":["#,
        r#""truth":{"a":[1,{"b":"c"}],"a":2},"robots":["#,
    ));
    docs.push(ok.replace(r#""robots":["#, r#""truth":{"a":[1,},"robots":["#));
    docs.push(ok.replace(r#""robots":["#, r#""truth":"x","robots":["#));
    docs.push(ok.replace(r#""robots":["#, r#""truth":1,"truth":2,"robots":["#));
    docs.push(ok.replace(r#""robots":["#, r#""other":1,"robots":["#));
    docs.push(ok.replace(r#""id":"r1","#, r#""id":"r1","x":1,"#));
    docs.push(ok.replace(r#""id":"r1","#, ""));
    docs.push(format!("{}{}", &ok[..ok.len() - 1], r#","robots":[]}"#));
    docs.push(format!(
        r#"{{"a":{}1{}}}"#,
        "[".repeat(200),
        "]".repeat(200)
    ));
    docs.push(ok.replace(
        r#""robots":["#,
        &format!(
            r#""truth":{}1{},"robots":["#,
            "[".repeat(100),
            "]".repeat(100)
        ),
    ));
    docs.push(r#"{"format":"gesturec-circle","version":1,"image":{"width":640,"height":480},"robots":[]}"#.into());
    docs.push(r#"{"format":"gesturec-circle","version":1,"image":{"width":640,"height":480},"robots":[{"id":"a","frames":[]},{"id":"a","frames":[]}]}"#.into());
    docs.push(ok.replace("0.5,", "NaN,"));
    docs.push(ok.replace("[320.25", "[Infinity"));
    for (k, d) in docs.iter().enumerate() {
        assert_eq!(parse_arena(d), parse_arena_serde(d), "document {k}: {d}");
    }
    // The plain ones are read by the scanner itself.
    assert!(parse_arena_scan(&ok).is_some());
    assert!(
        parse_arena_scan(&docs[0]).is_some(),
        "an exponent: handed to serde_json"
    );
}

#[test]
fn cached_single_writer_run_equals_plain_runs() {
    let cfg = Config::default();
    for (seed, layout, hard, noise) in [
        (31, Layout::thesis(), false, 3.0),
        (32, Layout::twenty(), true, 8.0),
        (33, Layout::hundred(), true, 5.0),
    ] {
        let a = arena(seed, layout, hard, noise);
        let plain = run_arena(&a, &cfg, &mut MemoryStore::new()).unwrap();
        let mut sole = FailSoft::new(CachedStore::sole_writer(MemoryStore::new(), check(&a)));
        let cached = run_robots(&a.robots, &cfg, &mut sole).unwrap();
        let mut reread = FailSoft::new(CachedStore::new(MemoryStore::new(), 0, check(&a)));
        let rereading = run_robots(&a.robots, &cfg, &mut reread).unwrap();
        let p = serde_json::to_string(&plain.report()).unwrap();
        assert_eq!(
            p,
            serde_json::to_string(&cached.report()).unwrap(),
            "seed {seed}"
        );
        assert_eq!(
            p,
            serde_json::to_string(&rereading.report()).unwrap(),
            "seed {seed}"
        );
        assert!(sole.inner.refused.is_empty() && sole.error.is_none());
    }
}

/// `circle-synth --layout 100 --rows 2-3 --cols 5-9 --noise 5 --hard --seed 11`
/// then `gesturec-circle circle` (file read in one allocation, typed reader,
/// sole-writer cache): every robot decides what the plain path decides (the
/// JSON-tree reader and a bare memory store, in process). Before the fast
/// paths (commit deb9977) this arena gave r25-r29, r45-r48 / left, every
/// robot deciding at 8.5505, 302 gestures, and so did the fast paths
/// (commit 2e2aa5a); the selection changes after that decide it differently.
#[test]
fn hundred_robot_arena_cli_decides_as_plain_path() {
    let bin = env!("CARGO_BIN_EXE_gesturec-circle");
    let dir = std::env::temp_dir().join(format!("gesturec-fast-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let arena = dir.join("a100.json");
    let out = dir.join("a100.out.json");
    let synth = Command::new(bin)
        .args([
            "circle-synth",
            "--layout",
            "100",
            "--rows",
            "2-3",
            "--cols",
            "5-9",
        ])
        .args(["--noise", "5", "--hard", "--seed", "11", "-o"])
        .arg(&arena)
        .status()
        .unwrap();
    assert!(synth.success());
    let run = Command::new(bin)
        .arg("circle")
        .arg(&arena)
        .arg("-o")
        .arg(&out)
        .status()
        .unwrap();
    assert!(run.success());
    let text = std::fs::read_to_string(&arena).unwrap();
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let a = parse_arena_general(&text).unwrap();
    let plain = run_arena(&a, &Config::default(), &mut MemoryStore::new()).unwrap();
    // Through the same text and parser as the report read back.
    let want: serde_json::Value =
        serde_json::from_str(&serde_json::to_string(&plain.report()).unwrap()).unwrap();
    assert_eq!(rep["selected"], want["selected"]);
    assert_eq!(rep["command"], want["command"]);
    assert_eq!(rep["agreed"], true);
    let (got, want) = (
        rep["robots"].as_array().unwrap(),
        want["robots"].as_array().unwrap(),
    );
    assert_eq!(got.len(), 100);
    for (g, w) in got.iter().zip(want) {
        for key in [
            "id",
            "decision",
            "reading",
            "transitions",
            "gestures",
            "outliers",
            "rounds",
        ] {
            assert_eq!(g[key], w[key], "{} {key}", g["id"]);
        }
    }
}
