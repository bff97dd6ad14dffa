//! End-to-end tests of `gesturec circle*` through the real binary, including
//! the Redis store with one process per robot (one of them killed mid-round).
//!
//! Needs `redis-server` on PATH (CI installs it: `apt-get install -y
//! redis-server`). Without it the Redis parts are skipped with a loud
//! message, except under `CI=true`, where they fail; GESTUREC_SKIP_REDIS=1
//! also skips them (not under CI).

use serde_json::Value;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_gesturec");

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gesturec-circle-{}-{}", name, std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn synth(dir: &Path, extra: &[&str]) -> PathBuf {
    let arena = dir.join("arena.json");
    let mut args = vec![
        "circle-synth",
        "-o",
        arena.to_str().unwrap(),
        "--jsonl-dir",
        dir.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let st = Command::new(BIN).args(&args).status().unwrap();
    assert!(st.success());
    arena
}

// The one private-redis-server helper, shared with gesturec-circle's own
// Redis tests (std only; skips loudly without redis-server, fails under CI).
#[path = "../../../gesturec-circle/tests/support/redis_server.rs"]
mod redis_server;

/// A private redis-server, or None when the Redis test is skipped.
fn redis() -> Option<redis_server::RedisServer> {
    redis_server::start("the Redis test of gesturec circle")
}

fn json_of(out: &[u8]) -> Value {
    serde_json::from_slice(out)
        .unwrap_or_else(|e| panic!("bad JSON ({e}): {}", String::from_utf8_lossy(out)))
}

fn ids(v: &Value) -> Vec<String> {
    let mut x: Vec<String> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect();
    x.sort();
    x
}

#[test]
fn circle_memory_end_to_end_and_exit_codes() {
    let dir = tmpdir("mem");
    let arena = synth(
        &dir,
        &["--seed", "11", "--cols", "2-3", "--command", "right"],
    );
    let out = Command::new(BIN)
        .args(["circle", arena.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json_of(&out.stdout);
    assert_eq!(ids(&v["selected"]), vec!["r2", "r3"]);
    assert_eq!(v["command"], "right");
    for r in v["robots"].as_array().unwrap() {
        assert!(r["transitions"].as_array().unwrap().len() >= 3);
        assert!(r["skipped_frames"].is_number());
    }

    // The same robots as JSON-lines files, one with bad lines.
    let mut args = vec!["circle".to_string()];
    for id in ["r1", "r2", "r3", "r4"] {
        let p = dir.join(format!("{id}.jsonl"));
        if id == "r2" {
            let mut t = std::fs::read_to_string(&p).unwrap();
            t.push_str("{\"t\": NaN, \"face\": null, \"hand\": null}\nnot json\n{\"t\": 0.5, \"face\": null, \"hand\": null}\n");
            std::fs::write(&p, t).unwrap();
        }
        args.push("--robot".into());
        args.push(format!("{id}={}", p.display()));
    }
    let out = Command::new(BIN).args(&args).output().unwrap();
    assert!(out.status.success());
    let v = json_of(&out.stdout);
    assert_eq!(ids(&v["selected"]), vec!["r2", "r3"]);
    assert_eq!(v["skipped_frames"], 3);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("robot r2") && err.contains("line") && err.contains("backwards"),
        "{err}"
    );

    // One robot alone, frames streamed on standard input (live use).
    let mut child = Command::new(BIN)
        .args([
            "circle-robot",
            "--id",
            "r2",
            "--store",
            "memory",
            "--round",
            "solo",
            "--speed",
            "20",
            "--input",
            "-",
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().unwrap();
        let text = std::fs::read_to_string(dir.join("r2.jsonl")).unwrap();
        for line in text.lines() {
            writeln!(stdin, "{line}").unwrap();
        }
    }
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json_of(&out.stdout);
    assert_eq!(v["decision"]["selected"], true, "{v}");
    assert_eq!(v["decision"]["command"], "right");
    assert_eq!(v["skipped_frames"], 3);

    // Rejected input: exit 1. Missing file or bad usage: exit 2.
    let bad = dir.join("bad.json");
    std::fs::write(&bad, r#"{"format": "something-else", "version": 1}"#).unwrap();
    let st = Command::new(BIN)
        .args(["circle", bad.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(1));
    let empty = dir.join("empty.json");
    std::fs::write(
        &empty,
        r#"{"format": "gesturec-circle", "version": 1, "image": {"width": 640, "height": 480}, "robots": []}"#,
    )
    .unwrap();
    let st = Command::new(BIN)
        .args(["circle", empty.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(1));
    let st = Command::new(BIN)
        .args(["circle", dir.join("missing.json").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(2));
    let st = Command::new(BIN)
        .args(["circle", "--bogus"])
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(2));
}

#[test]
fn unreachable_redis_is_exit_2() {
    let port = TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let dir = tmpdir("unreach");
    let arena = synth(&dir, &["--seed", "3"]);
    let url = format!("redis://127.0.0.1:{port}");
    let out = Command::new(BIN)
        .args(["circle", arena.to_str().unwrap(), "--store", &url])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = Command::new(BIN)
        .args([
            "circle-robot",
            "--id",
            "r1",
            "--store",
            &url,
            "--round",
            "x",
            "--input",
        ])
        .arg(dir.join("r1.jsonl"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn redis_one_process_per_robot_with_one_killed() {
    let Some(redis) = redis() else { return };
    let url = format!("redis://127.0.0.1:{}", redis.port);
    let dir = tmpdir("procs");
    // 20 robots; circle robots 3..=5 of the first arc, point to the user's left.
    synth(
        &dir,
        &[
            "--seed",
            "21",
            "--layout",
            "20",
            "--rows",
            "1",
            "--cols",
            "3-5",
            "--command",
            "left",
        ],
    );
    let round = format!("test-{}", std::process::id());
    let robots: Vec<String> = (1..=8).map(|k| format!("r{k}")).collect();
    let mut children: Vec<(String, Child)> = Vec::new();
    for id in &robots {
        let child = Command::new(BIN)
            .args([
                "circle-robot",
                "--id",
                id,
                "--store",
                &url,
                "--round",
                &round,
                "--speed",
                "5",
                "--grace-ms",
                "100",
                "--linger",
                "4",
                "--work-time",
                "0.5",
            ])
            .arg("--input")
            .arg(dir.join(format!("{id}.jsonl")))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        children.push((id.clone(), child));
    }
    // Kill r4 (one of the circled robots) before it can report: at speed 5 the
    // circle ends after about 4 s of the time base, i.e. 0.8 s of wall time.
    std::thread::sleep(Duration::from_millis(300));
    let killed = "r4";
    let mut reports = Vec::new();
    for (id, child) in children.iter_mut() {
        if id == killed {
            assert!(
                child.try_wait().unwrap().is_none(),
                "r4 ended before it could be killed"
            );
            child.kill().unwrap();
            let _ = child.wait();
        }
    }
    for (id, mut child) in children {
        if id == killed {
            continue;
        }
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            if child.try_wait().unwrap().is_some() {
                break;
            }
            if Instant::now() > deadline {
                let _ = child.kill();
                panic!("robot {id} did not finish");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{id}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        reports.push((id, json_of(&out.stdout)));
    }
    assert_eq!(reports.len(), robots.len() - 1);
    for (id, r) in &reports {
        let d = &r["decision"];
        assert!(d.is_object(), "{id} reached no decision: {r}");
        assert_eq!(ids(&d["group"]), vec!["r3", "r5"], "{id}");
        assert_eq!(d["command"], "left", "{id}");
        let sel = d["selected"].as_bool().unwrap();
        assert_eq!(sel, id == "r3" || id == "r5", "{id}");
        let states: Vec<&str> = r["transitions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t["to"].as_str().unwrap())
            .collect();
        assert!(states.contains(&"read_command"), "{id}: {states:?}");
        if sel {
            assert!(states.contains(&"work"), "{id}: {states:?}");
        }
    }

    // Keys are namespaced per round and expire.
    let cli = |args: &[&str]| -> String {
        let out = Command::new("redis-cli")
            .args(["-h", "127.0.0.1", "-p", &redis.port.to_string()])
            .args(args)
            .output()
            .expect("redis-cli (installed with redis-server)");
        String::from_utf8_lossy(&out.stdout).to_string()
    };
    let keys = cli(&["--scan", "--pattern", &format!("gesturec:circle:{round}:*")]);
    let keys: Vec<&str> = keys.lines().filter(|l| !l.is_empty()).collect();
    for k in ["epoch", "r0:selected", "r0:command", "r0:decision"] {
        assert!(
            keys.contains(&format!("gesturec:circle:{round}:{k}").as_str()),
            "{k} missing from {keys:?}"
        );
    }
    for k in &keys {
        let ttl: i64 = cli(&["TTL", k]).trim().parse().unwrap();
        assert!(ttl > 0 && ttl <= 600, "{k} ttl {ttl}");
    }
    let sel = cli(&["HGETALL", &format!("gesturec:circle:{round}:r0:selected")]);
    assert!(!sel.contains("\"r4\""), "the killed robot posted: {sel}");

    // The same arena decided in one process against the Redis store.
    let arena = dir.join("arena.json");
    let out = Command::new(BIN)
        .args([
            "circle",
            arena.to_str().unwrap(),
            "--store",
            &url,
            "--round",
            &format!("{round}-batch"),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json_of(&out.stdout);
    assert_eq!(ids(&v["selected"]), vec!["r3", "r4", "r5"]);
    assert_eq!(v["command"], "left");
    drop(redis);
}
