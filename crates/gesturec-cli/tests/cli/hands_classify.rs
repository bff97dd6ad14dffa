//! The ONNX pose classifier (src/classify.rs) on synthetic hands.
use gesturec::hands::classify::{argmax, OnnxClassifier, EMBEDDED_MODEL};
use gesturec::hands::normalise::{features_into, FEATURE_LEN};
use gesturec::hands::pose::{PoseClassifier, PoseLabel};
use gesturec_lab::synth::{sample_pose, PoseSetConfig, Sizes, Variant};

fn accuracy_per_label(
    clf: &mut OnnxClassifier,
    only: Option<Variant>,
    seed: u64,
) -> Vec<(PoseLabel, usize, usize)> {
    let cfg = PoseSetConfig {
        seed,
        sizes: Sizes::HeldOut,
        image_fraction: 0.5,
        only,
    };
    let n = 13 * 20;
    let mut f = vec![0.0f32; n * FEATURE_LEN];
    let mut labels = Vec::new();
    for i in 0..n {
        let s = sample_pose(&cfg, i as u64);
        assert!(features_into(
            &s.landmarks,
            s.up,
            &mut f[i * FEATURE_LEN..(i + 1) * FEATURE_LEN]
        ));
        labels.push(s.label);
    }
    let p = clf.classify_batch(&f, n).unwrap();
    let mut out: Vec<(PoseLabel, usize, usize)> =
        PoseLabel::ALL.iter().map(|l| (*l, 0, 0)).collect();
    for (i, l) in labels.iter().enumerate() {
        let row = &p[i * PoseLabel::COUNT..(i + 1) * PoseLabel::COUNT];
        let s: f32 = row.iter().sum();
        assert!((s - 1.0).abs() < 1e-3, "probabilities sum to {s}");
        out[l.index()].2 += 1;
        if argmax(row) == *l {
            out[l.index()].1 += 1;
        }
    }
    out
}

#[test]
fn embedded_model_classifies_every_label() {
    let mut clf = OnnxClassifier::embedded().unwrap();
    assert_eq!(clf.feature_len(), FEATURE_LEN);
    for (l, ok, n) in accuracy_per_label(&mut clf, None, 777) {
        assert!(ok * 10 >= n * 9, "{l:?}: {ok}/{n}");
    }
}

#[test]
fn image_frame_and_mirrored_hands_classify_too() {
    let mut clf = OnnxClassifier::embedded().unwrap();
    for v in [Variant::Image, Variant::ImageMirrored] {
        let r = accuracy_per_label(&mut clf, Some(v), 778);
        let ok: usize = r.iter().map(|x| x.1).sum();
        let n: usize = r.iter().map(|x| x.2).sum();
        assert!(ok * 100 >= n * 95, "{v:?}: {ok}/{n}");
    }
}

#[test]
fn model_file_loads_and_shapes_are_checked() {
    let path = concat!(
        concat!(env!("CARGO_MANIFEST_DIR"), "/../.."),
        "/models/gesture_mlp.onnx"
    );
    let mut clf = OnnxClassifier::load(path).unwrap();
    assert!(clf.classify_batch(&[0.0; 5], 1).is_err());
    assert_eq!(clf.classify_batch(&[], 0).unwrap().len(), 0);
    assert!(OnnxClassifier::load("/nonexistent/model.onnx").is_err());
}

#[test]
fn a_model_for_another_feature_version_is_refused() {
    let needle = b"feature_version\x12\x011";
    let pos = EMBEDDED_MODEL
        .windows(needle.len())
        .position(|w| w == needle)
        .expect("metadata entry present");
    let mut bytes = EMBEDDED_MODEL.to_vec();
    bytes[pos + needle.len() - 1] = b'9';
    let err = OnnxClassifier::from_bytes(&bytes, "patched").unwrap_err();
    assert_eq!(err.code(), "E0603", "{err}");
    assert!(
        !err.to_string().contains("[E0"),
        "codes live in the diagnostic, not the message: {err}"
    );
    assert_eq!(
        gesturec::Error::from(err).exit_code(),
        1,
        "a bad model file is rejected input"
    );
}

#[test]
fn a_bad_model_file_is_rejected_input_and_a_missing_one_an_io_error() {
    let dir = std::env::temp_dir().join(format!("gesturec-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.onnx");
    std::fs::write(&bad, b"this is not an onnx model").unwrap();
    let run = |model: &std::path::Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_gesturec"))
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
            .args(["tokens", "examples/sessions/task1.jsonl", "--model"])
            .arg(model)
            .output()
            .unwrap()
    };
    let out = run(&bad);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("E0605") && !err.contains("E0600"),
        "one code, not nested: {err}"
    );
    let out = run(&dir.join("missing.onnx"));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("E0600"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// With the `onnxruntime` feature and `ORT_DYLIB_PATH` naming a native ONNX Runtime
/// (e.g. the PyPI wheel's `onnxruntime/capi/libonnxruntime.so.*`), native inference gives
/// the same probabilities as tract. Run: `ORT_DYLIB_PATH=... cargo test --features
/// onnxruntime --test hands_classify`. The backend is chosen once per process, so each
/// backend runs in its own `gesturec classify` process.
#[cfg(feature = "onnxruntime")]
#[test]
fn native_onnx_runtime_agrees_with_tract() {
    let Some(lib) = std::env::var_os("ORT_DYLIB_PATH") else {
        eprintln!("ORT_DYLIB_PATH is not set: native ONNX Runtime not compared");
        return;
    };
    let run = |native: bool| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_gesturec"));
        c.current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
            .args(["classify", "examples/sessions/task4.jsonl"]);
        if native {
            c.env("ORT_DYLIB_PATH", &lib);
        } else {
            c.env_remove("ORT_DYLIB_PATH");
        }
        let out = c.output().expect("run gesturec");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let (tract, native) = (run(false), run(true));
    let rows = |s: &str| {
        s.lines()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
            .collect::<Vec<_>>()
    };
    let (a, b) = (rows(&tract), rows(&native));
    assert_eq!(a.len(), b.len());
    assert!(a.len() > 100);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x["label"], y["label"], "{x} / {y}");
        for (k, p) in x["p"].as_object().unwrap() {
            let q = y["p"][k].as_f64().unwrap();
            assert!((p.as_f64().unwrap() - q).abs() < 1e-3, "{k}: {p} vs {q}");
        }
    }
}

/// `eval-real` end to end: labelled hands in the real-hand format (synthetic image-frame
/// hands here), one broken line, the JSON report and the `--hands-out` lines agree.
#[test]
fn eval_real_reports_every_hand_and_names_the_skipped_line() {
    let dir = std::env::temp_dir().join(format!("gesturec-eval-real-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (hands, dump) = (dir.join("hands.jsonl"), dir.join("dump.jsonl"));
    let cfg = PoseSetConfig {
        only: Some(Variant::Image),
        ..PoseSetConfig::new(31)
    };
    let mut text = String::new();
    let n = 48;
    for i in 0..n {
        let s = sample_pose(&cfg, i);
        let label = if s.label == PoseLabel::None {
            "oov:relaxed".to_string()
        } else {
            s.label.name().to_string()
        };
        // Two folders of images: the report breaks each label down by them.
        let image = format!("synth/{}/{i}.png", ["a", "b"][(i % 2) as usize]);
        let v = serde_json::json!({"label": label, "image_width": 1000, "image_height": 1000,
            "landmarks": s.landmarks, "source": "synthetic", "image": image});
        text.push_str(&v.to_string());
        text.push('\n');
        if i == 10 {
            text.push_str("{\"label\":\"point\",\"landmarks\":[]}\n");
        }
    }
    std::fs::write(&hands, &text).unwrap();
    let out = crate::gesturec_ok(&[
        "eval-real".as_ref(),
        "--format".as_ref(),
        "json".as_ref(),
        "--hands-out".as_ref(),
        dump.as_os_str(),
        hands.as_os_str(),
    ]);
    let rep: serde_json::Value = serde_json::from_slice(&out).unwrap();
    let f = &rep["files"][0];
    assert_eq!(f["hands"], n);
    assert_eq!(f["skipped_lines"], 1);
    assert_eq!(f["skipped_first"][0]["line"], 12);
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&dump)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(lines.len() as u64 <= n && lines.len() as u64 + f["degenerate"].as_u64().unwrap() == n);
    // Per label, the dumped predictions are the report's confusion row.
    for (label, row) in f["labels"].as_object().unwrap() {
        for (pred, count) in row["predicted"].as_object().unwrap() {
            let dumped = lines
                .iter()
                .filter(|l| l["label"] == label.as_str() && l["predicted"] == pred.as_str())
                .count() as u64;
            assert!(dumped <= count.as_u64().unwrap(), "{label} -> {pred}");
        }
    }
    let correct: u64 = f["labels"]
        .as_object()
        .unwrap()
        .values()
        .map(|r| r["correct"].as_u64().unwrap_or(0))
        .sum();
    assert!(
        correct * 10 >= n * 8,
        "{correct} of {n} synthetic hands right"
    );
    // Every hand is in its label's row of one folder.
    let folders = f["folders"].as_array().unwrap();
    for (label, row) in f["labels"].as_object().unwrap() {
        let by_folder: u64 = folders
            .iter()
            .filter(|r| r["label"] == label.as_str())
            .map(|r| r["n"].as_u64().unwrap())
            .sum();
        assert_eq!(by_folder, row["n"].as_u64().unwrap(), "{label}");
    }
    assert!(folders
        .iter()
        .all(|r| r["folder"] == "a" || r["folder"] == "b"));
    // The figures come with their 95 % intervals, which hold them.
    let m = f["macro_accuracy"].as_f64().unwrap();
    let mi = &f["macro_interval_95"];
    assert!(
        mi[0].as_f64().unwrap() <= m && m <= mi[1].as_f64().unwrap(),
        "{mi} {m}"
    );
    let share = f["oov"]["share"].as_f64().unwrap();
    let oi = &f["oov"]["interval_95"];
    assert!(
        oi[0].as_f64().unwrap() <= share
            && share <= oi[1].as_f64().unwrap()
            && oi[1].as_f64().unwrap() > 0.0,
        "{oi} {share}"
    );
    // Labelled hands are streamed: a file far over --max-input-bytes (which caps
    // manifests) gives the same report, and in bounded memory.
    let capped = crate::gesturec_ok(&[
        "eval-real".as_ref(),
        "--format".as_ref(),
        "json".as_ref(),
        "--max-input-bytes".as_ref(),
        "1000".as_ref(),
        hands.as_os_str(),
    ]);
    assert_eq!(capped, out);
    // --hands-out onto an input is refused before anything is read or written.
    let before = std::fs::read(&hands).unwrap();
    let onto = std::process::Command::new(env!("CARGO_BIN_EXE_gesturec"))
        .args(["eval-real", "--hands-out"])
        .arg(&hands)
        .arg(&hands)
        .output()
        .unwrap();
    assert_eq!(onto.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&onto.stderr).contains("E0903"),
        "{}",
        String::from_utf8_lossy(&onto.stderr)
    );
    assert_eq!(
        std::fs::read(&hands).unwrap(),
        before,
        "the input is untouched"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
