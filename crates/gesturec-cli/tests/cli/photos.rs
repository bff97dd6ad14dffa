//! `tools/photo_hands.py`: folders of photographs through the real MediaPipe into the
//! labelled hands `gesturec eval-real` scores (drawn hands from `tools/drawn_hand.py`,
//! since the repository holds no photograph of a person).

use crate::live_cli::{mediapipe_python, run_tool};
use std::path::Path;
use std::process::Command;

/// A one-colour image of `width` x `height` pixels (OpenCV picks the format by extension).
fn flat_image(py: &str, path: &Path, width: u32, height: u32) {
    let code = format!(
        "import sys, cv2, numpy; cv2.imwrite(sys.argv[1], numpy.full(({height}, {width}, 3), 40, numpy.uint8))"
    );
    let out = Command::new(py)
        .args(["-c", &code, path.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn photo_folders_become_labelled_hands_that_eval_real_scores() {
    let Some(py) = mediapipe_python() else { return };
    let dir = std::env::temp_dir().join(format!("gesturec-photos-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let photos = dir.join("team");
    for label in ["palm", "stop_inverted", "fist"] {
        std::fs::create_dir_all(photos.join(label)).unwrap();
    }
    for (path, size) in [
        ("palm/a.png", "480x480"),
        ("stop_inverted/b.jpg", "640x480"),
    ] {
        run_tool(
            &py,
            "drawn_hand.py",
            &[photos.join(path).to_str().unwrap(), "--size", size],
        );
    }
    // An image with no hand, a file that is no image, and a file that is not an image's.
    std::fs::write(photos.join("fist/broken.jpg"), "not a JPEG").unwrap();
    std::fs::write(photos.join("notes.txt"), "ignored").unwrap();
    flat_image(&py, &photos.join("fist/blank.png"), 160, 120);

    let hands = dir.join("hands.jsonl");
    let tool_with = |out: &Path, roots: &[&Path], extra: &[&str]| {
        Command::new(&py)
            .arg(crate::live_cli::root().join("tools/photo_hands.py"))
            .args(roots.iter().map(|r| r.to_str().unwrap()))
            .args(["-o", out.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap()
    };
    let tool = |out: &Path, roots: &[&Path]| tool_with(out, roots, &[]);
    let run = tool(&hands, &[&photos]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    assert!(
        err.contains("4 images, 2 hands written, 2 images skipped (palm 1, stop_inverted 1)"),
        "{err}"
    );
    assert!(err.contains("1 image: no hand found"), "{err}");
    assert!(
        err.contains("1 image: not an image OpenCV can read"),
        "{err}"
    );
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&hands)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    assert_eq!(lines[0]["image"], "team/palm/a.png");
    assert_eq!(lines[1]["label"], "stop_inverted");
    assert_eq!(
        (
            lines[1]["image_width"].as_u64(),
            lines[1]["image_height"].as_u64()
        ),
        (Some(640), Some(480))
    );
    assert_eq!(lines[0]["landmarks"].as_array().map(Vec::len), Some(21));
    assert_eq!(
        lines[0]["world_landmarks"].as_array().map(Vec::len),
        Some(21)
    );

    // eval-real scores both as palms (HaGRID's `stop_inverted` through the alias table),
    // each in its folder's row.
    let real = crate::gesturec_ok(&["eval-real", hands.to_str().unwrap(), "--format", "json"]);
    let v: serde_json::Value = serde_json::from_slice(&real).unwrap();
    let file = &v["files"][0];
    assert_eq!(file["hands"].as_u64(), Some(2), "{v}");
    assert_eq!(file["macro_accuracy"].as_f64(), Some(1.0), "{v}");
    let folders: Vec<&str> = file["folders"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|f| f["folder"].as_str())
        .collect();
    assert_eq!(folders, ["palm", "stop_inverted"], "{v}");

    // No hand in any image: exit 1, and an existing OUT is left as it was.
    let kept = dir.join("kept.jsonl");
    std::fs::write(&kept, "before\n").unwrap();
    let run = tool(&kept, &[&photos.join("fist")]);
    assert_eq!(
        run.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert_eq!(std::fs::read_to_string(&kept).unwrap(), "before\n");
    // OUT naming one of the images, and a missing folder: usage errors.
    let run = tool(&photos.join("palm/a.png"), &[&photos]);
    assert_eq!(run.status.code(), Some(2));
    assert!(
        photos.join("palm/a.png").metadata().unwrap().len() > 1000,
        "the image is kept"
    );
    let run = tool(&dir.join("x.jsonl"), &[&dir.join("missing")]);
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains("no such file or folder"));
    // A small file holding a large image is refused before it is decoded.
    let big = dir.join("big");
    std::fs::create_dir_all(big.join("palm")).unwrap();
    flat_image(&py, &big.join("palm/huge.png"), 4000, 4000);
    let run = tool_with(
        &dir.join("big.jsonl"),
        &[&big],
        &["--max-pixels", "1000000"],
    );
    assert_eq!(run.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&run.stderr).contains("1 image: more than --max-pixels 1000000"),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
