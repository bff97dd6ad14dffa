//! Headless Chromium through its WebDriver (chromedriver), for the browser tests.
//!
//! `Browser::start` finds `/usr/bin/chromium` and `/usr/bin/chromedriver` (or
//! `CHROMIUM` / `CHROMEDRIVER`); when they are missing the test is skipped
//! loudly, except under `CI=true`, where it fails (`.ci/run` installs them).
//! Every browser gets a fresh profile directory; screenshots go under
//! `target/tmp/screenshots/`.

use fantoccini::wd::WebDriverCompatibleCommand;
use fantoccini::{Client, ClientBuilder};
use serde_json::{json, Value};
use std::net::TcpListener;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Chromium's flags for running headless as root in a container, without any network of its own.
pub const HEADLESS: &[&str] = &[
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
    "--window-size=1280,1000",
];

fn find(var: &str, default: &str) -> Option<PathBuf> {
    let p = std::env::var_os(var)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(default));
    p.is_file().then_some(p)
}

pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

pub struct Browser {
    pub client: Client,
    driver: Child,
    _profile: TempDir,
}

struct TempDir(PathBuf);

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// `POST /session/{id}/se/log {"type":"browser"}`: the console messages since the last call.
#[derive(Debug)]
struct BrowserLog;

impl WebDriverCompatibleCommand for BrowserLog {
    fn endpoint(
        &self,
        base: &url::Url,
        session: Option<&str>,
    ) -> Result<url::Url, url::ParseError> {
        base.join(&format!("session/{}/se/log", session.unwrap_or("")))
    }
    fn method_and_body(&self, _url: &url::Url) -> (http::Method, Option<String>) {
        (
            http::Method::POST,
            Some(r#"{"type":"browser"}"#.to_string()),
        )
    }
}

impl Browser {
    /// Starts chromedriver and a headless Chromium with `extra` flags, or
    /// returns None (after saying so on stderr) when they are not installed
    /// and this is not CI.
    pub async fn start(test: &str, extra: &[&str]) -> Option<Browser> {
        let (chromium, driver) = match (
            find("CHROMIUM", "/usr/bin/chromium"),
            find("CHROMEDRIVER", "/usr/bin/chromedriver"),
        ) {
            (Some(c), Some(d)) => (c, d),
            _ => {
                if std::env::var("CI").as_deref() == Ok("true") {
                    panic!("{test}: chromium and chromium-driver must be installed in CI (apt-get install -y chromium chromium-driver)");
                }
                // Straight to the process's stderr: the test harness does not capture this.
                use std::io::Write as _;
                let _ = writeln!(
                    std::io::stderr(),
                    "SKIPPED {test}: needs /usr/bin/chromium and /usr/bin/chromedriver (apt-get install -y chromium chromium-driver)"
                );
                return None;
            }
        };
        let port = free_port();
        let child = Command::new(&driver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver starts");
        let profile =
            std::env::temp_dir().join(format!("gesturec-chromium-{}-{port}", std::process::id()));
        let _ = std::fs::remove_dir_all(&profile);
        std::fs::create_dir_all(&profile).expect("profile dir");
        let mut args: Vec<String> = HEADLESS.iter().map(|s| s.to_string()).collect();
        args.push(format!("--user-data-dir={}", profile.display()));
        args.extend(extra.iter().map(|s| s.to_string()));
        let caps = json!({
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": chromium, "args": args},
            "goog:loggingPrefs": {"browser": "ALL"},
        });
        let caps = match caps {
            Value::Object(m) => m,
            _ => unreachable!(),
        };
        let url = format!("http://127.0.0.1:{port}");
        let deadline = Instant::now() + Duration::from_secs(20);
        let client = loop {
            let mut b =
                ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new());
            match b.capabilities(caps.clone()).connect(&url).await {
                Ok(c) => break c,
                Err(e) if Instant::now() < deadline => {
                    let _ = e;
                    tokio::time::sleep(Duration::from_millis(100)).await;
                }
                Err(e) => panic!("{test}: cannot start Chromium through chromedriver: {e}"),
            }
        };
        Some(Browser {
            client,
            driver: child,
            _profile: TempDir(profile),
        })
    }

    /// The console messages logged since the last call: (level, message).
    pub async fn console(&self) -> Vec<(String, String)> {
        let v = self
            .client
            .issue_cmd(BrowserLog)
            .await
            .expect("browser log");
        v.as_array()
            .map(|a| {
                a.iter()
                    .map(|e| {
                        (
                            e["level"].as_str().unwrap_or("").to_string(),
                            e["message"].as_str().unwrap_or("").to_string(),
                        )
                    })
                    .collect()
            })
            .unwrap_or_default()
    }

    /// Saves a PNG of the window under `target/tmp/screenshots/NAME.png` and returns its path.
    pub async fn screenshot(&self, name: &str) -> PathBuf {
        let png = self.client.screenshot().await.expect("screenshot");
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("screenshots");
        std::fs::create_dir_all(&dir).expect("screenshot dir");
        let p = dir.join(format!("{name}.png"));
        std::fs::write(&p, png).expect("write screenshot");
        p
    }

    /// Runs `script` (a function body returning a value) in the page.
    pub async fn js(&self, script: &str) -> Value {
        self.client
            .execute(script, vec![])
            .await
            .unwrap_or_else(|e| panic!("script failed: {e}\n{script}"))
    }

    /// Waits until `script` returns something truthy (true, a non-empty string, a non-zero number).
    pub async fn wait_for(&self, what: &str, script: &str, timeout: Duration) -> Value {
        let deadline = Instant::now() + timeout;
        loop {
            let v = self.js(script).await;
            let ok = match &v {
                Value::Bool(b) => *b,
                Value::String(s) => !s.is_empty(),
                Value::Number(n) => n.as_f64().unwrap_or(0.0) != 0.0,
                Value::Null => false,
                _ => true,
            };
            if ok {
                return v;
            }
            if Instant::now() > deadline {
                let _ = self
                    .screenshot(&format!("timeout-{}", what.replace(' ', "_")))
                    .await;
                panic!("timed out waiting for {what} (last value {v})");
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    pub async fn close(mut self) {
        let _ = self.client.clone().close().await;
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.driver.kill();
        let _ = self.driver.wait();
        // A test that failed before `close` leaves Chromium running without its driver
        // (its GPU process spinning under SwiftShader): end every process started with
        // this browser's own profile directory.
        kill_processes_with_arg(&format!("--user-data-dir={}", self._profile.0.display()));
    }
}

/// Sends SIGKILL to every process of this user whose command line has `arg` (Linux `/proc`;
/// elsewhere nothing).
fn kill_processes_with_arg(arg: &str) {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return;
    };
    let me = std::process::id().to_string();
    for e in dir.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if name == me || !name.bytes().all(|b| b.is_ascii_digit()) {
            continue;
        }
        let Ok(cmd) = std::fs::read(e.path().join("cmdline")) else {
            continue;
        };
        if cmd.split(|&b| b == 0).any(|a| a == arg.as_bytes()) {
            let _ = Command::new("kill")
                .args(["-9", &name])
                .stderr(Stdio::null())
                .status();
        }
    }
}

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The `gesturec` binary: `GESTUREC_BIN`, else `target/debug/gesturec` of this
/// workspace (`cargo test --workspace` builds it before any test runs).
pub fn gesturec_bin() -> PathBuf {
    if let Some(p) = std::env::var_os("GESTUREC_BIN") {
        return PathBuf::from(p);
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo().join("target"));
    let p = target.join("debug").join("gesturec");
    assert!(
        p.is_file(),
        "{} is missing: build it first (cargo build -p gesturec-cli) or set GESTUREC_BIN",
        p.display()
    );
    p
}

/// Runs `gesturec ARGS` in the repository root; panics unless it exits 0; returns stdout.
pub fn gesturec(args: &[&str]) -> String {
    let out = Command::new(gesturec_bin())
        .args(args)
        .current_dir(repo())
        .output()
        .expect("gesturec runs");
    assert!(
        out.status.success(),
        "gesturec {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8 output")
}
