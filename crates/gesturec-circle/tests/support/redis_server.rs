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
    let server = RedisServer { child, port };
    let deadline = Instant::now() + Duration::from_secs(10);
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(
            Instant::now() < deadline,
            "redis-server did not start on port {port}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    Some(server)
}
