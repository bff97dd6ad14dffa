//! Differential fuzz target: a gesturec-session (a header, then arbitrary bytes) gives
//! exactly the same tokens, emission times, reading report and diagnostics on the
//! single-thread pipeline and on 2 threads (`hands::parallel`: the workers' hints, the
//! calling thread's copy-free lane for hinted lines, the recycled hand lists and feature
//! rows must never change a result). A small line cap (1,024 bytes) brings the too-long-line
//! rules within libFuzzer's input sizes.
#![no_main]

use gesturec::hands::normalise::FEATURE_LEN;
use gesturec::hands::parallel::tokens_threaded;
use gesturec::hands::pipeline::{describe_run, tokens_from_reader, PipelineOptions};
use gesturec::hands::pose::{ClassifyError, PoseClassifier, PoseLabel};
use libfuzzer_sys::fuzz_target;

/// A stand-in for the MLP (the fuzz build has no model runtime): probabilities that are a
/// fixed function of each row's features, so that any difference in the rows a thread
/// sees, or in their order, shows in the tokens. Pose `k` gets weight from the bend
/// features, so held shapes in the input do make poses and tokens.
struct Rows;

impl PoseClassifier for Rows {
    fn feature_len(&self) -> usize {
        FEATURE_LEN
    }
    fn classify_batch(&mut self, features: &[f32], n: usize) -> Result<Vec<f32>, ClassifyError> {
        let mut out = Vec::with_capacity(n * PoseLabel::COUNT);
        for row in features.chunks_exact(FEATURE_LEN).take(n) {
            let mut p = [0.0f32; PoseLabel::COUNT];
            let mut sum = 0.0f32;
            for (k, v) in p.iter_mut().enumerate() {
                let x = row[78 + k] * 4.0 + row[63 + k % 5];
                *v = if x.is_finite() {
                    x.clamp(-20.0, 20.0).exp()
                } else {
                    1.0
                };
                sum += *v;
            }
            out.extend(p.iter().map(|v| v / sum));
        }
        Ok(out)
    }
}

fuzz_target!(|data: &[u8]| {
    let mut bytes =
        b"{\"format\":\"gesturec-session\",\"version\":1,\"frame\":\"workspace\"}\n".to_vec();
    bytes.extend_from_slice(data);
    let mut opts = PipelineOptions::default();
    opts.session.limits.max_line_bytes = 1024;
    opts.batch = 7;
    let mut clf = Rows;
    let one = describe_run(&tokens_from_reader(&bytes[..], "fuzz", &mut clf, &opts));
    let make = || -> Result<Box<dyn PoseClassifier + Send>, ClassifyError> { Ok(Box::new(Rows)) };
    let two = describe_run(&tokens_threaded(
        &bytes[..],
        "fuzz",
        &mut clf,
        &make,
        2,
        &opts,
    ));
    assert!(one == two, "1 and 2 threads differ:\n{one}\n----\n{two}");
});
