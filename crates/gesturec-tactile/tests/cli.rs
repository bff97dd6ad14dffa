//! The commands as processes (through the crate's stand-alone runner, which
//! exposes exactly the subcommands `gesturec` flattens): exit codes, bad
//! lines on stderr, events on stdout or `-o`, `--trace`, `--without`, and
//! `tactile-synth` → `tactile` round trips.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gesturec-tactile"))
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gesturec-tactile-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn events(out: &Output) -> Vec<serde_json::Value> {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON: {l}: {e}")))
        .collect()
}

/// Two outward pulls toward the top-right on the triangle's hypotenuse.
fn tri_pulls() -> String {
    let mut s = String::new();
    for i in 0..=900 {
        let t = i as f64 / 100.0;
        let mut f = 0.1;
        for tc in [3.9, 5.4] {
            let u = (t - (tc - 0.2)) / 0.4;
            if (0.0..=1.0).contains(&u) {
                f += 12.0 * (std::f64::consts::PI * u).sin();
            }
        }
        s.push_str(&format!("{{\"t\":{t:.2},\"f\":[{f:.3},0.5,{f:.3}]}}\n"));
    }
    s
}

const TRI: [&str; 7] = [
    "tactile", "--shape", "triangle", "--width", "0.30", "--height", "0.20",
];

#[test]
fn tactile_writes_events_and_final() {
    let p = tmp("pulls.jsonl");
    std::fs::write(&p, tri_pulls()).unwrap();
    let out = bin().args(TRI).arg(&p).output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ev = events(&out);
    let kinds: Vec<&str> = ev.iter().map(|e| e["event"].as_str().unwrap()).collect();
    assert_eq!(kinds, ["nudge", "nudge", "shape", "final"]);
    assert_eq!(ev[2]["from"], "triangle");
    assert_eq!(ev[2]["to"], "rectangle");
    assert!(ev[2]["confidence"].as_f64().unwrap() >= 0.6);
    let n = &ev[0];
    assert!(n["t0"].as_f64().unwrap() < n["t1"].as_f64().unwrap());
    assert_eq!(n["at"].as_array().unwrap().len(), 2);
    assert_eq!(n["force"].as_array().unwrap().len(), 2);
    for k in [
        "magnitude",
        "perp_vert",
        "perp_vel",
        "points_out",
        "quadrant",
        "corner",
    ] {
        assert!(n["features"][k].is_number(), "feature {k}");
    }
    let fin = &ev[3];
    assert_eq!(fin["shape"], "rectangle");
    assert_eq!(fin["width"], 0.3);
    assert_eq!(fin["height"], 0.2);
    assert_eq!(fin["thickness"], 0.06);
    assert_eq!(fin["bad_samples"], 0);
}

#[test]
fn bad_lines_are_reported_and_counted() {
    let mut text = tri_pulls();
    text.push_str("{\"t\":1.0,\"f\":[0,0,0]}\n"); // time backwards
    text.push_str("{\"t\":9.5,\"f\":[NaN,0,0]}\n");
    text.push_str("garbage\n");
    text.push_str("{\"t\":9.6,\"f\":[1,2]}\n"); // accepted: in-plane pair
    let p = tmp("bad.jsonl");
    std::fs::write(&p, text).unwrap();
    let out = bin().args(TRI).arg(&p).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let err = String::from_utf8_lossy(&out.stderr);
    for (line, code) in [(902, "T0203"), (903, "T0202"), (904, "T0103")] {
        let l = err
            .lines()
            .find(|l| l.contains(&format!("bad.jsonl:{line}:")))
            .unwrap_or_else(|| panic!("line {line} in {err}"));
        assert!(
            l.contains(&format!("error[{code}]")) && l.ends_with("line skipped"),
            "{l}"
        );
    }
    assert!(err.contains("backwards"));
    let ev = events(&out);
    assert_eq!(ev.last().unwrap()["bad_samples"], 3);
    assert_eq!(ev.last().unwrap()["shape"], "rectangle");
}

#[test]
fn exit_codes() {
    let junk = tmp("junk.jsonl");
    std::fs::write(&junk, "not json\n{\"x\":1}\n").unwrap();
    let out = bin().args(TRI).arg(&junk).output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "wholly malformed input is rejected"
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("no usable force sample"));

    let missing = tmp("does-not-exist.jsonl");
    assert_eq!(
        bin()
            .args(TRI)
            .arg(&missing)
            .output()
            .unwrap()
            .status
            .code(),
        Some(2)
    );
    let ok = tmp("ok.jsonl");
    std::fs::write(&ok, "{\"t\":0,\"f\":[0,0,0]}\n").unwrap();
    let out = bin()
        .args([
            "tactile", "--shape", "hexagon", "--width", "0.3", "--height", "0.2",
        ])
        .arg(&ok)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = bin()
        .args([
            "tactile", "--shape", "cross", "--width", "-0.3", "--height", "0.2",
        ])
        .arg(&ok)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let cfg = tmp("bad-config.json");
    std::fs::write(&cfg, "{\"agents\":[{\"kind\":\"interpretation\"}]}").unwrap();
    let out = bin()
        .args(TRI)
        .arg(&ok)
        .arg("--config")
        .arg(&cfg)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "a bad configuration is rejected input"
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with(&format!("{}:1:", cfg.display())) && err.contains("error[T0103]"),
        "{err}"
    );
    let out = bin()
        .args(TRI)
        .arg(&ok)
        .args(["--without", "nosuchagent"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    // an empty stream is fine: just the final event
    let empty = tmp("empty.jsonl");
    std::fs::write(&empty, "").unwrap();
    let out = bin().args(TRI).arg(&empty).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(events(&out).len(), 1);
}

#[test]
fn stdin_trace_output_file_without_and_center() {
    let out_path = tmp("events.jsonl");
    let mut child = bin()
        .args([
            "tactile",
            "--shape",
            "triangle",
            "--width",
            "0.30",
            "--height",
            "0.20",
            "--center",
            "-0.1,0.05",
        ])
        .args([
            "--trace",
            "--trace-every",
            "1.0",
            "--without",
            "confusion",
            "-o",
        ])
        .arg(&out_path)
        .arg("-")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    // same pulls, shifted with the centre (forces do not depend on it)
    child
        .stdin
        .take()
        .unwrap()
        .write_all(tri_pulls().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(out.stdout.is_empty());
    let text = std::fs::read_to_string(&out_path).unwrap();
    let ev: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let traces: Vec<&serde_json::Value> = ev.iter().filter(|e| e["event"] == "trace").collect();
    assert!(traces.len() >= 9, "{} traces", traces.len());
    let conf = traces[0]["confidence"].as_object().unwrap();
    for a in [
        "rectangle",
        "triangle",
        "cross",
        "pickplace",
        "null",
        "width",
        "height",
        "thickness",
    ] {
        assert!(conf.contains_key(a), "{a} in trace");
    }
    assert!(
        traces.iter().all(|t| t.get("confusion").is_none()),
        "confusion was removed"
    );
    assert_eq!(ev.last().unwrap()["shape"], "rectangle");
    let n = ev.iter().find(|e| e["event"] == "nudge").unwrap();
    assert!(
        n["at"][0].as_f64().unwrap() < 0.0,
        "positions include the centre offset"
    );
}

#[test]
fn synth_then_tactile() {
    let p = tmp("synth.jsonl");
    let out = bin()
        .args([
            "tactile-synth",
            "--shape",
            "rectangle",
            "--width",
            "0.3",
            "--height",
            "0.2",
        ])
        .args([
            "--to-width",
            "0.4",
            "--seed",
            "7",
            "--rate",
            "200",
            "--duration",
            "40",
            "-o",
        ])
        .arg(&p)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = bin()
        .args([
            "tactile",
            "--shape",
            "rectangle",
            "--width",
            "0.3",
            "--height",
            "0.2",
        ])
        .arg(&p)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let ev = events(&out);
    let fin = ev.last().unwrap();
    assert_eq!(fin["shape"], "rectangle");
    assert!((fin["width"].as_f64().unwrap() - 0.4).abs() < 1e-6, "{fin}");
    assert!(ev
        .iter()
        .filter(|e| e["event"] == "param")
        .all(|e| e["name"] == "width"));
}

#[test]
fn eval_smoke() {
    let out = bin()
        .args([
            "tactile-eval",
            "--trials",
            "6",
            "--steady-runs",
            "1",
            "--steady-seconds",
            "20",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["trials"], 6);
    assert_eq!(r["steady"]["false_changes"], 0);
    // loose bound: a handful of trials, most end right
    assert!(r["correct"].as_u64().unwrap() >= 4, "{r}");
}

#[test]
fn events_before_a_fatal_line_are_kept_and_a_failed_output_is_not_written() {
    // a nudge, then a line over the cap: the nudge's event is already out
    let mut text = tri_pulls();
    text.push_str(&format!(
        "{{\"t\":9.5,\"f\":[0,0,0],\"pad\":\"{}\"}}\n",
        "x".repeat(500)
    ));
    let p = tmp("fatal.jsonl");
    std::fs::write(&p, &text).unwrap();
    let out = bin()
        .args(TRI)
        .arg(&p)
        .args(["--max-line-bytes", "200"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let kinds: Vec<String> = events(&out)
        .iter()
        .map(|e| e["event"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(
        kinds,
        ["nudge", "nudge", "shape"],
        "events produced before the bad line survive"
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains(":902: error[T0204]"));
    // with -o, the old file stays as it was and no temporary file is left
    let o = tmp("kept.jsonl");
    std::fs::write(&o, "previous results\n").unwrap();
    let out = bin()
        .args(TRI)
        .arg(&p)
        .args(["--max-line-bytes", "200", "-o"])
        .arg(&o)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(std::fs::read_to_string(&o).unwrap(), "previous results\n");
    let dir = o.parent().unwrap();
    assert!(std::fs::read_dir(dir).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .contains(".tmp-")));
    // the same run without the cap problem replaces it whole
    let out = bin()
        .args(TRI)
        .arg(&p)
        .args(["-o"])
        .arg(&o)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(std::fs::read_to_string(&o)
        .unwrap()
        .contains("\"event\":\"final\""));
}

#[test]
fn an_output_that_is_an_input_is_refused_before_writing() {
    let p = tmp("self.jsonl");
    std::fs::write(&p, tri_pulls()).unwrap();
    let before = std::fs::read(&p).unwrap();
    // through standard input redirected from the output file
    let out = bin()
        .args(TRI)
        .arg("-")
        .arg("-o")
        .arg(&p)
        .stdin(std::fs::File::open(&p).unwrap())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("error[T0004]"));
    assert_eq!(std::fs::read(&p).unwrap(), before);
}
