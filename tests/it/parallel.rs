//! The pipeline across threads (`hands::parallel`) gives exactly what the single-thread
//! pipeline gives — tokens, emission times, the reading report and every diagnostic —
//! for threads 1, 2 and 4 and several batch sizes, on the bundled sessions, the bad
//! session inputs, and a session with CRLF lines, a BOM, too-long lines, duplicates,
//! time going backwards and bad lines mixed in.

use gesturec::hands::classify::OnnxClassifier;
use gesturec::hands::parallel::tokens_threaded;
use gesturec::hands::pipeline::{describe_run, tokens_from_reader, PipelineOptions};
use gesturec::hands::pose::{ClassifyError, PoseClassifier};
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn run(bytes: &[u8], threads: usize, opts: &PipelineOptions) -> String {
    let base = OnnxClassifier::embedded().expect("model");
    let mut clf = base.try_clone().expect("clone");
    let make = || -> Result<Box<dyn PoseClassifier + Send>, ClassifyError> {
        Ok(Box::new(base.try_clone()?))
    };
    let out = if threads == 0 {
        tokens_from_reader(bytes, "s.jsonl", &mut clf, opts)
    } else {
        tokens_threaded(bytes, "s.jsonl", &mut clf, &make, threads, opts)
    };
    describe_run(&out)
}

fn check(name: &str, bytes: &[u8], opts: &PipelineOptions) {
    let want = run(bytes, 0, opts);
    for threads in [1, 2, 4] {
        for batch in [1, 7, 256] {
            let o = PipelineOptions {
                batch,
                ..opts.clone()
            };
            let got = run(bytes, threads, &o);
            assert!(
                got == want,
                "{name}: threads {threads}, batch {batch} differ:\n{got}\n---- single thread, batch {}:\n{want}",
                opts.batch
            );
        }
    }
}

#[test]
fn an_absurd_batch_size_is_bounded_and_changes_no_token() {
    // A library caller asking for usize::MAX rows per call gets MAX_BATCH (no
    // allocation of the whole address space), and the same tokens.
    let bytes = std::fs::read(root().join("examples/sessions/task1.jsonl")).unwrap();
    let want = run(&bytes, 0, &PipelineOptions::default());
    for threads in [0, 2] {
        let o = PipelineOptions {
            batch: usize::MAX,
            ..PipelineOptions::default()
        };
        assert_eq!(run(&bytes, threads, &o), want, "threads {threads}");
    }
}

#[test]
fn bundled_sessions_give_the_same_tokens_on_every_thread_count_and_batch_size() {
    for i in 1..=4 {
        let p = root().join(format!("examples/sessions/task{i}.jsonl"));
        let bytes = std::fs::read(&p).unwrap();
        let want = run(&bytes, 0, &PipelineOptions::default());
        assert!(want.starts_with("tokens [Token"), "{p:?}: {want}");
        check(
            &p.display().to_string(),
            &bytes,
            &PipelineOptions::default(),
        );
    }
}

#[test]
fn bad_session_inputs_give_the_same_diagnostics_on_every_thread_count() {
    let dir = root().join("tests/data/bad/lib");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if name.ends_with(".session.jsonl") || name.ends_with(".mp.jsonl") {
            check(
                &name,
                &std::fs::read(&p).unwrap(),
                &PipelineOptions::default(),
            );
            n += 1;
        }
    }
    assert!(n >= 5);
}

#[test]
fn mixed_bad_lines_give_the_same_result_on_every_thread_count() {
    let text = std::fs::read_to_string(root().join("examples/sessions/task2.jsonl")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut out = String::new();
    for (i, l) in lines.iter().enumerate() {
        match i % 97 {
            0 if i > 0 => out.push_str(&format!("{l}\r\n")),
            13 => {
                out.push_str(l);
                out.push('\n');
                // the same hand twice (dropped as a duplicate) and a second far hand
                let dup = l.replacen("\"hands\":[", "\"hands\":[{\"landmarks\":[[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0]]},", 1);
                out.push_str(&dup);
                out.push('\n');
            }
            29 => {
                out.push_str("{\"t\":0.0,\"hands\":[]}\n"); // time going backwards
                out.push_str(l);
                out.push('\n');
            }
            41 => {
                out.push_str(&format!(
                    "{{\"t\":1e3,\"hands\":[],\"pad\":\"{}\"}}\n",
                    "x".repeat(5000)
                ));
                out.push_str(l);
                out.push('\n');
            }
            53 => {
                out.push_str("{\"t\":NaN,\"hands\":[]}\n\n   \n");
                out.push_str(&l.replacen("\"t\"", "\"zz\":1,\"t\"", 1));
                out.push('\n');
            }
            61 => {
                out.push_str(&l[..l.len() / 2]);
                out.push('\n');
            }
            _ => {
                out.push_str(l);
                out.push('\n');
            }
        }
    }
    // the last line without a newline
    out.pop();
    let mut opts = PipelineOptions::default();
    opts.session.limits.max_line_bytes = 4096;
    check("mixed", out.as_bytes(), &opts);
    let mut bom = b"\xef\xbb\xbf".to_vec();
    bom.extend_from_slice(out.as_bytes());
    check("mixed with a BOM", &bom, &opts);
    // a cap on skipped bytes that stops reading part-way (E0213)
    opts.session.limits.max_skipped_bytes = 9000;
    check("stopped", out.as_bytes(), &opts);
}

#[test]
fn image_and_camera_frames_give_the_same_tokens_on_every_thread_count() {
    let text = std::fs::read_to_string(root().join("examples/sessions/task3.jsonl")).unwrap();
    let body = text.split_once('\n').unwrap().1;
    for header in [
        r#"{"format":"gesturec-session","version":1,"frame":"image","image_width":1280,"image_height":720}"#,
        r#"{"format":"gesturec-session","version":1,"frame":"camera","camera_to_workspace":[[0,-1,0,0.1],[1,0,0,0.2],[0,0,1,0.3],[0,0,0,1]]}"#,
    ] {
        let s = format!("{header}\n{body}");
        check(header, s.as_bytes(), &PipelineOptions::default());
    }
}

/// A bundled session written as MediaPipe HandLandmarker results (the Tasks API shape the
/// typed fast path takes, some lines in shapes only the general path reads, and bad lines)
/// gives the same tokens, report and diagnostics on every thread count.
#[test]
fn mediapipe_lines_give_the_same_result_on_every_thread_count() {
    let text = std::fs::read_to_string(root().join("examples/sessions/task3.jsonl")).unwrap();
    let mut out = String::new();
    for (i, l) in text.lines().skip(1).enumerate() {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        // A clock that does not start at 0 (the reader takes the first line as the origin).
        let ms = v["t"].as_f64().unwrap() * 1000.0 + 86_400_000.0;
        let hands = v["hands"].as_array().unwrap();
        let pts = |h: &serde_json::Value, vis: bool| {
            let p: Vec<String> = h["landmarks"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| {
                    let c = p.as_array().unwrap();
                    // Workspace metres read as image coordinates: fine for a comparison.
                    let (x, y, z) = (
                        c[0].as_f64().unwrap(),
                        c[1].as_f64().unwrap(),
                        c[2].as_f64().unwrap(),
                    );
                    if vis {
                        format!(r#"{{"x":{x},"y":{y},"z":{z},"visibility":0.9}}"#)
                    } else {
                        format!(r#"{{"x":{x},"y":{y},"z":{z}}}"#)
                    }
                })
                .collect();
            format!("[{}]", p.join(","))
        };
        let lms: Vec<String> = hands.iter().map(|h| pts(h, i % 13 == 5)).collect();
        let cats: Vec<String> = hands
            .iter()
            .map(|h| {
                let name = h["handedness"].as_str().unwrap_or("Right");
                format!(
                    r#"[{{"score":0.95,"index":0,"categoryName":"{name}","displayName":"{name}"}}]"#
                )
            })
            .collect();
        let line = match i % 101 {
            // Python key names (typed path), a legacy dump line (general path), an unknown key
            // (general path, warning), a null coordinate (skipped), time going backwards.
            7 => format!(
                r#"{{"timestamp_ms":{ms},"hand_landmarks":[{}],"handedness":[{}]}}"#,
                lms.join(","),
                cats.join(",")
            ),
            19 => format!(
                r#"{{"timestampMs":{ms},"multi_hand_landmarks":[{}]}}"#,
                lms.iter()
                    .map(|l| format!(r#"{{"landmark":{l}}}"#))
                    .collect::<Vec<_>>()
                    .join(",")
            ),
            31 => format!(
                r#"{{"timestampMs":{ms},"landmarks":[{}],"colour":"blue"}}"#,
                lms.join(",")
            ),
            43 if !lms.is_empty() => format!(
                r#"{{"timestampMs":{ms},"landmarks":[{}]}}"#,
                lms.join(",").replacen(r#""x":"#, r#""x":null,"w":"#, 1)
            ),
            59 => format!(r#"{{"timestampMs":{},"landmarks":[]}}"#, ms - 5000.0),
            _ => format!(
                r#"{{"timestampMs":{ms},"landmarks":[{}],"worldLandmarks":[{}],"handedness":[{}]}}"#,
                lms.join(","),
                lms.join(","),
                cats.join(",")
            ),
        };
        out.push_str(&line);
        out.push('\n');
    }
    let want = run(out.as_bytes(), 0, &PipelineOptions::default());
    assert!(want.starts_with("tokens [Token"), "{want}");
    check(
        "task3 as MediaPipe",
        out.as_bytes(),
        &PipelineOptions::default(),
    );
}

#[test]
fn the_image_size_warning_is_the_same_on_every_thread_count() {
    // MediaPipe lines of a 720x1280 camera read without a size (W0215 after 30 hands).
    let text = crate::mp_camera::mp_session_seen_by(720.0, 1280.0, 400);
    let want = run(text.as_bytes(), 0, &PipelineOptions::default());
    assert!(want.contains("W0215"), "{want}");
    check("image size", text.as_bytes(), &PipelineOptions::default());
    // With skipped lines among the first hands (time going backwards, bad JSON): only
    // accepted lines count, on every path.
    let mut mixed = String::new();
    for (i, l) in text.lines().enumerate() {
        mixed.push_str(l);
        mixed.push('\n');
        match i % 7 {
            3 => mixed.push_str(&l.replacen("\"timestampMs\":", "\"timestampMs\":-1", 1)),
            5 => mixed.push_str("{\"timestampMs\":"),
            _ => continue,
        }
        mixed.push('\n');
    }
    let want = run(mixed.as_bytes(), 0, &PipelineOptions::default());
    assert!(want.contains("W0215"), "{want}");
    check(
        "image size, mixed",
        mixed.as_bytes(),
        &PipelineOptions::default(),
    );
}
