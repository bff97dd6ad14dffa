//! The Redis side of the circle subcommands through this crate's own binary
//! (`gesturec-circle`, the same `cli::run` as `gesturec`): a fleet round of
//! many robots in one process with a robot killed mid-round, forged records
//! refused, store errors coded and named (WRONGTYPE, an epoch key holding
//! text, a password never shown), and a server that dies mid-round giving a
//! partial report.
//!
//! Needs `redis-server` on PATH (`tests/support/redis_server.rs`, shared with
//! gesturec-cli's `circle_redis` tests). Without it these tests are SKIPPED
//! with a loud message, except when `CI=true`, where they fail.

use serde_json::Value;
use std::process::{Command, Stdio};
use std::time::Duration;

const BIN: &str = env!("CARGO_BIN_EXE_gesturec-circle");

#[path = "support/redis_server.rs"]
mod redis_server;
use redis_server::RedisServer;

fn server() -> Option<RedisServer> {
    redis_server::start("the Redis tests of gesturec-circle")
}

fn conn(r: &RedisServer) -> redis::Connection {
    redis::Client::open(r.url())
        .unwrap()
        .get_connection()
        .unwrap()
}

fn tmpdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!(
        "gesturec-circle-redis-{}-{}",
        name,
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json_of(out: &[u8]) -> Value {
    serde_json::from_slice(out)
        .unwrap_or_else(|e| panic!("bad JSON ({e}): {}", String::from_utf8_lossy(out)))
}

#[test]
fn fleet_round_with_a_killed_robot() {
    let Some(r) = server() else { return };
    // 50 robots (2 arcs of 25); the block circled is r11-r14 and r36-r39.
    // r12 dies after the circle (its record stays), r37 before it.
    let out = Command::new(BIN)
        .args([
            "circle-fleet",
            "--robots",
            "50",
            "--store",
            &r.url(),
            "--speed",
            "4",
            "--kill",
            "r12@6.5",
            "--kill",
            "r37@2.0",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json_of(&out.stdout);
    assert_eq!(v["decided"], 48, "{v}");
    assert_eq!(v["agreed"], true);
    assert_eq!(v["same_as_in_process"], true, "{v}");
    assert_eq!(v["correct"]["command"], true, "{v}");
    assert_eq!(v["correct"]["group"], true, "{v}");
    let sel: Vec<&str> = v["selected"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    assert!(sel.contains(&"r12") && !sel.contains(&"r37"), "{sel:?}");
    assert!(v["timing"]["last_frame_to_all_ms"].is_number());
}

#[test]
fn forged_records_are_refused_and_store_errors_are_named() {
    let Some(r) = server() else { return };
    let dir = tmpdir("forged");
    let arena = dir.join("arena.json");
    let st = Command::new(BIN)
        .args(["circle-synth", "--seed", "4", "--cols", "2-3", "-o"])
        .arg(&arena)
        .status()
        .unwrap();
    assert!(st.success());
    let mut c = conn(&r);
    // A forged "selected" record from a robot that is not in the roster.
    let _: () = redis::cmd("HSET")
        .arg("gesturec:circle:forged:r0:selected")
        .arg("evil")
        .arg(r#"{"robot":"evil","selected":true,"t":-1e308}"#)
        .query(&mut c)
        .unwrap();
    let out = Command::new(BIN)
        .args(["circle"])
        .arg(&arena)
        .args(["--store", &r.url(), "--round", "forged"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json_of(&out.stdout);
    assert_eq!(v["selected"], serde_json::json!(["r2", "r3"]), "{v}");
    let refused = v["refused_records"].as_array().unwrap();
    assert!(refused.iter().any(|x| x["robot"] == "evil"), "{refused:?}");

    // WRONGTYPE: the key of the selections holds a string.
    let _: () = redis::cmd("SET")
        .arg("gesturec:circle:wrong:r0:selected")
        .arg("hello")
        .query(&mut c)
        .unwrap();
    let out = Command::new(BIN)
        .args(["circle"])
        .arg(&arena)
        .args(["--store", &r.url(), "--round", "wrong"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("C0207") && err.contains("gesturec:circle:wrong:r0:selected"),
        "{err}"
    );

    // The epoch key holds text.
    let _: () = redis::cmd("SET")
        .arg("gesturec:circle:ep:epoch")
        .arg("soon")
        .query(&mut c)
        .unwrap();
    let out = Command::new(BIN)
        .args([
            "circle-robot",
            "--id",
            "r1",
            "--round",
            "ep",
            "--store",
            &r.url(),
        ])
        .args(["--input", "-"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("C0208") && err.contains("gesturec:circle:ep:epoch"),
        "{err}"
    );

    // A wrong password is reported without the password.
    let url = format!("redis://:hunter2@127.0.0.1:{}", r.port);
    let out = Command::new(BIN)
        .args(["circle"])
        .arg(&arena)
        .args(["--store", &url])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("C020") && !err.contains("hunter2"), "{err}");
}

#[test]
fn server_dying_mid_round_gives_a_partial_report() {
    let Some(r) = server() else { return };
    let url = r.url();
    let child = Command::new(BIN)
        .args([
            "circle-fleet",
            "--robots",
            "8",
            "--store",
            &url,
            "--speed",
            "2",
            "--timeout-ms",
            "500",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    drop(r); // kills the server
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json_of(&out.stdout);
    let e = v["store_error"].as_str().unwrap_or_default();
    assert!(e.contains("C020"), "{v}");
    assert_eq!(v["robots"], 8);
}
