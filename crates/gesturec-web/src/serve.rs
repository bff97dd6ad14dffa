//! `gesturec serve`: the live teaching monitor, an HTTP + WebSocket server.
//!
//! Takes: a scene, the pipeline options, optionally a recorded session to
//! replay at real time × speed; browsers connecting to `/` and `/ws`.
//! Gives: one page whose assets are built into the binary (`web/`, and the
//! vendored MediaPipe Hands files under `/mediapipe/`), and per WebSocket
//! connection its own teaching session: the library's live events
//! (`gesturec::live::Event`, `docs/live.md`) plus the monitor's own
//! (`hello`, `frame`, `ray`, `artifacts`, `error`; `docs/monitor.md`).
//! Must never: hold compiler logic (the live compiler is the library's),
//! let one client's bad input end its connection or touch another's session,
//! or keep working for a client that has gone.
//!
//! Each connection runs its session on a thread of its own (the classifier is
//! synchronous): inbound messages reach it through a bounded queue, events
//! leave through another; when the socket closes both queues close and the
//! thread ends.

use crate::svg::{self, esc, TopView};
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path as UrlPath, State};
use axum::http::{header, StatusCode};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use gesturec::diagnostics::Diagnostic;
use gesturec::hands::landmarks::{Frame, FrameKind, INDEX_DIP, INDEX_MCP};
use gesturec::hands::pipeline::PipelineOptions;
use gesturec::hands::session::aspect::AspectProbe;
use gesturec::hands::session::{SessionOptions, SessionReader};
use gesturec::language::token::{Payload, Span, Terminal, Token};
use gesturec::live::{Event, Live, LiveOptions};
use gesturec::world::scene::Scene;
use serde_json::{json, Value};
use std::io::BufReader;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, TrySendError};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The largest inbound message handled (one session line's cap); larger ones get an `error` event.
pub const MAX_MESSAGE: usize = 1 << 20;
/// Messages larger than this end the connection (the WebSocket layer's own limit).
pub const HARD_MAX_MESSAGE: usize = 16 << 20;
/// Inbound messages queued for a session before more are refused with an `error` event.
pub const INBOUND_QUEUE: usize = 256;
/// Teaching sessions at once; further connections get an `error` event and are closed.
pub const MAX_SESSIONS: usize = 32;
/// Least time between two `frame` events (hand landmarks for drawing), seconds.
pub const FRAME_EVENT_INTERVAL: f64 = 1.0 / 30.0;

/// What the server serves.
#[derive(Clone, Debug)]
pub struct ServeConfig {
    pub scene: Scene,
    pub scene_name: String,
    /// A recorded session every connection replays from its start.
    pub replay: Option<PathBuf>,
    /// Replay speed: 1 is real time.
    pub speed: f64,
    pub pipeline: PipelineOptions,
    /// The pose model (ONNX); None: the built-in one.
    pub model: Option<PathBuf>,
    /// The MediaPipe Hands landmark model the page runs on the camera.
    pub landmark_model: LandmarkModel,
}

/// Which of MediaPipe Hands' two landmark models (its `modelComplexity`) the page runs; both
/// are served under `/mediapipe/`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LandmarkModel {
    /// [`LandmarkModel::Full`], unless the page finds WebGL rendered in software
    /// (SwiftShader, llvmpipe: no GPU), where the full model takes seconds a frame; the page
    /// then runs [`LandmarkModel::Lite`] and says so.
    Auto,
    /// `hand_landmark_full.tflite`, `modelComplexity: 1`: MediaPipe's default, and the model the
    /// real-hand figures are measured with (docs/model.md).
    Full,
    /// `hand_landmark_lite.tflite`, `modelComplexity: 0`: smaller and faster (2.1 MB against
    /// 5.5 MB); its image depth runs about 1.5× the full model's (docs/monitor.md).
    Lite,
}

impl LandmarkModel {
    /// MediaPipe Hands' `modelComplexity` option for this model (auto: the full model's, 1).
    pub fn complexity(self) -> u8 {
        match self {
            LandmarkModel::Auto | LandmarkModel::Full => 1,
            LandmarkModel::Lite => 0,
        }
    }

    /// The name `/api/config` gives the page.
    pub fn name(self) -> &'static str {
        match self {
            LandmarkModel::Auto => "auto",
            LandmarkModel::Full => "full",
            LandmarkModel::Lite => "lite",
        }
    }
}

struct AppState {
    cfg: ServeConfig,
    sessions: AtomicUsize,
    next_id: AtomicUsize,
}

/// The page and its assets, built into the binary.
const INDEX: &str = include_str!("../web/index.html");
const APP_JS: &str = include_str!("../web/app.js");
const STYLE: &str = include_str!("../web/style.css");

/// The vendored `@mediapipe/hands` files (Apache-2.0, `web/mediapipe/LICENSE`).
const MEDIAPIPE: &[(&str, &str, &[u8])] = &[
    (
        "hands.js",
        "text/javascript",
        include_bytes!("../web/mediapipe/hands.js"),
    ),
    (
        "hands.binarypb",
        "application/octet-stream",
        include_bytes!("../web/mediapipe/hands.binarypb"),
    ),
    (
        "hands_solution_packed_assets.data",
        "application/octet-stream",
        include_bytes!("../web/mediapipe/hands_solution_packed_assets.data"),
    ),
    (
        "hands_solution_packed_assets_loader.js",
        "text/javascript",
        include_bytes!("../web/mediapipe/hands_solution_packed_assets_loader.js"),
    ),
    (
        "hands_solution_simd_wasm_bin.js",
        "text/javascript",
        include_bytes!("../web/mediapipe/hands_solution_simd_wasm_bin.js"),
    ),
    (
        "hands_solution_simd_wasm_bin.wasm",
        "application/wasm",
        include_bytes!("../web/mediapipe/hands_solution_simd_wasm_bin.wasm"),
    ),
    (
        "hands_solution_simd_wasm_bin.data",
        "application/octet-stream",
        include_bytes!("../web/mediapipe/hands_solution_simd_wasm_bin.data"),
    ),
    (
        "hand_landmark_full.tflite",
        "application/octet-stream",
        include_bytes!("../web/mediapipe/hand_landmark_full.tflite"),
    ),
    (
        "hand_landmark_lite.tflite",
        "application/octet-stream",
        include_bytes!("../web/mediapipe/hand_landmark_lite.tflite"),
    ),
    (
        "LICENSE",
        "text/plain; charset=utf-8",
        include_bytes!("../web/mediapipe/LICENSE"),
    ),
];

/// The router: `/`, `/app.js`, `/style.css`, `/api/config`, `/mediapipe/FILE`, `/ws`.
pub fn router(cfg: ServeConfig) -> Router {
    let state = Arc::new(AppState {
        cfg,
        sessions: AtomicUsize::new(0),
        next_id: AtomicUsize::new(1),
    });
    Router::new()
        .route("/", get(|| async { Html(INDEX) }))
        .route(
            "/app.js",
            get(|| async {
                (
                    [(header::CONTENT_TYPE, "text/javascript; charset=utf-8")],
                    APP_JS,
                )
            }),
        )
        .route(
            "/style.css",
            get(|| async { ([(header::CONTENT_TYPE, "text/css; charset=utf-8")], STYLE) }),
        )
        .route("/api/config", get(config))
        .route("/mediapipe/{file}", get(mediapipe))
        .route("/ws", get(ws))
        .with_state(state)
}

async fn config(State(st): State<Arc<AppState>>) -> Response {
    let cfg = &st.cfg;
    let body = json!({
        "scene": cfg.scene,
        "scene_name": cfg.scene_name,
        "scene_svg": svg::top_view(&cfg.scene, &TopView::default(), "scene"),
        "replay": cfg.replay.as_ref().map(|p| p.display().to_string()),
        "speed": cfg.speed,
        "dwell": cfg.pipeline.dwell.dwell,
        "max_message": MAX_MESSAGE,
        "landmark_model": {
            "name": cfg.landmark_model.name(),
            "model_complexity": cfg.landmark_model.complexity(),
        },
    });
    (
        [(header::CONTENT_TYPE, "application/json")],
        body.to_string(),
    )
        .into_response()
}

async fn mediapipe(UrlPath(file): UrlPath<String>) -> Response {
    match MEDIAPIPE.iter().find(|(name, _, _)| *name == file) {
        Some((_, mime, bytes)) => (
            [
                (header::CONTENT_TYPE, *mime),
                (header::CACHE_CONTROL, "max-age=86400"),
            ],
            *bytes,
        )
            .into_response(),
        None => (
            StatusCode::NOT_FOUND,
            format!("no such MediaPipe file: {}", esc(&file)),
        )
            .into_response(),
    }
}

async fn ws(State(st): State<Arc<AppState>>, up: WebSocketUpgrade) -> Response {
    up.max_message_size(HARD_MAX_MESSAGE)
        .max_frame_size(HARD_MAX_MESSAGE)
        .on_upgrade(move |socket| connection(st, socket))
}

/// What reaches a session's thread.
enum Inbound {
    /// A landmark line: a gesturec-session header or frame, or a MediaPipe result.
    Line(String),
    Undo,
    Reset,
    End,
    /// Start the replay again from the beginning (with a fresh teaching session).
    Replay,
}

fn error_event(message: impl Into<String>, diagnostics: &[Diagnostic]) -> String {
    json!({"event": "error", "message": message.into(), "diagnostics": diagnostics}).to_string()
}

/// Checks one inbound text message; Err is the `error` event to send back.
fn inbound(text: &str) -> Result<Inbound, String> {
    if text.len() > MAX_MESSAGE {
        return Err(error_event(
            format!(
                "message of {} bytes refused: the limit is {MAX_MESSAGE} bytes",
                text.len()
            ),
            &[],
        ));
    }
    let v: Value =
        serde_json::from_str(text).map_err(|e| error_event(format!("not JSON: {e}"), &[]))?;
    let Some(obj) = v.as_object() else {
        return Err(error_event("a message must be a JSON object", &[]));
    };
    match obj.get("control") {
        None => Ok(Inbound::Line(text.to_string())),
        Some(Value::String(c)) => match c.as_str() {
            "undo" => Ok(Inbound::Undo),
            "reset" => Ok(Inbound::Reset),
            "end" => Ok(Inbound::End),
            "replay" => Ok(Inbound::Replay),
            other => Err(error_event(
                format!(
                    "unknown control `{}`: use undo, reset, end or replay",
                    other
                ),
                &[],
            )),
        },
        Some(_) => Err(error_event("`control` must be a string", &[])),
    }
}

async fn connection(st: Arc<AppState>, mut socket: WebSocket) {
    if st.sessions.fetch_add(1, Ordering::SeqCst) >= MAX_SESSIONS {
        st.sessions.fetch_sub(1, Ordering::SeqCst);
        let _ = socket
            .send(Message::Text(
                error_event(
                    format!("too many teaching sessions (at most {MAX_SESSIONS})"),
                    &[],
                )
                .into(),
            ))
            .await;
        return;
    }
    let id = st.next_id.fetch_add(1, Ordering::SeqCst);
    let (in_tx, in_rx) = std::sync::mpsc::sync_channel::<Inbound>(INBOUND_QUEUE);
    let (out_tx, mut out_rx) = tokio::sync::mpsc::channel::<String>(1024);
    let cfg = st.cfg.clone();
    let worker = std::thread::Builder::new()
        .name(format!("teach-{id}"))
        .spawn(move || session(id, cfg, in_rx, out_tx));
    if worker.is_err() {
        st.sessions.fetch_sub(1, Ordering::SeqCst);
        let _ = socket
            .send(Message::Text(
                error_event("cannot start a teaching session", &[]).into(),
            ))
            .await;
        return;
    }
    loop {
        tokio::select! {
            out = out_rx.recv() => match out {
                Some(text) => if socket.send(Message::Text(text.into())).await.is_err() { break },
                None => break,
            },
            msg = socket.recv() => match msg {
                Some(Ok(Message::Text(t))) => {
                    let reply = match inbound(t.as_str()) {
                        Ok(m) => match in_tx.try_send(m) {
                            Ok(()) => None,
                            Err(TrySendError::Full(_)) => Some(error_event("too many messages at once: this one was dropped", &[])),
                            Err(TrySendError::Disconnected(_)) => break,
                        },
                        Err(e) => Some(e),
                    };
                    if let Some(r) = reply {
                        if socket.send(Message::Text(r.into())).await.is_err() { break }
                    }
                }
                Some(Ok(Message::Binary(_))) => {
                    if socket.send(Message::Text(error_event("binary messages are not understood: send JSON text", &[]).into())).await.is_err() { break }
                }
                Some(Ok(_)) => {} // ping, pong: answered by the WebSocket layer
                Some(Err(_)) | None => break,
            },
        }
    }
    // Dropping the queues ends the session's thread.
    drop(in_tx);
    drop(out_rx);
    st.sessions.fetch_sub(1, Ordering::SeqCst);
}

/// Pushed landmark lines → frames, one line at a time, through the library's
/// session reader (so every format and check of `docs/session.md` applies).
#[derive(Default)]
struct Pushed {
    /// The gesturec-session header line, once sent.
    header: Option<String>,
    /// The image size that header gives (or `--image-size`), for MediaPipe lines too.
    header_size: Option<(f64, f64)>,
    /// The first MediaPipe timestamp, ms.
    first_ms: Option<f64>,
    last_t: Option<f64>,
    frames: u64,
    /// The warnings of accepted lines already sent (code and message), so that one
    /// ignored field is said once, not on every line; at most [`MAX_SAID`].
    said: std::collections::BTreeSet<(&'static str, String)>,
    /// MediaPipe lines pushed with no calibration: what their world landmarks say about
    /// the image size (W0215, as the session reader says it for a file), across lines.
    probe: AspectProbe,
}

/// Distinct warnings of accepted pushed lines sent per session.
const MAX_SAID: usize = 64;

impl Pushed {
    /// Ok(None): a header was taken; Ok(Some(frame, its warnings not sent before)); Err: the
    /// `error` event.
    fn line(
        &mut self,
        line: &str,
        opts: &SessionOptions,
    ) -> Result<Option<(Frame, Vec<Diagnostic>)>, String> {
        let v: Value =
            serde_json::from_str(line).map_err(|e| error_event(format!("not JSON: {e}"), &[]))?;
        if v.get("format").is_some() {
            let r = SessionReader::open(line.as_bytes(), "header", opts);
            return match r {
                Ok(r) => {
                    // Its image size (or --image-size, which overrides it) also applies to
                    // MediaPipe lines pushed after it, which carry none.
                    self.header_size = r.header().image_size;
                    self.header = Some(line.to_string());
                    self.first_ms = None;
                    self.last_t = None;
                    Ok(None)
                }
                Err(e) => Err(error_event("invalid session header", &e.diagnostics())),
            };
        }
        let ms = v
            .get("timestampMs")
            .or_else(|| v.get("timestamp_ms"))
            .and_then(Value::as_f64);
        let text = match (&self.header, ms) {
            (_, Some(_)) => line.to_string(),
            (Some(h), None) => format!("{h}\n{line}"),
            (None, None) => {
                return Err(error_event(
                    "a frame before any header: send {\"format\":\"gesturec-session\",\"version\":1,\"frame\":\"image\"} first, or MediaPipe results with timestampMs",
                    &[],
                ))
            }
        };
        let with_size;
        let opts = match (ms, self.header_size) {
            (Some(_), Some(size)) if opts.calibration.is_none() => {
                with_size = SessionOptions {
                    image_size: Some(size),
                    ..opts.clone()
                };
                &with_size
            }
            _ => opts,
        };
        let mut reader = SessionReader::open(text.as_bytes(), "message", opts)
            .map_err(|e| error_event("landmark message rejected", &e.diagnostics()))?;
        let frame = reader.next_frame();
        let diags = match reader.finish() {
            Ok((_, d)) => d.0,
            Err(e) => e.diagnostics(),
        };
        let Some(mut frame) = frame else {
            return Err(error_event("landmark message skipped", &diags));
        };
        if let Some(ms) = ms {
            let first = *self.first_ms.get_or_insert(ms);
            frame.t = (ms - first) / 1000.0;
        }
        if let Some(last) = self.last_t {
            if frame.t < last {
                return Err(error_event(
                    format!(
                        "time going backwards ({:.3} s after {last:.3} s): frame skipped",
                        frame.t
                    ),
                    &[],
                ));
            }
        }
        self.last_t = Some(frame.t);
        frame.index = self.frames;
        self.frames += 1;
        let mut news = Vec::new();
        if ms.is_some() && opts.calibration.is_none() && self.probe.wants() {
            let span = Span::Session {
                frame_start: frame.index,
                frame_end: frame.index,
                t_start: frame.t,
                t_end: frame.t,
            };
            let at = format!("pushed frame {}", frame.index);
            if let Some(d) = self
                .probe
                .feed(line.as_bytes())
                .and_then(|v| v.warning(opts.image_size, &at, span))
            {
                news.push(d);
            }
        }
        for d in diags {
            if self.said.len() < MAX_SAID && self.said.insert((d.code, d.message.clone())) {
                news.push(d);
            }
        }
        Ok(Some((frame, news)))
    }
}

/// A replay in progress.
struct Replay {
    reader: SessionReader<BufReader<std::fs::File>>,
    next: Option<Frame>,
    /// What the reader said while reading up to `next` (the lines before it): sent when
    /// `next` is due, so a skipped line is said where it is in the recording.
    said: Vec<Diagnostic>,
    start: Instant,
    t0: Option<f64>,
}

struct Session {
    cfg: ServeConfig,
    live: Live,
    out: tokio::sync::mpsc::Sender<String>,
    last_frame_event: Option<f64>,
    /// Whether the page has been told the current frame kind.
    kind: Option<FrameKind>,
}

impl Session {
    fn send(&self, text: String) -> bool {
        self.out.blocking_send(text).is_ok()
    }

    fn events(&mut self, events: Vec<Event>) -> bool {
        for e in events {
            if !self.send(e.to_json()) {
                return false;
            }
            if !self.extra(&e) {
                return false;
            }
        }
        true
    }

    /// The monitor's own events that follow a live event: the ray of a pointing
    /// token, and with a complete checked program its BT XML and simulated run.
    fn extra(&mut self, e: &Event) -> bool {
        let scene = &self.cfg.scene;
        match e {
            Event::Token(t) => {
                if let Some(m) = token_ray(scene, &t.token) {
                    return self.send(json!({"event": "ray", "index": t.index, "from": m.from, "to": m.to, "hit": m.hit}).to_string());
                }
                true
            }
            Event::Resolved(r) => {
                let Some(ir) = r.ir.as_ref().filter(|_| r.complete && r.ok) else {
                    return true;
                };
                let bt = gesturec::emit::bt::emit(ir, &Default::default());
                let mut view = TopView::default();
                crate::report::marks(&ir.program, &mut Default::default(), &mut view);
                let (trace, sim_diags) = match gesturec::simulate::run(
                    ir,
                    scene,
                    &gesturec::simulate::SimOptions::default(),
                ) {
                    Ok(run) => (run.trace, vec![]),
                    Err(ds) => (vec![], ds.0),
                };
                let moves: Vec<Value> = view
                    .moves
                    .iter()
                    .map(|m| json!({"from": m.from, "to": m.to, "label": m.label}))
                    .collect();
                let groups: Vec<Value> = view
                    .groups
                    .iter()
                    .map(|g| json!({"palm": g.palm, "members": g.members, "label": g.label}))
                    .collect();
                self.send(
                    json!({"event": "artifacts", "ir": ir.to_json(), "bt": bt, "moves": moves, "groups": groups,
                           "trace": trace, "simulation_diagnostics": sim_diags})
                    .to_string(),
                )
            }
            _ => true,
        }
    }

    /// The hands of a frame for drawing (at most one `frame` event per interval), each with its current ray.
    fn frame_event(&mut self, frame: &Frame) -> bool {
        if self.kind != Some(frame.kind) {
            self.kind = Some(frame.kind);
            self.last_frame_event = None;
        }
        if let Some(last) = self.last_frame_event {
            if frame.t - last < FRAME_EVENT_INTERVAL - 1e-9 && frame.t >= last {
                return true;
            }
        }
        self.last_frame_event = Some(frame.t);
        let hands: Vec<Value> = frame
            .hands
            .iter()
            .map(|h| {
                let lm: Vec<[f64; 3]> = h.landmarks.to_vec();
                let ray = match frame.kind {
                    FrameKind::Workspace => {
                        let (o, p) = (lm[INDEX_MCP], lm[INDEX_DIP]);
                        svg::ray_mark(
                            &self.cfg.scene,
                            o,
                            [p[0] - o[0], p[1] - o[1], p[2] - o[2]],
                            String::new(),
                        )
                        .map(|m| json!({"from": m.from, "to": m.to, "hit": m.hit}))
                    }
                    FrameKind::Image => None,
                };
                json!({"landmarks": lm, "ray": ray})
            })
            .collect();
        let kind = match frame.kind {
            FrameKind::Workspace => "workspace",
            FrameKind::Image => "image",
        };
        self.send(json!({"event": "frame", "t": frame.t, "frame": frame.index, "kind": kind, "hands": hands}).to_string())
    }

    /// The reader's diagnostics as `diagnostic` events.
    fn said(&mut self, diags: Vec<Diagnostic>) -> bool {
        self.events(
            diags
                .into_iter()
                .map(|d| Event::Diagnostic(gesturec::live::DiagnosticEvent { diagnostic: d }))
                .collect(),
        )
    }

    fn push(&mut self, frame: Frame) -> bool {
        if !self.frame_event(&frame) {
            return false;
        }
        match self.live.push_frame(frame) {
            Ok(events) => self.events(events),
            Err(e) => self.send(error_event(
                "the live compiler failed on this frame",
                &e.diagnostics(),
            )),
        }
    }
}

/// The ray of a pointing token as drawn on the scene view.
fn token_ray(scene: &Scene, t: &Token) -> Option<svg::RayMark> {
    if t.terminal != Terminal::Point {
        return None;
    }
    match t.payload.deixis()? {
        gesturec::language::token::Deixis::Ray { origin, direction } => {
            svg::ray_mark(scene, *origin, *direction, String::new())
        }
        _ => None,
    }
}

fn open_replay(cfg: &ServeConfig) -> Result<Option<Replay>, String> {
    let Some(path) = &cfg.replay else {
        return Ok(None);
    };
    let f = std::fs::File::open(path).map_err(|e| {
        error_event(
            format!("cannot open the replay {}: {e}", path.display()),
            &[],
        )
    })?;
    let name = path.display().to_string();
    let mut reader = SessionReader::open(BufReader::new(f), &name, &cfg.pipeline.session)
        .map_err(|e| error_event("the replay was rejected", &e.diagnostics()))?;
    let next = reader.next_frame();
    let said = reader.take_diagnostics().0;
    Ok(Some(Replay {
        reader,
        next,
        said,
        start: Instant::now(),
        t0: None,
    }))
}

/// A teaching session: runs until its connection's queues close.
fn session(
    id: usize,
    cfg: ServeConfig,
    rx: Receiver<Inbound>,
    out: tokio::sync::mpsc::Sender<String>,
) {
    let clf = match gesturec::options::load_classifier(cfg.model.as_deref()) {
        Ok(c) => c,
        Err(_) => {
            let _ = out.blocking_send(error_event("cannot load the pose model", &[]));
            return;
        }
    };
    let opts = LiveOptions {
        pipeline: cfg.pipeline.clone(),
        ..LiveOptions::default()
    };
    let live = match Live::new(clf, &opts, Some(cfg.scene.clone())) {
        Ok(l) => l,
        Err(e) => {
            let _ = out.blocking_send(error_event(
                "cannot start the live compiler",
                &e.diagnostics(),
            ));
            return;
        }
    };
    let mut s = Session {
        cfg,
        live,
        out,
        last_frame_event: None,
        kind: None,
    };
    let hello = json!({"event": "hello", "session": id, "replay": s.cfg.replay.as_ref().map(|p| p.display().to_string()), "speed": s.cfg.speed});
    if !s.send(hello.to_string()) {
        return;
    }
    let mut replay = match open_replay(&s.cfg) {
        Ok(r) => r,
        Err(e) => {
            let _ = s.send(e);
            None
        }
    };
    let input = s
        .cfg
        .replay
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "websocket".to_string());
    let start = s
        .live
        .start(&input, replay.as_ref().map(|r| r.reader.kind()));
    if !s.events(start) {
        return;
    }
    let mut pushed = Pushed::default();
    loop {
        // The next replay frame's due time, if any.
        let wait = match &mut replay {
            Some(r) => match &r.next {
                Some(f) => {
                    let t0 = *r.t0.get_or_insert(f.t);
                    let due =
                        r.start + Duration::from_secs_f64(((f.t - t0) / s.cfg.speed).max(0.0));
                    due.saturating_duration_since(Instant::now())
                }
                None => Duration::ZERO,
            },
            None => Duration::from_secs(3600),
        };
        let msg = if wait.is_zero() {
            match rx.try_recv() {
                Ok(m) => Some(m),
                Err(std::sync::mpsc::TryRecvError::Empty) => None,
                Err(std::sync::mpsc::TryRecvError::Disconnected) => return,
            }
        } else {
            match rx.recv_timeout(wait) {
                Ok(m) => Some(m),
                Err(RecvTimeoutError::Timeout) => None,
                Err(RecvTimeoutError::Disconnected) => return,
            }
        };
        let ok = match msg {
            Some(Inbound::Line(line)) => {
                if replay.is_some() {
                    s.send(error_event("this session is replaying a recording: landmarks pushed now are ignored (send {\"control\":\"end\"} first)", &[]))
                } else {
                    match pushed.line(&line, &s.cfg.pipeline.session) {
                        Ok(Some((frame, said))) => s.said(said) && s.push(frame),
                        Ok(None) => true,
                        Err(e) => s.send(e),
                    }
                }
            }
            Some(Inbound::Undo) => {
                let t = s.live.teacher().tokens().last().map(|t| t.span);
                let span = match t {
                    Some(Span::Session {
                        frame_end, t_end, ..
                    }) => Span::Session {
                        frame_start: frame_end,
                        frame_end,
                        t_start: t_end,
                        t_end,
                    },
                    _ => Span::default(),
                };
                let ev = s.live.push_token(Token {
                    terminal: Terminal::Undo,
                    payload: Payload::None,
                    span,
                });
                s.events(ev)
            }
            Some(Inbound::Reset) => {
                let ev = s.live.reset();
                pushed = Pushed::default();
                s.events(ev)
            }
            Some(Inbound::End) => {
                if let Some(r) = replay.take() {
                    let _ = r.reader.finish();
                }
                let ev = s.live.end();
                s.events(ev)
            }
            Some(Inbound::Replay) => {
                let ev = s.live.reset();
                s.last_frame_event = None;
                match open_replay(&s.cfg) {
                    Ok(r) => {
                        replay = r;
                        s.events(ev)
                    }
                    Err(e) => s.events(ev) && s.send(e),
                }
            }
            None => match &mut replay {
                Some(r) => match r.next.take() {
                    Some(frame) => {
                        let said = std::mem::take(&mut r.said);
                        r.next = r.reader.next_frame();
                        r.said = r.reader.take_diagnostics().0;
                        s.said(said) && s.push(frame)
                    }
                    None => {
                        let r = replay.take().expect("a replay");
                        let mut diags = r.said;
                        diags.extend(match r.reader.finish() {
                            Ok((_, d)) => d.0,
                            Err(e) => e.diagnostics(),
                        });
                        let end = s.live.end();
                        s.said(diags) && s.events(end)
                    }
                },
                None => true,
            },
        };
        if !ok {
            return;
        }
    }
}

/// Binds and serves until the process ends. Warns when not bound to loopback.
pub async fn serve(cfg: ServeConfig, host: &str, port: u16) -> std::io::Result<()> {
    let listener = tokio::net::TcpListener::bind((host, port)).await?;
    let addr = listener.local_addr()?;
    if !addr.ip().is_loopback() {
        eprintln!(
            "warning: gesturec serve listens on {addr}, reachable from other machines: anyone who can reach it can teach and see the scene; use --host 127.0.0.1 unless you mean it"
        );
    }
    eprintln!(
        "gesturec serve: open http://{addr}/ (scene {}{})",
        cfg.scene_name,
        cfg.replay
            .as_ref()
            .map(|p| format!(", replaying {} at {}x", p.display(), cfg.speed))
            .unwrap_or_default()
    );
    axum::serve(listener, router(cfg)).await
}
