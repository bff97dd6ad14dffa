//! Criterion benchmarks of the landmark front end's hot path, stage by stage: session
//! line parsing (the fast path alone, the reader, and the reader on MediaPipe result
//! lines), features, the whole pipeline with
//! a stand-in constant classifier, and the whole pipeline with the model on 1 and 2
//! threads (the model's own cost: `benches/classify.rs`).
//! Run: `cargo bench --bench session` (figures in docs/performance.md).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use gesturec::hands::classify::OnnxClassifier;
use gesturec::hands::normalise::{features_into, FEATURE_LEN};
use gesturec::hands::parallel::tokens_threaded;
use gesturec::hands::pipeline::{tokens_from_reader, PipelineOptions};
use gesturec::hands::pose::{ClassifyError, PoseClassifier, PoseLabel};
use gesturec::hands::session::fast::{parse_frame, FastFrame};
use gesturec::hands::session::{SessionOptions, SessionReader};

fn session_bytes() -> Vec<u8> {
    synthesized(&gesturec_lab::synth::SessionConfig::new(1))
}

/// The same six scripts as a webcam records them through MediaPipe (HandLandmarker result
/// lines, no header).
fn mediapipe_bytes() -> Vec<u8> {
    let mut cfg = gesturec_lab::synth::SessionConfig::new(1);
    cfg.webcam = Some(gesturec_lab::synth::Webcam::default());
    cfg.mediapipe = true;
    synthesized(&cfg)
}

fn synthesized(cfg: &gesturec_lab::synth::SessionConfig) -> Vec<u8> {
    let scene = gesturec_lab::eval::eval_scene();
    let mut script = String::new();
    for i in 0..6 {
        script.push_str(&gesturec_lab::eval::random_script(1, i));
    }
    let mut buf = Vec::new();
    gesturec_lab::synth::synth_session_from_script(&script, Some(&scene), cfg, &mut buf)
        .expect("synthesis");
    buf
}

/// Returns `none` for every row: isolates the cost of everything but the model.
struct Constant;
impl PoseClassifier for Constant {
    fn feature_len(&self) -> usize {
        FEATURE_LEN
    }
    fn classify_batch(&mut self, _f: &[f32], n: usize) -> Result<Vec<f32>, ClassifyError> {
        let mut v = vec![0.0; n * PoseLabel::COUNT];
        for r in 0..n {
            v[r * PoseLabel::COUNT] = 1.0;
        }
        Ok(v)
    }
}

/// Reads every frame of a session; the number of hands read.
fn read_all(bytes: &[u8]) -> u64 {
    let mut r = SessionReader::open(bytes, "bench", &SessionOptions::default()).expect("session");
    let mut n = 0u64;
    while let Some(f) = r.next_frame() {
        n += f.hands.len() as u64;
    }
    n
}

fn bench(c: &mut Criterion) {
    let bytes = session_bytes();
    let frames = bytes.iter().filter(|b| **b == b'\n').count() as u64 - 1;
    let mut g = c.benchmark_group("session");
    g.throughput(Throughput::Elements(frames));
    let lines: Vec<&[u8]> = bytes.split(|b| *b == b'\n').skip(1).collect();
    g.bench_function("fast_path_lines", |b| {
        let mut ff = FastFrame::default();
        b.iter(|| lines.iter().filter(|l| parse_frame(l, &mut ff)).count())
    });
    g.bench_function("read_frames", |b| b.iter(|| read_all(&bytes)));
    let mp = mediapipe_bytes();
    g.throughput(Throughput::Elements(
        mp.iter().filter(|b| **b == b'\n').count() as u64,
    ));
    g.bench_function("read_frames_mediapipe", |b| b.iter(|| read_all(&mp)));
    let mut r =
        SessionReader::open(&bytes[..], "bench", &SessionOptions::default()).expect("header");
    let mut hands = Vec::new();
    while let Some(f) = r.next_frame() {
        hands.extend(f.hands.into_iter().map(|h| h.landmarks));
    }
    g.throughput(Throughput::Elements(hands.len() as u64));
    g.bench_function("features", |b| {
        let mut out = [0.0f32; FEATURE_LEN];
        b.iter(|| {
            hands
                .iter()
                .filter(|lm| features_into(lm, [0.0, 0.0, 1.0], &mut out))
                .count()
        })
    });
    g.throughput(Throughput::Elements(frames));
    g.bench_function("pipeline_constant_classifier", |b| {
        b.iter(|| {
            tokens_from_reader(
                &bytes[..],
                "bench",
                &mut Constant,
                &PipelineOptions::default(),
            )
            .map(|o| o.tokens.len())
            .unwrap_or(0)
        })
    });
    let model = OnnxClassifier::embedded().expect("model");
    for threads in [1usize, 2] {
        g.bench_function(format!("pipeline_model_{threads}_threads"), |b| {
            let mut clf = model.try_clone().expect("clone");
            let make = || -> Result<Box<dyn PoseClassifier + Send>, ClassifyError> {
                Ok(Box::new(model.try_clone()?))
            };
            b.iter(|| {
                tokens_threaded(
                    &bytes[..],
                    "bench",
                    &mut clf,
                    &make,
                    threads,
                    &PipelineOptions::default(),
                )
                .map(|o| o.tokens.len())
                .unwrap_or(0)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
