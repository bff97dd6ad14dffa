//! The session reader's diagnostics while it reads: what
//! `SessionReader::take_diagnostics` hands out line by line (so a live caller can
//! say it at once) plus what `finish` gives afterwards is exactly what `finish`
//! alone gives, for the bad-input corpus, generated sessions and arbitrary line
//! mixes; a skipped line is told at the step that skips it.

use crate::mp_camera::mp_session_seen_by;
use gesturec::diagnostics::Diagnostic;
use gesturec::hands::session::{
    streamed_differs, ReadStep, SessionLimits, SessionOptions, SessionReader,
};
use proptest::prelude::*;

const WS: &str = r#"{"format":"gesturec-session","version":1,"frame":"workspace"}"#;

fn frame_line(t: f64) -> String {
    let pts: Vec<String> = (0..21)
        .map(|i| format!("[{},{},0.1]", 0.3 + i as f64 * 0.01, 0.02 * i as f64))
        .collect();
    format!(
        r#"{{"t":{t},"hands":[{{"handedness":"Left","score":0.97,"landmarks":[{}]}}]}}"#,
        pts.join(",")
    )
}

/// One step of a streamed read: whether it skipped a line, and what was taken after it.
struct Step {
    skipped: bool,
    taken: Vec<Diagnostic>,
}

/// The steps of a read, taking the diagnostics after every step, and the frames.
fn read_steps(bytes: &[u8], opts: &SessionOptions) -> (usize, Vec<Step>) {
    let mut r = SessionReader::open(bytes, "s.jsonl", opts).unwrap();
    let mut steps = Vec::new();
    let mut frames = 0;
    while let Some(read) = r.next_read() {
        let skipped = matches!(read, ReadStep::Skipped);
        frames += usize::from(!skipped);
        steps.push(Step {
            skipped,
            taken: r.take_diagnostics().0,
        });
    }
    (frames, steps)
}

fn same_both_ways(name: &str, bytes: &[u8], opts: &SessionOptions) {
    if let Some(d) = streamed_differs(bytes, opts) {
        panic!("{name}: {d}");
    }
}

/// Whether a batch read of `bytes` has any diagnostic at all.
fn says_something(bytes: &[u8], opts: &SessionOptions) -> bool {
    match SessionReader::open(bytes, "s.jsonl", opts) {
        Err(_) => true,
        Ok(mut r) => {
            while r.next_frame().is_some() {}
            match r.finish() {
                Ok((_, d)) => !d.0.is_empty(),
                Err(_) => true,
            }
        }
    }
}

/// Sessions with something to say: skipped lines over the per-code cap, ignored
/// fields, a wrong image size, a stop at the skipped-bytes cap.
fn generated() -> Vec<(&'static str, String, SessionOptions)> {
    let mut many_bad = format!("{WS}\n");
    for k in 0..40 {
        many_bad.push_str(&frame_line(k as f64 * 0.033));
        many_bad.push('\n');
        many_bad.push_str(&format!(
            r#"{{"t":{},"hands":"oops"}}"#,
            k as f64 * 0.033 + 0.01
        ));
        many_bad.push('\n');
    }
    let unknown = format!(
        "{}\n{}\n{}\n",
        r#"{"format":"gesturec-session","version":1,"frame":"workspace","colour":"red"}"#,
        frame_line(0.0).replace(r#""t":0"#, r#""t":0,"extra":1"#),
        frame_line(0.1)
    );
    let mut stop = format!("{WS}\n{}\n", frame_line(0.0));
    for _ in 0..50 {
        stop.push_str("not json at all, a long line of noise\n");
    }
    let small_cap = SessionOptions {
        limits: SessionLimits {
            max_skipped_bytes: 500,
            ..SessionLimits::default()
        },
        ..SessionOptions::default()
    };
    vec![
        ("many_bad", many_bad, SessionOptions::default()),
        ("unknown_fields", unknown, SessionOptions::default()),
        (
            "mp_no_size",
            mp_session_seen_by(1280.0, 720.0, 60),
            SessionOptions::default(),
        ),
        (
            "mp_short_no_size",
            mp_session_seen_by(1280.0, 720.0, 12),
            SessionOptions::default(),
        ),
        ("stopped", stop, small_cap),
    ]
}

#[test]
fn diagnostics_taken_while_reading_are_the_ones_finish_gives() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad");
    let mut n = 0;
    for sub in ["lib", "cli"] {
        for e in std::fs::read_dir(dir.join(sub)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "jsonl") {
                same_both_ways(
                    &p.display().to_string(),
                    &std::fs::read(&p).unwrap(),
                    &SessionOptions::default(),
                );
                n += 1;
            }
        }
    }
    assert!(n >= 10, "only {n} corpus sessions");
    for (name, text, opts) in generated() {
        assert!(
            says_something(text.as_bytes(), &opts),
            "{name} has nothing to say"
        );
        same_both_ways(name, text.as_bytes(), &opts);
    }
}

#[test]
fn a_skipped_line_is_told_at_the_step_that_skips_it() {
    let text = format!(
        "{WS}\n{}\n{}\n{}\n\n{}\n",
        frame_line(0.0),
        frame_line(0.033),
        r#"{"t":0.066,"hands":[{"landmarks":"oops"}]}"#,
        frame_line(0.1)
    );
    let (frames, steps) = read_steps(text.as_bytes(), &SessionOptions::default());
    assert_eq!(frames, 3);
    let kinds: Vec<bool> = steps.iter().map(|s| s.skipped).collect();
    assert_eq!(
        kinds,
        [false, false, true, false],
        "the blank line is no step"
    );
    for (k, s) in steps.iter().enumerate() {
        if s.skipped {
            assert_eq!(s.taken.len(), 1, "{:?}", s.taken);
            let d = &s.taken[0];
            assert!(d.is_error(), "{d:?}");
            assert!(d.message.starts_with("line 4:"), "{}", d.message);
        } else {
            assert!(s.taken.is_empty(), "step {k}: {:?}", s.taken);
        }
    }
    // The wrong image size is told at the line that settles it, once.
    let text = mp_session_seen_by(1280.0, 720.0, 60);
    let (_, steps) = read_steps(text.as_bytes(), &SessionOptions::default());
    let told: Vec<usize> = steps
        .iter()
        .enumerate()
        .filter(|(_, s)| s.taken.iter().any(|d| d.code == "W0215"))
        .map(|(k, _)| k)
        .collect();
    assert_eq!(told.len(), 1, "{told:?}");
    assert!(told[0] < 40, "told at step {}", told[0]);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn any_mix_of_lines_says_the_same_streamed_or_not(
        picks in proptest::collection::vec(0usize..7, 0..40),
        cap in prop_oneof![Just(64u64 << 20), 200u64..3000],
    ) {
        let mut text = format!("{WS}\n");
        for (k, p) in picks.iter().enumerate() {
            let t = k as f64 * 0.033;
            let line = match p {
                0 | 1 => frame_line(t),
                2 => format!(r#"{{"t":{t},"hands":"oops"}}"#),
                3 => "{not json".to_string(),
                4 => frame_line(t).replace(r#""hands""#, r#""odd":[1],"hands""#),
                5 => frame_line(t - 5.0),
                _ => String::new(),
            };
            text.push_str(&line);
            text.push('\n');
        }
        let opts = SessionOptions {
            limits: SessionLimits { max_skipped_bytes: cap, ..SessionLimits::default() },
            ..SessionOptions::default()
        };
        if let Some(d) = streamed_differs(text.as_bytes(), &opts) {
            return Err(TestCaseError::fail(d));
        }
        let (_, steps) = read_steps(text.as_bytes(), &opts);
        // Every skipped line's step has its diagnostic at once, up to the per-code cap.
        let told = steps.iter().filter(|s| s.skipped && !s.taken.is_empty()).count();
        let skipped = steps.iter().filter(|s| s.skipped).count();
        prop_assert!(told >= skipped.min(10), "{} of {} skipped lines told", told, skipped);
    }
}
