//! `gesturec live` and `gesturec tokens -` through real pipes written slowly:
//! events arrive while the writer is still writing, are valid against
//! `docs/live.schema.json`, and end in the complete program; the MediaPipe
//! bridge's output reads in `gesturec live`, and a drawn palm held before the real
//! MediaPipe is decided as a `palm` token.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

pub(crate) fn root() -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_gesturec")
}

struct Run {
    /// Each stdout line with the time it was read.
    lines: Vec<(Instant, String)>,
    /// When the writer had written its last line.
    writer_done: Instant,
    status: std::process::ExitStatus,
}

/// `gesturec ARGS` with its stdin, stdout and stderr piped.
fn spawn(args: &[&str]) -> std::process::Child {
    Command::new(bin())
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Runs `gesturec ARGS` with `input` written into its stdin line by line,
/// `pause` after each line.
fn run_slowly(args: &[&str], input: &str, pause: Duration) -> Run {
    let mut child = spawn(args);
    let mut stdin = child.stdin.take().unwrap();
    let lines: Vec<String> = input.lines().map(|l| format!("{l}\n")).collect();
    let writer = std::thread::spawn(move || {
        for l in lines {
            if stdin.write_all(l.as_bytes()).is_err() {
                break;
            }
            let _ = stdin.flush();
            std::thread::sleep(pause);
        }
        Instant::now()
    });
    let stdout = child.stdout.take().unwrap();
    let mut got = Vec::new();
    for line in BufReader::new(stdout).lines() {
        got.push((Instant::now(), line.unwrap()));
    }
    let writer_done = writer.join().unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "gesturec {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    Run {
        lines: got,
        writer_done,
        status: out.status,
    }
}

fn session(n: u32) -> String {
    std::fs::read_to_string(root().join(format!("examples/sessions/task{n}.jsonl"))).unwrap()
}

#[test]
fn live_writes_events_while_the_stream_is_still_being_written() {
    let scene = root().join("examples/scenes/study.json");
    let run = run_slowly(
        &["live", "--scene", scene.to_str().unwrap(), "-"],
        &session(1),
        Duration::from_millis(4),
    );
    assert!(run.status.success());
    let events: Vec<(Instant, serde_json::Value)> = run
        .lines
        .iter()
        .map(|(t, l)| {
            (
                *t,
                serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}")),
            )
        })
        .collect();
    let first_token = events
        .iter()
        .find(|(_, v)| v["event"] == "token")
        .expect("a token event");
    assert!(
        first_token.0 < run.writer_done,
        "the first token event came {:?} after the writer finished",
        first_token.0.duration_since(run.writer_done)
    );
    let expects = events
        .iter()
        .filter(|(t, v)| v["event"] == "expect" && *t < run.writer_done)
        .count();
    assert!(expects > 1, "expect events while streaming");
    // Valid against the schema, and the last events: a complete, checked program.
    let schema: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("docs/live.schema.json")).unwrap(),
    )
    .unwrap();
    let validator = jsonschema::validator_for(&schema).unwrap();
    for (_, v) in &events {
        let errors: Vec<String> = validator
            .iter_errors(v)
            .map(|e| format!("{e} at {}", e.instance_path()))
            .collect();
        assert!(errors.is_empty(), "{errors:?}\n{v}");
    }
    assert_eq!(events[0].1["event"], "started");
    let last = &events.last().unwrap().1;
    assert_eq!(last["event"], "finished");
    assert_eq!(last["complete"], true);
    let program = events
        .iter()
        .rev()
        .find(|(_, v)| v["event"] == "program")
        .unwrap();
    assert_eq!(program.1["complete"], true);
    let resolved = events
        .iter()
        .rev()
        .find(|(_, v)| v["event"] == "resolved")
        .unwrap();
    assert_eq!(resolved.1["ok"], true);
    // The same program as `gesturec compile`.
    let file = root().join("examples/sessions/task1.jsonl");
    let out = Command::new(bin())
        .args([
            "compile",
            file.to_str().unwrap(),
            "--emit",
            "ast",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let ast: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(program.1["ast"], ast);
}

#[test]
fn live_text_shows_tokens_and_what_comes_next() {
    let run = run_slowly(&["live", "--format", "text"], &session(2), Duration::ZERO);
    let text: Vec<&str> = run.lines.iter().map(|(_, l)| l.as_str()).collect();
    assert!(text.iter().any(|l| l.starts_with("token loop")), "{text:?}");
    assert!(text.iter().any(|l| l.starts_with("next: ")), "{text:?}");
    assert!(
        text.iter().any(|l| l.starts_with("pose  hand 0:")),
        "{text:?}"
    );
    assert!(
        text.iter()
            .any(|l| l.starts_with("finished: ") && l.contains("complete")),
        "{text:?}"
    );
}

#[test]
fn tokens_from_stdin_are_written_as_they_are_decided() {
    let run = run_slowly(
        &["tokens", "--quiet", "-"],
        &session(3),
        Duration::from_millis(4),
    );
    let first = run.lines.first().expect("a token line");
    assert!(
        first.0 < run.writer_done,
        "the first token came after the writer finished"
    );
    let file = root().join("examples/sessions/task3.jsonl");
    let out = Command::new(bin())
        .args(["tokens", "--quiet", file.to_str().unwrap()])
        .output()
        .unwrap();
    let batch = String::from_utf8(out.stdout).unwrap();
    let streamed: String = run.lines.iter().map(|(_, l)| format!("{l}\n")).collect();
    assert_eq!(streamed, batch, "the same lines as the batch run");
}

/// Runs `gesturec ARGS -` on a bundled session with a broken line after 40 lines, holding
/// the pipe open after it and writing nothing more until a line of the command's stdout
/// (or stderr) satisfies `said` (or 60 s passed: then it fails); then writes the rest.
/// Gives that line and every other stdout line.
fn broken_line_said_while_open(
    args: &[&str],
    on_stderr: bool,
    said: impl Fn(&str) -> bool,
) -> (String, Vec<String>) {
    let good = session(1);
    let lines: Vec<&str> = good.lines().collect();
    let mut child = spawn(&[args, &["-"]].concat());
    let mut stdin = child.stdin.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel::<(bool, String)>();
    let mut readers = Vec::new();
    for from_stderr in [false, true] {
        let tx = tx.clone();
        let pipe: Box<dyn std::io::Read + Send> = if from_stderr {
            Box::new(child.stderr.take().unwrap())
        } else {
            Box::new(child.stdout.take().unwrap())
        };
        readers.push(std::thread::spawn(move || {
            for line in BufReader::new(pipe).lines() {
                if tx.send((from_stderr, line.unwrap())).is_err() {
                    break;
                }
            }
        }));
    }
    drop(tx);
    for l in &lines[..40] {
        writeln!(stdin, "{l}").unwrap();
    }
    writeln!(stdin, "{{\"t\":\"soon\",\"hands\":[]}}").unwrap();
    stdin.flush().unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut found = None;
    let mut out = Vec::new();
    while found.is_none() {
        let left = deadline.saturating_duration_since(Instant::now());
        let Ok((from_stderr, line)) = rx.recv_timeout(left) else {
            break;
        };
        if from_stderr == on_stderr && said(&line) {
            found = Some(line);
        } else if !from_stderr {
            out.push(line);
        }
    }
    let found = found.expect("not said while the input was still open");
    for l in &lines[40..] {
        writeln!(stdin, "{l}").unwrap();
    }
    drop(stdin);
    out.extend(rx.iter().filter(|(e, _)| !e).map(|(_, l)| l));
    for r in readers {
        r.join().unwrap();
    }
    assert!(child.wait().unwrap().success());
    (found, out)
}

/// A broken line is said the moment it is read, while the writer still holds the pipe
/// open and writes nothing more (before, it waited for the end of the input).
#[test]
fn a_broken_line_is_said_before_the_input_ends() {
    let (said, events) = broken_line_said_while_open(&["live"], false, |l| {
        serde_json::from_str::<serde_json::Value>(l).is_ok_and(|v| v["event"] == "diagnostic")
    });
    let said: serde_json::Value = serde_json::from_str(&said).unwrap();
    assert_eq!(said["diagnostic"]["severity"], "error", "{said}");
    assert!(
        said["diagnostic"]["message"]
            .as_str()
            .unwrap()
            .starts_with("line 41:"),
        "{said}"
    );
    let last: serde_json::Value =
        serde_json::from_str(events.last().expect("events after it")).unwrap();
    assert_eq!(last["event"], "finished");
    assert_eq!(last["complete"], true);
    assert_eq!(last["frames_skipped"], 1);
}

/// `tokens -` says it on stderr at once too, and still writes every token.
#[test]
fn tokens_from_stdin_say_a_broken_line_before_the_input_ends() {
    let (said, streamed) =
        broken_line_said_while_open(&["tokens", "--quiet"], true, |l| l.contains("E0207"));
    assert!(said.contains("line 41"), "{said}");
    let file = root().join("examples/sessions/task1.jsonl");
    let out = Command::new(bin())
        .args(["tokens", "--quiet", file.to_str().unwrap()])
        .output()
        .unwrap();
    // The same tokens at the same times; the frame numbers after the broken line are one
    // higher (a skipped line keeps its frame number).
    let untimed = |l: &str| {
        let (tok, at) = l.split_once("# ").unwrap_or((l, ""));
        (
            tok.to_string(),
            at.split(", frames").next().unwrap_or("").to_string(),
        )
    };
    let batch: Vec<_> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(untimed)
        .collect();
    let streamed: Vec<_> = streamed.iter().map(|l| untimed(l)).collect();
    assert!(!batch.is_empty());
    assert_eq!(streamed, batch, "the same tokens as the batch run");
}

/// The Python with mediapipe: `GESTUREC_PYTHON` or `python3`. `None` (and a loud
/// skip) when mediapipe is missing, except under CI=true, where it must be there.
pub(crate) fn mediapipe_python() -> Option<String> {
    let py = std::env::var("GESTUREC_PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = Command::new(&py)
        .args(["-c", "import mediapipe, cv2, numpy"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if ok {
        return Some(py);
    }
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!(
            "mediapipe is not installed for {py} (CI=true): pip install -r tools/requirements.txt"
        );
    }
    eprintln!("\n*** SKIPPED bridge test: mediapipe is not installed for {py}; pip install -r tools/requirements.txt, or set GESTUREC_PYTHON ***\n");
    None
}

/// `python3 TOOL ARGS` (a script of `tools/`), which must succeed.
pub(crate) fn run_tool(py: &str, tool: &str, args: &[&str]) -> std::process::Output {
    let out = Command::new(py)
        .arg(root().join("tools").join(tool))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{tool}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A video through `tools/mediapipe_bridge.py --format FORMAT` piped into `gesturec live -`:
/// its events (both programs must succeed).
fn bridge_into_live(py: &str, video: &std::path::Path, format: &str) -> Vec<serde_json::Value> {
    let mut bridge = Command::new(py)
        .args([
            root().join("tools/mediapipe_bridge.py").to_str().unwrap(),
            "--video",
            video.to_str().unwrap(),
            "--format",
            format,
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let live = Command::new(bin())
        .args(["live", "-"])
        .stdin(bridge.stdout.take().unwrap())
        .output()
        .unwrap();
    assert!(
        bridge.wait().unwrap().success(),
        "{format}: the bridge failed"
    );
    assert!(
        live.status.success(),
        "{format}: {}",
        String::from_utf8_lossy(&live.stderr)
    );
    String::from_utf8(live.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn the_mediapipe_bridge_output_reads_in_live() {
    let Some(py) = mediapipe_python() else { return };
    let dir = std::env::temp_dir().join(format!("gesturec-bridge-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let video = dir.join("tiny.avi");
    // A tiny generated video: 12 frames of a moving grey square, no hand.
    run_tool(&py, "tiny_video.py", &[video.to_str().unwrap(), "12"]);
    for format in ["mediapipe", "session"] {
        let events = bridge_into_live(&py, &video, format);
        assert_eq!(events[0]["event"], "started", "{format}");
        assert_eq!(events[0]["frame_kind"], "image", "{format}");
        let last = events.last().unwrap();
        assert_eq!(last["event"], "finished", "{format}");
        assert_eq!(
            last["frames"], 12,
            "{format}: one empty frame per video frame"
        );
        assert_eq!(last["frames_skipped"], 0, "{format}");
        assert!(
            !events
                .iter()
                .any(|e| e["event"] == "token" || e["event"] == "pose"),
            "{format}: no hand, no pose"
        );
        assert!(
            !events.iter().any(|e| e["event"] == "diagnostic"),
            "{format}: no errors or warnings: {events:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// From pixels to a token with nothing simulated: a video of a drawn open hand
/// (`tools/drawn_hand.py`) through the real MediaPipe (`tools/mediapipe_bridge.py`, tracking
/// mode) into `gesturec live`, which sees the palm in every frame and decides `palm` once.
#[test]
fn a_drawn_palm_held_before_the_real_mediapipe_is_a_palm_token() {
    let Some(py) = mediapipe_python() else { return };
    let dir = std::env::temp_dir().join(format!("gesturec-drawn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let video = dir.join("palm.avi");
    // 20 frames at 10 fps: the palm held for two seconds.
    run_tool(
        &py,
        "drawn_hand.py",
        &[video.to_str().unwrap(), "--frames", "20"],
    );
    let events = bridge_into_live(&py, &video, "session");
    let poses: Vec<&str> = events
        .iter()
        .filter(|e| e["event"] == "pose")
        .filter_map(|e| e["label"].as_str())
        .collect();
    assert!(!poses.is_empty(), "MediaPipe found no hand: {events:?}");
    assert!(poses.iter().all(|p| *p == "palm"), "{poses:?}");
    // One palm decided; alone it is no statement, so the live compiler says what it
    // expected instead (a program opens with POINT, LOOP or BRANCH).
    let decided: Vec<(&str, &str)> = events
        .iter()
        .filter(|e| e["event"] == "token" || e["event"] == "unexpected")
        .filter_map(|e| Some((e["event"].as_str()?, e["token"]["terminal"].as_str()?)))
        .collect();
    assert_eq!(decided, [("unexpected", "palm")], "{events:?}");
    let last = events.last().unwrap();
    assert_eq!(last["event"], "finished");
    assert_eq!(last["frames"], 20);
    let _ = std::fs::remove_dir_all(&dir);
}
