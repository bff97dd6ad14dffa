//! The lab's Python tools: `tools/browser_landmarks.py` (a video through the page's own
//! MediaPipe Hands in headless Chromium, written as MediaPipe result lines that gesturec
//! reads), `tools/compare_landmarks.py` (two trackers' landmarks compared) and
//! `tools/landmark_csv.py` (landmark CSVs to labelled hands for `eval-real`); the page's
//! MediaPipe on a drawn hand (`tools/drawn_hand.py`).

use crate::support::{gesturec, gesturec_bin, repo};
use std::process::Command;

/// The Python with OpenCV (installed with mediapipe): `GESTUREC_PYTHON` or `python3`, and
/// Chromium; `None` (after a loud skip) when either is missing, except under CI=true.
fn python_and_chromium(test: &str) -> Option<String> {
    let py = std::env::var("GESTUREC_PYTHON").unwrap_or_else(|_| "python3".into());
    let cv2 = Command::new(&py)
        .args(["-c", "import cv2, numpy"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    let chromium = ["CHROMIUM", "CHROMEDRIVER"]
        .iter()
        .zip(["/usr/bin/chromium", "/usr/bin/chromedriver"])
        .all(|(var, default)| {
            std::path::Path::new(&std::env::var(var).unwrap_or_else(|_| default.into())).exists()
        });
    if cv2 && chromium {
        return Some(py);
    }
    let why = "needs OpenCV for Python (pip install -r tools/requirements.txt) and chromium + chromium-driver";
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!("{test}: {why} (CI=true)");
    }
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr(), "SKIPPED {test}: {why}");
    None
}

/// `PY tools/TOOL ARGS`, which must succeed; its stderr.
fn run_tool(py: &str, tool: &str, args: &[&str]) -> String {
    let out = Command::new(py)
        .arg(repo().join("tools").join(tool))
        .args(args)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{tool}: {stderr}");
    stderr
}

/// The MediaPipe result lines `browser_landmarks.py` wrote to `path`.
fn result_rows(path: &std::path::Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn browser_landmarks_writes_a_line_per_frame_that_gesturec_reads() {
    let test = "browser_landmarks_writes_a_line_per_frame_that_gesturec_reads";
    let Some(py) = python_and_chromium(test) else {
        return;
    };
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("browser-landmarks");
    std::fs::create_dir_all(&dir).unwrap();
    let video = dir.join("tiny.avi");
    // 5 frames at 10 fps of a moving grey square: no hand.
    run_tool(&py, "tiny_video.py", &[video.to_str().unwrap(), "5"]);
    let lines = dir.join("browser.jsonl");
    let (v, out) = (video.to_str().unwrap(), lines.to_str().unwrap());
    let stderr = run_tool(
        &py,
        "browser_landmarks.py",
        &[
            "--video",
            v,
            "--model-complexity",
            "0",
            "--max-frames",
            "3",
            "-o",
            out,
        ],
    );
    assert!(stderr.contains("--image-size 160x120"), "{stderr}");
    let rows = result_rows(&lines);
    let text = format!("{rows:?}");
    assert_eq!(rows.len(), 3, "{text}");
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r["timestamp_ms"], serde_json::json!(100 * k), "{r}");
        assert_eq!(
            r["hand_landmarks"],
            serde_json::json!([]),
            "a grey square is no hand"
        );
    }
    // gesturec reads them as three empty frames.
    let out = Command::new(gesturec_bin())
        .args(["tokens", lines.to_str().unwrap(), "--image-size", "160x120"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("3 frames read"), "{stderr}");
    // `-o` naming the video is refused, and the video is left as it was.
    let before = std::fs::read(&video).unwrap();
    let out = Command::new(&py)
        .arg(repo().join("tools/browser_landmarks.py"))
        .args([
            "--video",
            video.to_str().unwrap(),
            "-o",
            video.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(std::fs::read(&video).unwrap(), before);
}

/// The teaching page's own MediaPipe Hands (the vendored WebAssembly and lite model, in
/// headless Chromium) finds a drawn open hand (`tools/drawn_hand.py`) in every frame, and
/// gesturec calls each of those hands `palm`: the browser's camera path from pixels on.
#[test]
fn the_page_s_mediapipe_finds_a_drawn_palm_that_gesturec_calls_palm() {
    let test = "the_page_s_mediapipe_finds_a_drawn_palm_that_gesturec_calls_palm";
    let Some(py) = python_and_chromium(test) else {
        return;
    };
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("browser-drawn-palm");
    std::fs::create_dir_all(&dir).unwrap();
    let video = dir.join("palm.avi");
    run_tool(
        &py,
        "drawn_hand.py",
        &[video.to_str().unwrap(), "--frames", "3"],
    );
    let lines = dir.join("browser.jsonl");
    let (v, out) = (video.to_str().unwrap(), lines.to_str().unwrap());
    run_tool(
        &py,
        "browser_landmarks.py",
        &["--video", v, "--model-complexity", "0", "-o", out],
    );
    let rows = result_rows(&lines);
    let text = format!("{rows:?}");
    assert_eq!(rows.len(), 3, "{text}");
    for r in &rows {
        let hands = r["hand_landmarks"].as_array().unwrap();
        assert_eq!(hands.len(), 1, "one hand in every frame: {r}");
        assert_eq!(hands[0].as_array().map(Vec::len), Some(21), "{r}");
    }
    let classified = gesturec(&[
        "classify",
        lines.to_str().unwrap(),
        "--image-size",
        "480x480",
    ]);
    let labels: Vec<String> = classified
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["label"].to_string())
        .collect();
    assert_eq!(labels, ["\"palm\""; 3], "{text}");
}

/// A MediaPipe result line of one hand: landmark i at (0.3 + 0.01 i, 0.5 + 0.005 i), z as given.
fn result_line(t: u64, dx_px: f64, z: impl Fn(usize) -> f64) -> String {
    let hand: Vec<serde_json::Value> = (0..21)
        .map(|i| {
            serde_json::json!({
                "x": 0.3 + 0.01 * i as f64 + dx_px / 640.0,
                "y": 0.5 + 0.005 * i as f64,
                "z": z(i),
            })
        })
        .collect();
    serde_json::json!({ "timestamp_ms": t, "hand_landmarks": [hand], "handedness": [[{"category_name": "Right", "score": 0.9}]] })
        .to_string()
}

/// `GESTUREC_PYTHON` or `python3` (standard library only); `None` after a loud skip when
/// it is missing, except under CI=true.
fn python(test: &str) -> Option<String> {
    let py = std::env::var("GESTUREC_PYTHON").unwrap_or_else(|_| "python3".into());
    if Command::new(&py).arg("--version").output().is_ok() {
        return Some(py);
    }
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!("{test}: python3 is needed (CI=true)");
    }
    eprintln!("SKIPPED {test}: needs python3");
    None
}

#[test]
fn landmark_csv_reads_either_column_layout_into_hands_eval_real_scores() {
    let Some(py) = python("landmark_csv_reads_either_column_layout_into_hands_eval_real_scores")
    else {
        return;
    };
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("landmark-csv");
    std::fs::create_dir_all(&dir).unwrap();
    // A hand: the wrist's z exactly 0 (as MediaPipe gives it), the others not.
    let lm: Vec<[f64; 3]> = (0..21)
        .map(|i| {
            let f = i as f64;
            [
                0.40 + 0.01 * (i % 5) as f64,
                0.80 - 0.02 * f,
                if i == 0 { 0.0 } else { -0.003 * f },
            ]
        })
        .collect();
    let inter: Vec<String> = lm.iter().flatten().map(|v| v.to_string()).collect();
    let planar: Vec<String> = (0..3)
        .flat_map(|c| lm.iter().map(move |p| p[c].to_string()))
        .collect();
    let header: Vec<String> = (0..21)
        .flat_map(|i| ["x", "y", "z"].map(|c| format!("{c}{i}")))
        .collect();
    let text = [
        format!("{},label", header.join(",")),
        format!("{},0", inter.join(",")),
        format!("{},1", planar.join(",")),
        format!("{},1", inter[..60].join(",")),
        format!("{},0", inter.join(",").replacen("0.4", "abc", 1)),
    ]
    .join("\n");
    let csv = dir.join("hands.csv");
    let out = dir.join("hands.jsonl");
    std::fs::write(&csv, text + "\n").unwrap();
    let run = Command::new(&py)
        .arg(repo().join("tools/landmark_csv.py"))
        .args([csv.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .args(["--labels", "0=point,1=oov:call"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    assert!(err.contains("2 hands, 2 rows skipped"), "{err}");
    assert!(err.contains("1 rows: 60 numbers, not 63"), "{err}");
    assert!(err.contains("1 rows: a non-number"), "{err}");
    let hands: Vec<serde_json::Value> = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(hands.len(), 2);
    // Both layouts give the same landmarks, in landmark order.
    assert_eq!(hands[0]["landmarks"], hands[1]["landmarks"]);
    assert_eq!(hands[0]["landmarks"][20][1].as_f64(), Some(lm[20][1]));
    assert_eq!(
        (hands[0]["label"].as_str(), hands[1]["label"].as_str()),
        (Some("point"), Some("oov:call"))
    );
    // Names match `--labels` in another case; labels it does not name are listed.
    let named = dir.join("named.csv");
    let named_out = dir.join("named.jsonl");
    std::fs::write(
        &named,
        format!("{},Fist\n{},Other\n", inter.join(","), inter.join(",")),
    )
    .unwrap();
    let run = Command::new(&py)
        .arg(repo().join("tools/landmark_csv.py"))
        .args([named.to_str().unwrap(), "-o", named_out.to_str().unwrap()])
        .args(["--labels", "fist=fist"])
        .output()
        .unwrap();
    let named_err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{named_err}");
    assert!(
        named_err.contains("labels no --labels entry names, written as they are: Other (1)"),
        "{named_err}"
    );
    let labels: Vec<String> = std::fs::read_to_string(&named_out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["label"].to_string())
        .collect();
    assert_eq!(labels, ["\"fist\"", "\"Other\""]);
    // eval-real scores them with the size given on its command line.
    let real = gesturec(&[
        "eval-real",
        out.to_str().unwrap(),
        "--image-size",
        "640x480",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&real).unwrap();
    let file = &v["files"][0];
    assert_eq!(file["hands"].as_u64(), Some(2), "{v}");
    assert_eq!(file["sized_by_option"].as_u64(), Some(2), "{v}");
}

#[test]
fn compare_landmarks_measures_a_deeper_z_and_a_shift() {
    let Some(py) = python("compare_landmarks_measures_a_deeper_z_and_a_shift") else {
        return;
    };
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("compare-landmarks");
    std::fs::create_dir_all(&dir).unwrap();
    let (a, b) = (dir.join("a.jsonl"), dir.join("b.jsonl"));
    let z = |i: usize| -0.002 * i as f64;
    // A: the depth 1.5 times B's and every landmark 2 px to the right; a frame without a
    // hand in B is not compared.
    let mut la: Vec<String> = (0..4)
        .map(|t| result_line(t * 33, 2.0, |i| 1.5 * z(i)))
        .collect();
    let mut lb: Vec<String> = (0..4).map(|t| result_line(t * 33, 0.0, z)).collect();
    la.push(result_line(132, 0.0, z));
    lb.push(r#"{"timestamp_ms":132,"hand_landmarks":[],"handedness":[]}"#.into());
    std::fs::write(&a, la.join("\n") + "\n").unwrap();
    std::fs::write(&b, lb.join("\n") + "\n").unwrap();
    let compare = || {
        Command::new(&py)
            .arg(repo().join("tools/compare_landmarks.py"))
            .args([
                a.to_str().unwrap(),
                b.to_str().unwrap(),
                "--image-size",
                "640x480",
            ])
            .output()
            .unwrap()
    };
    let out = compare();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("4 hand pairs in 5 frames"), "{text}");
    assert!(
        text.contains("image z of A / B: p10 1.50, p50 1.50, p90 1.50"),
        "{text}"
    );
    assert!(text.contains("rms px: p10 2.0, p50 2.0, p90 2.0"), "{text}");
    // A line that is not a result line is an error that names it.
    std::fs::write(&b, "{\"hand_landmarks\": 3}\n").unwrap();
    let out = compare();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("b.jsonl:1:"));
}
