//! A private `redis-server` for the tests that need one: the one
//! implementation shared by `gesturec-circle`'s `tests/redis_cli.rs` and
//! `gesturec-cli`'s `tests/cli/circle_redis.rs` (each includes this file with
//! `#[path]`; it uses only std, so it needs no dev-dependency of its own).
//!
//! The rule: without `redis-server` on PATH a test that needs it is SKIPPED
//! with a loud message, except under `CI=true`, where it fails;
//! `GESTUREC_SKIP_REDIS=1` also skips (not under CI).
#![allow(dead_code)]

use std::net::TcpListener;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A running server on a free loopback port, killed when dropped.
pub struct RedisServer {
    child: Child,
    pub port: u16,
}

impl Drop for RedisServer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl RedisServer {
    pub fn url(&self) -> String {
        format!("redis://127.0.0.1:{}", self.port)
    }

    /// Kill the server now (a store that dies mid-round).
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Start a server for `what` (named in the skip message), or None when the
/// test is skipped: no `redis-server` on PATH (loud message; a panic under
/// `CI=true`) or `GESTUREC_SKIP_REDIS=1` (not under CI).
pub fn start(what: &str) -> Option<RedisServer> {
    let ci = std::env::var("CI").as_deref() == Ok("true");
    if !ci && std::env::var("GESTUREC_SKIP_REDIS").as_deref() == Ok("1") {
        eprintln!("\n*** SKIPPED: GESTUREC_SKIP_REDIS=1, {what} did not run ***\n");
        return None;
    }
    let found = Command::new("redis-server")
        .arg("--version")
        .stdout(Stdio::null())
        .status();
    if !matches!(found, Ok(s) if s.success()) {
        if ci {
            panic!(
                "CI=true but redis-server is not on PATH, so {what} cannot run: \
                 install it (apt-get install -y redis-server)"
            );
        }
        eprintln!(
            "\n*** SKIPPED: redis-server is not on PATH, {what} did not run \
             (apt-get install -y redis-server; with CI=true it fails instead) ***\n"
        );
        return None;
    }
    // One start at a time in this test process: a port is picked only while no other test
    // is between picking its port and its server listening on it, so two tests never get
    // the same port (when they did, the second server failed to bind, the second test
    // talked to the first one's server, and a test that kills its server killed both).
    static STARTING: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one = STARTING.lock().unwrap_or_else(|e| e.into_inner());
    for _attempt in 0..5 {
        let port = TcpListener::bind("127.0.0.1:0")
            .expect("a free loopback port")
            .local_addr()
            .expect("its address")
            .port();
        let child = Command::new("redis-server")
            .args(["--port", &port.to_string(), "--bind", "127.0.0.1"])
            .args(["--save", "", "--appendonly", "no"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn redis-server");
        let mut server = RedisServer { child, port };
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            if let Some(pid) = server_pid(port) {
                if pid == server.child.id() {
                    return Some(server);
                }
                // Another process's server on this port (ours could not bind it): retry.
                break;
            }
            if matches!(server.child.try_wait(), Ok(Some(_))) {
                break;
            }
            assert!(
                Instant::now() < deadline,
                "redis-server did not start on port {port}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        server.kill();
    }
    panic!("redis-server did not start on a free port in 5 attempts");
}

/// The process id of the Redis server listening on `port` (`INFO server`), if one answers.
fn server_pid(port: u16) -> Option<u32> {
    use std::io::{Read, Write};
    let mut s = std::net::TcpStream::connect(("127.0.0.1", port)).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(2))).ok()?;
    s.write_all(b"INFO server\r\n").ok()?;
    let mut got = Vec::new();
    let mut buf = [0u8; 4096];
    while !String::from_utf8_lossy(&got).contains("process_id:") || !got.ends_with(b"\r\n") {
        let n = s.read(&mut buf).ok()?;
        if n == 0 {
            break;
        }
        got.extend_from_slice(&buf[..n]);
        if got.len() > 1 << 16 {
            break;
        }
    }
    let text = String::from_utf8_lossy(&got);
    let line = text.lines().find(|l| l.starts_with("process_id:"))?;
    line["process_id:".len()..].trim().parse().ok()
}
