//! Fuzz target: arbitrary bytes as a file of labelled real hands (`gesturec eval-real`)
//! never panic the reader; every non-blank line is a scored hand or a counted skip, the
//! features the classifier sees are finite, the kept reasons and the alias counts stay
//! bounded, the image-size check's ratios are finite, and with `--image-size` no line that
//! was a hand without it is lost. The same bytes as a session manifest give a manifest or
//! a reason, never a panic.
#![no_main]

use gesturec::hands::pose::{ClassifyError, PoseClassifier, PoseLabel};
use gesturec_lab::real_eval::{
    evaluate_hands_with, non_blank_lines, parse_session_spec, ASPECT_KEPT, LABEL_ALIASES,
    MAX_FOLDERS, MAX_FOLDER_CHARS, MAX_LABELS, SKIPPED_KEPT,
};
use libfuzzer_sys::fuzz_target;

/// Calls every hand the pose its first feature's sign picks, and checks the rows.
struct Checking;
impl PoseClassifier for Checking {
    fn feature_len(&self) -> usize {
        gesturec::hands::normalise::FEATURE_LEN
    }
    fn classify_batch(&mut self, f: &[f32], n: usize) -> Result<Vec<f32>, ClassifyError> {
        assert_eq!(f.len(), n * self.feature_len());
        assert!(f.iter().all(|x| x.is_finite()), "a non-finite feature");
        let mut out = vec![0.0; n * PoseLabel::COUNT];
        for k in 0..n {
            let l = if f[k * self.feature_len()] >= 0.0 {
                1
            } else {
                0
            };
            out[k * PoseLabel::COUNT + l] = 1.0;
        }
        Ok(out)
    }
}

fuzz_target!(|data: &[u8]| {
    let lines = non_blank_lines(data);
    let run = |size: Option<(f64, f64)>| {
        let mut seen = 0u64;
        let rep = evaluate_hands_with(data, "fuzz", &mut Checking, 3, size, &mut |_| seen += 1);
        (rep, seen)
    };
    if let (Ok(bare), Ok(sized)) = (run(None).0, run(Some((640.0, 480.0))).0) {
        for rep in [&bare, &sized] {
            let hands: u64 = rep.rows.values().map(|r| r.n).sum();
            assert_eq!(
                hands + rep.skipped,
                lines,
                "a line neither a hand nor a skip"
            );
            assert!(rep.skipped_first.len() <= SKIPPED_KEPT);
            assert!(rep.aliases.len() <= LABEL_ALIASES.len() + PoseLabel::COUNT);
            assert!(rep.aliases.values().sum::<u64>() <= hands);
            assert!(rep.aspect_ratios.len() <= ASPECT_KEPT);
            assert!(rep.rows.len() <= MAX_LABELS);
            // The folder breakdown is bounded and accounts for no hand twice.
            assert!(rep.folders.len() <= MAX_FOLDERS);
            assert!(rep.folders.keys().all(|(_, f)| f.chars().count() <= MAX_FOLDER_CHARS));
            assert!(rep.folders.values().map(|r| r.n).sum::<u64>() + rep.folders_dropped <= hands);
            if let Some(a) = rep.aspect_check() {
                assert!(a.median_ratio.is_finite() && a.median_ratio > 0.0);
            }
            if let Some(m) = rep.macro_accuracy() {
                assert!((0.0..=1.0).contains(&m));
                let (lo, hi) = rep.macro_interval().expect("an interval with the figure");
                assert!(0.0 <= lo && lo <= m + 1e-12 && m <= hi + 1e-12 && hi <= 1.0);
            }
            if let Some((lo, hi)) = rep.oov_interval() {
                let (k, n) = rep.oov_called_pose();
                let share = k as f64 / n as f64;
                assert!(0.0 <= lo && lo <= share + 1e-12 && share <= hi + 1e-12 && hi <= 1.0);
            }
        }
        let hands =
            |r: &gesturec_lab::real_eval::RealReport| -> u64 { r.rows.values().map(|x| x.n).sum() };
        assert_eq!(hands(&sized), hands(&bare) + sized.sized_by_option);
        assert_eq!(bare.sized_by_option, 0);
    }
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(spec) = parse_session_spec(text, std::path::Path::new("/base")) {
            assert!(spec.fps.is_none_or(|f| f.is_finite() && f > 0.0));
        }
    }
});
