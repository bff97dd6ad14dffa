//! The bad-input corpus, library level (issue 13): every file under
//! `tests/data/bad/lib/` is read by the reader its name says (`.gest`,
//! `.scene.json`, `.ir.json`, `.cal.json`, `.session.jsonl`, `.mp.jsonl`), and
//! cases too large to keep as files are generated here. Each gives its exit code
//! (0 accepted, 1 rejected, 2 I/O) and the first line of its first diagnostic,
//! compared with `tests/data/bad/lib/golden/NAME.txt` (bless: `UPDATE_GOLDEN=1`).

use crate::golden::compare;
use gesturec::diagnostics::{render_all, Diagnostics, Error, Source};
use gesturec::hands::session::{Calibration, SessionOptions, SessionReader};
use std::path::Path;
use std::time::{Duration, Instant};

fn dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad/lib")
}

/// "exit N" and the first line of the rendered diagnostics.
fn outcome(code: u8, rendered: &str) -> String {
    let first = rendered
        .lines()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("(no diagnostic)");
    format!("exit {code}\n{first}\n")
}

fn rejected(ds: &Diagnostics, name: &str, text: &str) -> String {
    let located = ds.0.first().and_then(|d| d.span()).is_some();
    let source = if located {
        Source::Script { name, text }
    } else {
        Source::Session { name }
    };
    outcome(1, &render_all(ds, source))
}

fn from_error(e: &Error, name: &str) -> String {
    outcome(
        e.exit_code(),
        &render_all(&Diagnostics(e.diagnostics()), Source::Session { name }),
    )
}

fn session(bytes: &[u8], name: &str, opts: &SessionOptions) -> String {
    let mut r = match SessionReader::open(bytes, name, opts) {
        Ok(r) => r,
        Err(e) => return from_error(&e, name),
    };
    while let Some(f) = r.next_frame() {
        assert!(
            f.t.is_finite(),
            "{name}: a non-finite frame time was accepted"
        );
    }
    match r.finish() {
        Ok((_, ds)) => outcome(0, &render_all(&ds, Source::Session { name })),
        Err(e) => from_error(&e, name),
    }
}

/// Runs one corpus file through its reader.
fn run_file(path: &Path) -> String {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let bytes = std::fs::read(path).unwrap();
    if name.ends_with(".jsonl") {
        return session(&bytes, &name, &SessionOptions::default());
    }
    let text = match gesturec::io::utf8(bytes, &name) {
        Ok(t) => t,
        Err(e) => return from_error(&e, &name),
    };
    if name.ends_with(".gest") {
        match gesturec::parse_script(&text) {
            Ok(_) => outcome(0, ""),
            Err(ds) => rejected(&ds, &name, &text),
        }
    } else if name.ends_with(".scene.json") {
        match gesturec::world::scene::Scene::from_json(&text) {
            Ok(_) => outcome(0, ""),
            Err(ds) => rejected(&ds, &name, &text),
        }
    } else if name.ends_with(".ir.json") {
        match gesturec::ir::Program::from_json(&text) {
            Ok(p) => {
                let scene = gesturec::world::scene::Scene::empty_table();
                match gesturec::simulate::run(&p, &scene, &Default::default()) {
                    Ok(_) => outcome(0, ""),
                    Err(ds) => rejected(&ds, &name, &text),
                }
            }
            Err(ds) => rejected(&ds, &name, &text),
        }
    } else if name.ends_with(".cal.json") {
        match Calibration::from_json(&text) {
            Ok(_) => outcome(0, ""),
            Err(d) => rejected(&Diagnostics::one(d), &name, &text),
        }
    } else {
        panic!("{name}: no reader for this corpus file (see the module documentation)");
    }
}

fn check(name: &str, actual: &str, failures: &mut Vec<String>) {
    let golden = dir().join("golden").join(format!("{name}.txt"));
    if let Some(d) = compare(&golden, actual) {
        failures.push(d);
    }
}

#[test]
fn every_corpus_file_gives_its_golden_outcome() {
    let mut files: Vec<_> = std::fs::read_dir(dir())
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    assert!(
        files.len() >= 20,
        "the corpus has only {} files",
        files.len()
    );
    let mut failures = Vec::new();
    for f in &files {
        let t = Instant::now();
        let out = run_file(f);
        assert!(
            t.elapsed() < Duration::from_secs(5),
            "{}: took {:?}",
            f.display(),
            t.elapsed()
        );
        assert!(
            !out.starts_with("exit 0\n(no"),
            "{}: a bad input was accepted without a word",
            f.display()
        );
        check(
            &f.file_name().unwrap().to_string_lossy(),
            &out,
            &mut failures,
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The generated cases: each returns its outcome; all must be quick.
fn generated() -> Vec<(&'static str, String)> {
    let mut out = Vec::new();
    // A script line past column 65,535 (the excerpt renderer used to panic).
    let long = format!("point @a {} bogus\n", "(0.1, 0.2) ".repeat(7000));
    let ds = gesturec::parse_script(&long).unwrap_err();
    let r = render_all(
        &ds,
        Source::Script {
            name: "long.gest",
            text: &long,
        },
    );
    assert!(
        r.len() < 10_000,
        "the long line was quoted: {} bytes",
        r.len()
    );
    out.push(("gen_long_gest_line", rejected(&ds, "long.gest", &long)));

    // A minified one-line scene with a duplicate id far along its only line.
    let objs: Vec<String> = (0..2000)
        .map(|i| {
            format!(
                r#"{{"id":"o{}","center":[0.4,0.1,0.02],"size":[0.04,0.04,0.04]}}"#,
                if i == 1999 { 0 } else { i }
            )
        })
        .collect();
    let scene = format!(
        r#"{{"format":"gesturec-scene","version":1,"robot":{{"base":[0,0,0],"reach":0.85}},"objects":[{}]}}"#,
        objs.join(",")
    );
    let ds = gesturec::world::scene::Scene::from_json(&scene).unwrap_err();
    out.push((
        "gen_minified_scene_dup_id",
        rejected(&ds, "min.json", &scene),
    ));

    // 80,000 lexer errors (one per line) and 10,000 on one line: capped, linear.
    for (name, text) in [
        ("gen_lexer_80000_lines", "bogus\n".repeat(80_000)),
        ("gen_lexer_10000_one_line", "bogus ".repeat(10_000)),
    ] {
        let ds = gesturec::parse_script(&text).unwrap_err();
        assert!(ds.0.len() <= 12, "{name}: {} diagnostics kept", ds.0.len());
        let r = render_all(
            &ds,
            Source::Script {
                name: "many.gest",
                text: &text,
            },
        );
        assert!(r.len() < 20_000, "{name}: {} bytes of diagnostics", r.len());
        assert!(r.contains("W0900"), "{name}: the rest are not counted");
        out.push((name, rejected(&ds, "many.gest", &text)));
    }

    // A session whose first line never ends (`tokens /dev/zero`).
    let opts = SessionOptions::default();
    match SessionReader::open(std::io::BufReader::new(std::io::repeat(0)), "zero", &opts) {
        Err(e) => out.push(("gen_session_endless_first_line", from_error(&e, "zero"))),
        Ok(_) => panic!("an endless line was read as a session"),
    }
    // ... and an endless line after a valid header: reading stops at the skip cap.
    let header = std::io::Cursor::new(
        b"{\"format\":\"gesturec-session\",\"version\":1,\"frame\":\"workspace\"}\n".to_vec(),
    );
    let endless = std::io::BufReader::new(header.chain(std::io::repeat(b'x')));
    let mut r = SessionReader::open(endless, "endless", &opts).unwrap();
    while r.next_frame().is_some() {}
    out.push((
        "gen_session_endless_line",
        match r.finish() {
            Err(e) => from_error(&e, "endless"),
            Ok(_) => panic!("an endless line was not stopped"),
        },
    ));
    out
}

use std::io::Read as _;

#[test]
fn generated_cases_are_quick_and_give_their_golden_outcome() {
    let t = Instant::now();
    let cases = generated();
    assert!(
        t.elapsed() < Duration::from_secs(20),
        "the generated cases took {:?}",
        t.elapsed()
    );
    let mut failures = Vec::new();
    for (name, out) in &cases {
        check(name, out, &mut failures);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

fn study_scene() -> gesturec::world::scene::Scene {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes/study.json"),
    )
    .unwrap();
    gesturec::world::scene::Scene::from_json(&text).unwrap()
}

/// The deepest script the parser allows compiles to IR that reads back and runs.
#[test]
fn ir_of_128_nested_loops_reads_back() {
    let depth = gesturec::language::parser::MAX_DEPTH;
    let script = format!(
        "{}point @cube_small point (0.3, 0.15) point (0.3, 0.15) point (0.4, 0.1){}",
        "loop ".repeat(depth),
        " end two yes".repeat(depth)
    );
    let program = gesturec::parse_script(&script).expect("128 nested loops parse");
    let scene = study_scene();
    let (ir, _) = gesturec::compile(&program, &scene).expect("and compile");
    let text = ir.to_json();
    let back = gesturec::ir::Program::from_json(&text).expect("the compiler's own IR reads back");
    assert_eq!(back, ir);
}

/// Hand-edited IR: an empty repeat body counted 10^12 times, or nested huge
/// counts, ends with E0507 quickly.
#[test]
fn empty_and_nested_huge_repeats_end() {
    let scene = study_scene();
    let script =
        "loop point @cube_small point (0.3, 0.15) point (0.3, 0.15) point (0.4, 0.1) end two yes";
    let (ir, _) = gesturec::compile(&gesturec::parse_script(script).unwrap(), &scene).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&ir.to_json()).unwrap();
    let rep = &mut v["program"][0];
    assert_eq!(rep["op"], "repeat");
    rep["count"] = serde_json::json!(1_000_000_000_000u64);
    rep["body"] = serde_json::json!([]);
    let empty = gesturec::ir::Program::from_json(&v.to_string()).unwrap();
    let mut inner = v["program"][0].clone();
    inner["count"] = serde_json::json!(1_000_000u64);
    v["program"][0]["count"] = serde_json::json!(1_000_000u64);
    v["program"][0]["body"] = serde_json::json!([inner]);
    let nested = gesturec::ir::Program::from_json(&v.to_string()).unwrap();
    for p in [empty, nested] {
        let t = Instant::now();
        let e = gesturec::simulate::run(&p, &scene, &Default::default()).unwrap_err();
        assert_eq!(e.0[0].code, "E0507");
        assert!(
            t.elapsed() < Duration::from_secs(10),
            "took {:?}",
            t.elapsed()
        );
    }
}
