//! `gesturec serve --replay` in Chromium: the page shows the session being
//! taught, with the content the library computes; bad WebSocket messages get an
//! error event and leave the page working; undo strikes a token through.

use crate::support::{gesturec, gesturec_bin, repo, Browser};
use serde_json::json;
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

const SCENE: &str = "examples/scenes/study.json";

/// A `gesturec serve` process, killed when dropped.
struct Server {
    child: Child,
    url: String,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Runs `gesturec serve --port 0 ARGS` and reads the address it prints on stderr.
#[allow(clippy::zombie_processes)] // the child is waited for in `Server`'s `Drop`
fn start_server(extra: &[&str]) -> Server {
    let mut child = Command::new(gesturec_bin())
        .args(["serve", "--scene", SCENE, "--port", "0"])
        .args(extra)
        .current_dir(repo())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("gesturec serve starts");
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    loop {
        line.clear();
        let n = stderr.read_line(&mut line).unwrap_or(0);
        if n == 0 {
            let status = child.wait();
            panic!("gesturec serve ended before printing its address ({status:?})");
        }
        if let Some(rest) = line.split("open ").nth(1) {
            let url = rest.split_whitespace().next().unwrap().to_string();
            // keep draining stderr so the server never blocks on it
            std::thread::spawn(move || for _ in stderr.lines() {});
            return Server { child, url };
        }
    }
}

/// What the compiler's other commands say the page must show for a session:
/// its tokens (`gesturec tokens`) and its checked listing (`gesturec compile
/// --emit listing`). (The binary has no `gesturec live` subcommand yet, so
/// "what next" and the program outline are checked for their final form.)
struct Expected {
    terminals: Vec<String>,
    listing: String,
}

fn expected(session: &str) -> Expected {
    let tokens = gesturec(&["tokens", session, "--quiet"]);
    let terminals = tokens
        .lines()
        .map(|l| l.split('#').next().unwrap().trim())
        .filter(|l| !l.is_empty())
        .map(|l| l.split_whitespace().next().unwrap().to_string())
        .collect();
    let listing = gesturec(&["compile", session, "--scene", SCENE, "--emit", "listing"]);
    Expected { terminals, listing }
}

const RIBBON: &str = "return [...document.querySelectorAll('#ribbon li.token:not(.undo):not(.undone)')].map(li => li.dataset.terminal)";

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn monitor_replays_task4_and_survives_bad_messages() {
    let want = expected("examples/sessions/task4.jsonl");
    let server = start_server(&["--replay", "examples/sessions/task4.jsonl", "--speed", "4"]);
    let url = server.url.clone();
    let Some(b) = Browser::start("monitor_replays_task4_and_survives_bad_messages", &[]).await
    else {
        return;
    };
    b.client.goto(&url).await.unwrap();
    b.wait_for(
        "the session to start",
        "return document.getElementById('status').textContent.includes('replaying')",
        Duration::from_secs(10),
    )
    .await;

    // Bad messages: each gets an error event; the connection stays up.
    b.js(r#"monitor.send('{not json');
            monitor.send(JSON.stringify({control: 'dance'}));
            monitor.send('[1, 2, 3]');
            monitor.send(JSON.stringify({t: 0.1, hands: []}));
            monitor.send('x'.repeat(1100000));
            return 0"#)
        .await;
    let errors = b
        .wait_for(
            "five error events",
            "const e = [...document.querySelectorAll('#diagnostics li.error')].map(li => li.textContent); return e.length >= 5 ? e : null",
            Duration::from_secs(10),
        )
        .await;
    let errors: Vec<String> = serde_json::from_value(errors).unwrap();
    assert!(errors.iter().any(|e| e.contains("not JSON")), "{errors:?}");
    assert!(
        errors.iter().any(|e| e.contains("unknown control `dance`")),
        "{errors:?}"
    );
    assert!(
        errors.iter().any(|e| e.contains("must be a JSON object")),
        "{errors:?}"
    );
    assert!(
        errors.iter().any(|e| e.contains("replaying a recording")),
        "{errors:?}"
    );
    assert!(
        errors.iter().any(|e| e.contains("refused: the limit is")),
        "{errors:?}"
    );
    assert_eq!(
        b.js("return monitor.state.ws.readyState").await,
        json!(1),
        "the connection stays open"
    );

    // Mid-teaching: some tokens, what may come next, a program with an open part.
    b.wait_for(
        "three tokens",
        "return document.querySelectorAll('#ribbon li.token').length >= 3",
        Duration::from_secs(30),
    )
    .await;
    let next = b
        .js("return document.getElementById('next').textContent")
        .await;
    assert!(next.as_str().unwrap().len() > 3, "{next}");
    let program = b
        .js("return document.getElementById('program').textContent")
        .await;
    assert!(
        program.as_str().unwrap().contains('…'),
        "an open program shows what is missing: {program}"
    );
    b.screenshot("monitor-task4-teaching").await;

    // The end: the tokens, what next, the program and the checked listing, as the library computes them.
    b.wait_for(
        "the listing",
        "return document.getElementById('listing').dataset.complete === 'true'",
        Duration::from_secs(40),
    )
    .await;
    b.wait_for(
        "the end",
        "return document.getElementById('status').textContent.includes('teaching ended')",
        Duration::from_secs(10),
    )
    .await;
    assert_eq!(b.js(RIBBON).await, json!(want.terminals));
    let next = b
        .js("return document.getElementById('next').textContent")
        .await;
    assert!(
        next.as_str()
            .unwrap()
            .contains("stop here (the program is complete)"),
        "{next}"
    );
    let program = b
        .js("return document.getElementById('program').textContent")
        .await;
    assert!(
        !program.as_str().unwrap().is_empty() && !program.as_str().unwrap().contains('…'),
        "a complete program has nothing missing: {program}"
    );
    assert_eq!(
        b.js("return document.getElementById('listing').textContent")
            .await,
        json!(want.listing)
    );
    let times = b.js("return [...document.querySelectorAll('#ribbon li.token time')].map(t => t.textContent)").await;
    assert!(
        times
            .as_array()
            .unwrap()
            .iter()
            .all(|t| t.as_str().unwrap().ends_with(" s")),
        "{times}"
    );
    // the result: downloads enabled, the simulated run listed and drawn, the pointing rays on the scene
    assert_eq!(
        b.js("return document.getElementById('download-bt').disabled")
            .await,
        json!(false)
    );
    assert_eq!(
        b.js("return document.querySelectorAll('#trace li').length")
            .await,
        json!(
            b.js("return monitor.state.trace ? monitor.state.trace.length : -1")
                .await
        )
    );
    assert!(
        b.js("return document.querySelectorAll('#scene-holder g.move').length")
            .await
            .as_u64()
            .unwrap()
            >= 1
    );
    assert_eq!(b.js("return [...document.querySelectorAll('#scene-holder g.token-ray')].map(r => r.dataset.hit)").await, json!(["cube_small", "box"]));
    tokio::time::sleep(Duration::from_millis(2500)).await; // the simulated run's animation
    b.screenshot("monitor-task4-complete").await;

    // Undo: the last token is struck through and the program is open again.
    b.js("document.getElementById('undo').click(); return 0")
        .await;
    b.wait_for(
        "the undone token",
        "return document.querySelectorAll('#ribbon li.undone').length === 1",
        Duration::from_secs(10),
    )
    .await;
    let undone = b
        .js("return document.querySelector('#ribbon li.undone').dataset.terminal")
        .await;
    assert_eq!(undone, json!(want.terminals.last().unwrap()));
    b.wait_for(
        "an open program",
        "return document.getElementById('program').dataset.complete === 'false'",
        Duration::from_secs(10),
    )
    .await;

    // The page's MediaPipe files are served from the binary.
    let status = b
        .js("const r = new XMLHttpRequest(); r.open('GET', '/mediapipe/hands_solution_simd_wasm_bin.wasm', false); r.send(); return [r.status, r.getResponseHeader('content-type')]")
        .await;
    assert_eq!(status, json!([200, "application/wasm"]));

    let severe: Vec<_> = b
        .console()
        .await
        .into_iter()
        .filter(|(l, m)| l == "SEVERE" && !m.contains("favicon"))
        .collect();
    assert!(severe.is_empty(), "console errors: {severe:?}");
    b.close().await;
}

/// A replay with a broken line a third of the way in: the page shows the line's error
/// while the replay still plays (before, the reader's diagnostics came at the end), and
/// the program is the one without the broken line.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_broken_replay_line_is_shown_while_the_replay_plays() {
    let want = expected("examples/sessions/task4.jsonl");
    let good = std::fs::read_to_string(repo().join("examples/sessions/task4.jsonl")).unwrap();
    let mut lines: Vec<&str> = good.lines().collect();
    let at = lines.len() / 3;
    lines.insert(at, r#"{"t":"later","hands":[]}"#);
    let path = std::env::temp_dir().join(format!("gesturec-broken-{}.jsonl", std::process::id()));
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let server = start_server(&["--replay", path.to_str().unwrap(), "--speed", "4"]);
    let url = server.url.clone();
    let Some(b) = Browser::start("a_broken_replay_line_is_shown_while_the_replay_plays", &[]).await
    else {
        let _ = std::fs::remove_file(&path);
        return;
    };
    b.client.goto(&url).await.unwrap();
    let seen = b
        .wait_for(
            "the broken line's error",
            &format!(
                "const e = [...document.querySelectorAll('#diagnostics li.error')].map(li => li.textContent).filter(t => t.includes('line {}:'));
                 return e.length ? {{text: e[0], ended: document.getElementById('status').textContent.includes('teaching ended'), tokens: document.querySelectorAll('#ribbon li.token').length}} : null",
                at + 1
            ),
            Duration::from_secs(30),
        )
        .await;
    assert_eq!(seen["ended"], json!(false), "shown only at the end: {seen}");
    assert!(
        (seen["tokens"].as_u64().unwrap() as usize) < want.terminals.len(),
        "shown after every token: {seen}"
    );
    b.wait_for(
        "the end",
        "return document.getElementById('status').textContent.includes('teaching ended')",
        Duration::from_secs(60),
    )
    .await;
    assert_eq!(b.js(RIBBON).await, json!(want.terminals));
    let errors = b
        .js("return [...document.querySelectorAll('#diagnostics li.error')].length")
        .await;
    assert_eq!(errors, json!(1), "the broken line is said once");
    b.close().await;
    let _ = std::fs::remove_file(&path);
}

/// Landmark lines pushed over the WebSocket that carry a field gesturec does not know:
/// the frames are used, and the page says once that the field is ignored (before, an
/// accepted line's warnings were dropped).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_ignored_field_of_pushed_lines_is_said_once() {
    let server = start_server(&[]);
    let url = server.url.clone();
    let Some(b) = Browser::start("an_ignored_field_of_pushed_lines_is_said_once", &[]).await else {
        return;
    };
    b.client.goto(&url).await.unwrap();
    b.wait_for(
        "the connection",
        "return monitor.state.ws && monitor.state.ws.readyState === 1",
        Duration::from_secs(10),
    )
    .await;
    b.js(r#"monitor.send(JSON.stringify({format: 'gesturec-session', version: 1, frame: 'image', image_width: 640, image_height: 480}));
            const lm = [...Array(21).keys()].map(i => [0.4 + 0.01 * i, 0.5 - 0.01 * i, 0]);
            for (let k = 0; k < 5; k++) monitor.send(JSON.stringify({t: k / 30, hands: [{landmarks: lm}], brightness: 0.8}));
            return 0"#)
        .await;
    let said = b
        .wait_for(
            "the warning",
            "const w = [...document.querySelectorAll('#diagnostics li.warning')].map(li => li.textContent).filter(t => t.includes('brightness')); return w.length ? w : null",
            Duration::from_secs(10),
        )
        .await;
    assert!(said[0].as_str().unwrap().contains("W0201"), "{said}");
    // The frames were used (their poses shown), and the warning is not repeated.
    b.wait_for(
        "the frames used",
        "return (monitor.state.serverFrames || 0) >= 1 && monitor.state.hands.size > 0 ? true : null",
        Duration::from_secs(10),
    )
    .await;
    let n = b
        .js("return [...document.querySelectorAll('#diagnostics li')].filter(li => li.textContent.includes('brightness')).length")
        .await;
    assert_eq!(n, json!(1));
    let errors = b
        .js("return [...document.querySelectorAll('#diagnostics li.error')].map(li => li.textContent)")
        .await;
    assert_eq!(errors, json!([]), "{errors}");
    b.close().await;
}

/// MediaPipe result lines of a 1280x720 webcam pushed to a server started without
/// `--image-size`: the page is told (W0215, with the size to give) while the lines still
/// come; with `--image-size 1280x720`, or after a pushed gesturec-session header that
/// gives the size, it is not.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pushed_mediapipe_lines_without_an_image_size_are_caught() {
    let path = std::env::temp_dir().join(format!("gesturec-pushed-{}.jsonl", std::process::id()));
    gesturec(&[
        "synth",
        "examples/tasks/task1.gest",
        "--scene",
        SCENE,
        "--webcam",
        "plain",
        "--mediapipe",
        "-o",
        path.to_str().unwrap(),
    ]);
    let lines: Vec<String> = std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .take(60)
        .map(String::from)
        .collect();
    let _ = std::fs::remove_file(&path);
    // Without a size; with the server's --image-size; with a pushed header's size.
    let header = r#"{"format":"gesturec-session","version":1,"frame":"image","image_width":1280,"image_height":720}"#;
    for (args, header, warned) in [
        (&[][..], None, true),
        (&["--image-size", "1280x720"][..], None, false),
        (&[][..], Some(header), false),
    ] {
        let server = start_server(args);
        let Some(b) = Browser::start(
            "pushed_mediapipe_lines_without_an_image_size_are_caught",
            &[],
        )
        .await
        else {
            return;
        };
        b.client.goto(&server.url).await.unwrap();
        b.wait_for(
            "the connection",
            "return monitor.state.ws && monitor.state.ws.readyState === 1",
            Duration::from_secs(10),
        )
        .await;
        let sent: Vec<&str> = header
            .into_iter()
            .chain(lines.iter().map(String::as_str))
            .collect();
        let script = format!(
            "for (const l of {}) monitor.send(l); return 0",
            serde_json::to_string(&sent).unwrap()
        );
        b.js(&script).await;
        b.wait_for(
            "the frames used",
            "return (monitor.state.serverFrames || 0) >= 1 && monitor.state.hands.size > 0 ? true : null",
            Duration::from_secs(20),
        )
        .await;
        if warned {
            // Said while teaching: the end has not been asked for yet.
            b.wait_for(
                "the image-size warning",
                "const w = [...document.querySelectorAll('#diagnostics li.warning')].map(li => li.textContent).filter(t => t.includes('W0215')); return w.length ? w : null",
                Duration::from_secs(20),
            )
            .await;
        }
        // The end comes after every line sent: then the page has all it will be told.
        b.js("monitor.send(JSON.stringify({control: 'end'})); return 0")
            .await;
        b.wait_for(
            "the end",
            "return document.getElementById('status').textContent.includes('teaching ended')",
            Duration::from_secs(20),
        )
        .await;
        let w = b.js("return [...document.querySelectorAll('#diagnostics li')].map(li => li.textContent).filter(t => t.includes('W0215'))").await;
        let w = w.as_array().unwrap().clone();
        if warned {
            assert_eq!(w.len(), 1, "{w:?}");
            assert!(
                w[0].as_str().unwrap().contains("--image-size 1280x720"),
                "{w:?}"
            );
        } else {
            assert!(w.is_empty(), "{w:?}");
        }
        b.close().await;
    }
}

/// A plain grey video in YUV4MPEG2 (what Chromium's fake camera plays).
fn grey_y4m(path: &std::path::Path, w: usize, h: usize, frames: usize) {
    let mut v = format!("YUV4MPEG2 W{w} H{h} F30:1 Ip A1:1 C420jpeg\n").into_bytes();
    for k in 0..frames {
        v.extend_from_slice(b"FRAME\n");
        v.extend(std::iter::repeat_n(90 + (k % 20) as u8, w * h));
        v.extend(std::iter::repeat_n(128u8, w * h / 2));
    }
    std::fs::write(path, v).unwrap();
}

/// The camera path: Chromium's fake camera plays a video, MediaPipe Hands runs
/// in the page from the files gesturec serves (WebAssembly on SwiftShader),
/// and its results reach the server as landmark frames. The video shows no
/// hand, so the frames are empty: this checks the path, not the detector.
/// SwiftShader renders WebGL on the CPU, where the full landmark model takes
/// seconds a frame: the default (`--landmark-model auto`) runs the lite model
/// there and says so.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn monitor_runs_mediapipe_hands_on_the_camera() {
    let server = start_server(&[]);
    let url = server.url.clone();
    let video = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("grey.y4m");
    grey_y4m(&video, 320, 240, 30);
    let fake = format!("--use-file-for-fake-video-capture={}", video.display());
    let flags = [
        "--use-fake-ui-for-media-stream",
        "--use-fake-device-for-media-stream",
        fake.as_str(),
        "--use-gl=swiftshader",
        "--enable-unsafe-swiftshader",
    ];
    let Some(b) = Browser::start("monitor_runs_mediapipe_hands_on_the_camera", &flags).await else {
        return;
    };
    b.client.goto(&url).await.unwrap();
    b.wait_for(
        "the session to start",
        "return document.getElementById('status').textContent.includes('waiting for landmarks')",
        Duration::from_secs(10),
    )
    .await;
    b.js("document.getElementById('camera').click(); return 0")
        .await;
    b.wait_for(
        "MediaPipe results in the page and their frames back from the server",
        "return (monitor.state.mediapipeFrames || 0) >= 5 && (monitor.state.serverFrames || 0) >= 1",
        Duration::from_secs(60),
    )
    .await;
    let errors = b.js("return [...document.querySelectorAll('#diagnostics li.error')].map(li => li.textContent)").await;
    assert_eq!(errors, json!([]), "no error events for the camera's frames");
    assert_eq!(
        b.js("return monitor.state.mediapipeHands || 0").await,
        json!(0),
        "a grey picture has no hands"
    );
    // Without a GPU the page falls back to the lite landmark model, fetches only that, and
    // says why.
    assert_eq!(
        b.js("return monitor.state.landmarkModel").await,
        json!("lite")
    );
    assert_eq!(
        b.js("return performance.getEntriesByType('resource').map(e => new URL(e.name).pathname).filter(p => p.endsWith('.tflite'))").await,
        json!(["/mediapipe/hand_landmark_lite.tflite"]),
        "the lite landmark model is the one fetched"
    );
    let note = b
        .js("const n = document.getElementById('camera-note'); return n.hidden ? '' : n.textContent")
        .await;
    assert!(
        note.as_str()
            .is_some_and(|t| t.contains("No GPU") && t.contains("lite landmark model")),
        "the fallback is said: {note}"
    );
    // What the server's choice gives the page, with and without a GPU.
    assert_eq!(
        b.js("return [landmarkModel({name: 'full'}), landmarkModel({name: 'lite'}), softwareRenderer() !== null]").await,
        json!([{"name": "full", "model_complexity": 1}, {"name": "lite", "model_complexity": 0}, true])
    );
    b.screenshot("monitor-camera").await;
    b.close().await;
}

/// `GET PATH` from a `gesturec serve` over plain HTTP/1.1: the status line and the body.
fn http_get(url: &str, path: &str) -> (String, Vec<u8>) {
    use std::io::{Read, Write};
    let host = url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .to_string();
    let mut s = std::net::TcpStream::connect(&host).expect("connect to gesturec serve");
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut raw = Vec::new();
    s.read_to_end(&mut raw).unwrap();
    let split = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("an HTTP response");
    let head = String::from_utf8_lossy(&raw[..split]).to_string();
    (
        head.lines().next().unwrap_or("").to_string(),
        raw[split + 4..].to_vec(),
    )
}

/// `--landmark-model` reaches the page's configuration, and both landmark models are
/// served (no browser needed).
#[test]
fn serve_names_the_landmark_model_and_serves_both() {
    for (args, name, complexity) in [
        (&[][..], "auto", 1),
        (&["--landmark-model", "full"][..], "full", 1),
        (&["--landmark-model", "lite"][..], "lite", 0),
    ] {
        let server = start_server(args);
        let (status, body) = http_get(&server.url, "/api/config");
        assert!(status.contains("200"), "{status}");
        let cfg: serde_json::Value = serde_json::from_slice(&body).unwrap();
        assert_eq!(
            cfg["landmark_model"],
            json!({ "name": name, "model_complexity": complexity }),
            "{args:?}"
        );
    }
    let server = start_server(&[]);
    for file in ["hand_landmark_full.tflite", "hand_landmark_lite.tflite"] {
        let (status, body) = http_get(&server.url, &format!("/mediapipe/{file}"));
        assert!(status.contains("200"), "{file}: {status}");
        // A TensorFlow Lite flatbuffer: "TFL3" at byte 4.
        assert_eq!(&body[4..8], b"TFL3", "{file}");
    }
}
