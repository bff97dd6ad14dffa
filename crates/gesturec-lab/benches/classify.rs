//! Criterion benches of the landmark front end's per-frame work: features and classification.
//! The model through the built-in engine and through the runtime (tract), batch 1 to 4096.
//! Run: `cargo bench --bench classify` (figures in docs/performance.md).
use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use gesturec::hands::classify::{Inference, OnnxClassifier, EMBEDDED_MODEL};
use gesturec::hands::normalise::{features_into, FEATURE_LEN};
use gesturec::hands::pose::PoseClassifier;
use gesturec_lab::synth::{sample_pose, PoseSetConfig};

fn rows(n: usize) -> (Vec<gesturec_lab::synth::PoseSample>, Vec<f32>) {
    let cfg = PoseSetConfig::new(4242);
    let samples: Vec<_> = (0..n as u64).map(|i| sample_pose(&cfg, i)).collect();
    let mut f = vec![0.0f32; n * FEATURE_LEN];
    for (i, s) in samples.iter().enumerate() {
        features_into(
            &s.landmarks,
            s.up,
            &mut f[i * FEATURE_LEN..(i + 1) * FEATURE_LEN],
        );
    }
    (samples, f)
}

fn bench(c: &mut Criterion) {
    let (samples, feats) = rows(4096);
    let mut g = c.benchmark_group("features");
    g.throughput(Throughput::Elements(samples.len() as u64));
    g.bench_function("features_into x4096", |b| {
        let mut out = vec![0.0f32; FEATURE_LEN];
        b.iter(|| {
            for s in &samples {
                black_box(features_into(black_box(&s.landmarks), s.up, &mut out));
            }
        })
    });
    g.finish();
    let mut g = c.benchmark_group("classify");
    for how in [Inference::Builtin, Inference::Runtime] {
        let mut clf =
            OnnxClassifier::from_bytes_with(EMBEDDED_MODEL, "embedded", how).expect("model loads");
        for &n in &[1usize, 32, 256, 1024, 4096] {
            g.throughput(Throughput::Elements(n as u64));
            g.bench_with_input(BenchmarkId::new(clf.backend(), n), &n, |b, &n| {
                b.iter(|| {
                    black_box(
                        clf.classify_batch(&feats[..n * FEATURE_LEN], n)
                            .expect("classifies"),
                    )
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
