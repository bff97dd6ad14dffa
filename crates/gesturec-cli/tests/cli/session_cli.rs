//! The `tokens` and `classify` commands on synthesized sessions, and their exit codes.

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gesturec"))
}

fn synth_session(dir: &std::path::Path) -> std::path::PathBuf {
    let script = dir.join("s.gest");
    std::fs::write(
        &script,
        "loop\n  point (0.4, 0.1) point (0.3, -0.1)\nend\nthree yes\n",
    )
    .unwrap();
    let out = dir.join("s.jsonl");
    let st = bin()
        .args(["synth"])
        .arg(&script)
        .args(["--seed", "4", "-o"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    out
}

#[test]
fn tokens_prints_gest_with_times_and_a_summary() {
    let dir = std::env::temp_dir().join(format!("gesturec-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let s = synth_session(&dir);
    let out = bin().arg("tokens").arg(&s).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let words: Vec<&str> = text
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    // The output is re-parseable `.gest` (the token figures are in docs/session.md).
    assert!(gesturec::language::lexer::lex(&text).is_ok(), "{text}");
    for w in ["loop", "point", "end", "three"] {
        assert!(words.contains(&w), "{w} missing in {text}");
    }
    assert!(text.contains("# t "), "{text}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("frames read"));
    // classify: one JSON line per frame and hand.
    let out = bin().arg("classify").arg(&s).output().unwrap();
    assert!(out.status.success());
    let first = String::from_utf8_lossy(&out.stdout)
        .lines()
        .next()
        .map(str::to_string)
        .unwrap_or_default();
    let v: serde_json::Value = serde_json::from_str(&first).unwrap();
    assert!(
        v["p"]["palm"].is_number() && v["hand"] == 0 && v["label"].is_string(),
        "{first}"
    );
    // A script is not a session: exit 1.
    let st = bin()
        .arg("tokens")
        .arg(dir.join("s.gest"))
        .status()
        .unwrap();
    assert_eq!(st.code(), Some(1));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn classify_runs_on_image_frames_without_calibration() {
    let dir = std::env::temp_dir().join(format!("gesturec-cli-img-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Image-normalised MediaPipe JS output: an open hand, twice.
    let pts: Vec<String> = (0..21)
        .map(|i| {
            format!(
                r#"{{"x":{},"y":{},"z":0}}"#,
                0.5 + 0.01 * (i % 5) as f64,
                0.7 - 0.012 * i as f64
            )
        })
        .collect();
    let line = |ms: u32| {
        format!(
            r#"{{"timestampMs":{ms},"landmarks":[[{}]],"handedness":[[{{"score":0.9,"index":0,"categoryName":"Left","displayName":"Left"}}]]}}"#,
            pts.join(",")
        )
    };
    let p = dir.join("mp.jsonl");
    std::fs::write(&p, format!("{}\n{}\n", line(0), line(33))).unwrap();
    let out = bin()
        .arg("classify")
        .arg(&p)
        .arg("--image-size")
        .arg("1280x720")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 2);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The landmark issue's "done when": the session synthesized from task 4 gives the
/// script's program (`check-session` exit 0); checked against another script it does
/// not (exit 1, naming the first differing token and its time).
#[test]
fn check_session_confirms_the_scripted_program() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let dir = std::env::temp_dir().join(format!("gesturec-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let s = dir.join("task4.jsonl");
    let st = bin()
        .current_dir(root)
        .args([
            "synth",
            "examples/tasks/task4.gest",
            "--scene",
            "examples/scenes/study.json",
            "-o",
        ])
        .arg(&s)
        .status()
        .unwrap();
    assert!(st.success());
    let out = bin()
        .current_dir(root)
        .arg("check-session")
        .arg(&s)
        .args([
            "examples/tasks/task4.gest",
            "--scene",
            "examples/scenes/study.json",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("SAME PROGRAM: 8 tokens"), "{text}");
    assert!(
        text.contains("point @cube_small") && text.contains("object ray miss"),
        "{text}"
    );
    let out = bin()
        .current_dir(root)
        .arg("check-session")
        .arg(&s)
        .args([
            "examples/tasks/task3.gest",
            "--scene",
            "examples/scenes/study.json",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(
        text.contains(
            "DIFFERENT: token 2: the script has `point`, the session gives `branch` at t "
        ),
        "{text}"
    );
    // A missing script file is an I/O error: exit 2.
    let out = bin()
        .current_dir(root)
        .arg("check-session")
        .arg(&s)
        .arg(dir.join("nope.gest"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn eval_tokens_reports_the_share_with_its_sampling_interval() {
    let out = bin()
        .args([
            "eval-tokens",
            "--sessions",
            "4",
            "--seed",
            "3",
            "--idle-minutes",
            "0",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    let line = text
        .lines()
        .find(|l| l.starts_with("token accuracy"))
        .unwrap_or_else(|| panic!("no token accuracy line: {text}"));
    // "k/4 = P% (95 %: LO..HI%)": the interval holds the share and is wide for 4 sessions.
    let num = |s: &str| s.trim_end_matches('%').parse::<f64>().unwrap();
    let (_, rest) = line.split_once(" = ").unwrap();
    let (share, interval) = rest.split_once(" (95 %: ").unwrap();
    let (lo, hi) = interval.trim_end_matches(')').split_once("..").unwrap();
    let (share, lo, hi) = (num(share), num(lo), num(hi));
    assert!(lo <= share && share <= hi && hi - lo > 30.0, "{line}");
}
