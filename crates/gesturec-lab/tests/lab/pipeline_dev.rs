//! The pipeline end to end with a classifier that does not depend on the
//! trained model: nearest class centroid over synthetic pose features
//! (softmax over negative distances). It checks the wiring — session →
//! tracking → features → batches → dwell → tokens — on synthesized sessions.

use gesturec::diagnostics::Error as PipelineError;
use gesturec::hands::check::Tolerance;
use gesturec::hands::normalise::FEATURE_LEN;
use gesturec::hands::pipeline::{looks_like_session, tokens_from_reader, PipelineOptions};
use gesturec::hands::pose::{ClassifyError, PoseClassifier, PoseLabel};
use gesturec_lab::eval::{eval_scene, eval_session};
use gesturec_lab::synth::{sample_pose, PoseSetConfig};

pub struct Centroids {
    c: Vec<[f32; FEATURE_LEN]>,
    pub calls: usize,
}

impl Centroids {
    pub fn train(n: u64) -> Centroids {
        let mut sum = vec![[0.0f64; FEATURE_LEN]; PoseLabel::COUNT];
        let mut cnt = vec![0.0f64; PoseLabel::COUNT];
        let cfg = PoseSetConfig::new(99);
        for i in 0..n {
            let s = sample_pose(&cfg, i);
            if let Some(f) = gesturec::hands::normalise::features(&s.landmarks, s.up) {
                for (a, b) in sum[s.label.index()].iter_mut().zip(f.iter()) {
                    *a += f64::from(*b);
                }
                cnt[s.label.index()] += 1.0;
            }
        }
        let c = sum
            .iter()
            .zip(&cnt)
            .map(|(s, n)| s.map(|x| (x / n.max(1.0)) as f32))
            .collect();
        Centroids { c, calls: 0 }
    }
}

impl PoseClassifier for Centroids {
    fn feature_len(&self) -> usize {
        FEATURE_LEN
    }
    fn classify_batch(&mut self, features: &[f32], n: usize) -> Result<Vec<f32>, ClassifyError> {
        self.calls += 1;
        if features.len() != n * FEATURE_LEN {
            return Err(ClassifyError::Shape {
                got: features.len(),
                expected: n * FEATURE_LEN,
            });
        }
        let mut out = Vec::with_capacity(n * PoseLabel::COUNT);
        for row in features.chunks(FEATURE_LEN) {
            let d: Vec<f32> = self
                .c
                .iter()
                .map(|c| {
                    c.iter()
                        .zip(row)
                        .map(|(a, b)| (a - b) * (a - b))
                        .sum::<f32>()
                })
                .collect();
            let m = d.iter().copied().fold(f32::INFINITY, f32::min);
            let e: Vec<f32> = d.iter().map(|x| (-(x - m) * 8.0).exp()).collect();
            let s: f32 = e.iter().sum();
            out.extend(e.iter().map(|x| x / s));
        }
        Ok(out)
    }
}

#[test]
fn synthesized_sessions_through_the_whole_pipeline() {
    let mut clf = Centroids::train(2600);
    let scene = eval_scene();
    let opts = PipelineOptions::default();
    let mut terminals_ok = 0;
    let (mut expected, mut got) = (0, 0);
    for i in 0..4 {
        let o = eval_session(
            5,
            i,
            &mut clf,
            &opts,
            &scene,
            &Tolerance::default(),
            &Default::default(),
        )
        .expect("pipeline runs");
        eprintln!(
            "session {i}: expected {:?}\n got {:?}\n problems {:?}",
            o.expected, o.got, o.problems
        );
        assert!(o.frames > 100);
        expected += o.expected.len();
        got += o.got.len();
        if o.expected == o.got {
            terminals_ok += 1;
        }
    }
    // A crude centroid classifier confuses some poses (the trained model's
    // figures are in docs/session.md), but the wiring must give sessions with
    // exactly the scripted tokens and about as many tokens as scripted.
    assert!(terminals_ok >= 1, "{terminals_ok}/4");
    assert!(
        got >= expected * 9 / 10 && got <= expected * 3 / 2,
        "{got} tokens for {expected} scripted"
    );
}

#[test]
fn batch_size_does_not_change_the_tokens() {
    let mut buf = Vec::new();
    let script = "loop palm (0.4, 0.1)\n point @box point (0.3, 0.0)\nend\n";
    gesturec_lab::synth::synth_session_from_script(
        script,
        Some(&eval_scene()),
        &gesturec_lab::synth::SessionConfig::new(3),
        &mut buf,
    )
    .unwrap();
    let mut clf = Centroids::train(1300);
    let a = tokens_from_reader(
        &buf[..],
        "s",
        &mut clf,
        &PipelineOptions {
            batch: 1,
            ..Default::default()
        },
    )
    .unwrap();
    let calls1 = clf.calls;
    clf.calls = 0;
    let b = tokens_from_reader(
        &buf[..],
        "s",
        &mut clf,
        &PipelineOptions {
            batch: 256,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(a.tokens, b.tokens);
    assert!(
        calls1 > 10 * clf.calls,
        "batching: {calls1} vs {}",
        clf.calls
    );
    assert_eq!(a.report, b.report);
}

#[test]
fn rejected_and_detected_inputs() {
    let mut clf = Centroids::train(130);
    assert!(matches!(
        tokens_from_reader(&b"loop end\n"[..], "x", &mut clf, &Default::default()),
        Err(PipelineError::Rejected(_))
    ));
    assert!(looks_like_session("\u{feff}  {\"timestampMs\":0}"));
    assert!(!looks_like_session("point @box"));
    let bad = PipelineOptions {
        dwell: gesturec::hands::dwell::DwellConfig {
            threshold: 2.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let s = "{\"format\":\"gesturec-session\",\"version\":1,\"frame\":\"workspace\"}\n";
    match tokens_from_reader(s.as_bytes(), "x", &mut clf, &bad) {
        Err(PipelineError::Rejected(d)) => assert_eq!(d.0[0].code, "E0700"),
        other => panic!("{:?}", other.map(|o| o.tokens)),
    }
}
