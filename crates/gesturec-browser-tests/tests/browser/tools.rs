//! `tools/browser_landmarks.py`: a video through the page's own MediaPipe Hands in
//! headless Chromium, written as MediaPipe result lines that gesturec reads.

use crate::support::{gesturec_bin, repo};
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
    let out = Command::new(&py)
        .arg(repo().join("tools/tiny_video.py"))
        .args([video.to_str().unwrap(), "5"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines = dir.join("browser.jsonl");
    let out = Command::new(&py)
        .arg(repo().join("tools/browser_landmarks.py"))
        .args([
            "--video",
            video.to_str().unwrap(),
            "--model-complexity",
            "0",
        ])
        .args(["--max-frames", "3", "-o", lines.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("--image-size 160x120"), "{stderr}");
    let text = std::fs::read_to_string(&lines).unwrap();
    let rows: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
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

#[test]
fn compare_landmarks_measures_a_deeper_z_and_a_shift() {
    let py = std::env::var("GESTUREC_PYTHON").unwrap_or_else(|_| "python3".into());
    if Command::new(&py).arg("--version").output().is_err() {
        if std::env::var("CI").as_deref() == Ok("true") {
            panic!("python3 is needed (CI=true)");
        }
        eprintln!("SKIPPED compare_landmarks_measures_a_deeper_z_and_a_shift: needs python3");
        return;
    }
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
