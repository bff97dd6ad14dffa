//! The session reader's hand-written fast path against serde_json: a differential
//! property test. Whenever the fast path takes a line, serde_json must read the same
//! line as a valid frame of the common shape with the same values (time, landmarks,
//! score, handedness, bit for bit); and lines of the common shape must be taken.

use gesturec::hands::session::fast::{differs_from_serde, parse_frame, reference, FastFrame};
use proptest::prelude::*;

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        (-2.0f64..2.0).prop_map(|x| format!("{x}")),
        (-2.0f64..2.0).prop_map(|x| format!("{x:.5}")),
        (-1e6f64..1e6).prop_map(|x| format!("{x:e}")),
        any::<f64>().prop_map(|x| format!("{x:?}")),
        (0u64..u64::MAX).prop_map(|x| format!("{x}")),
        "-?(0|[1-9][0-9]{0,25})(\\.[0-9]{1,25})?([eE][-+]?[0-9]{1,3})?",
        "[-+0-9.eE]{1,8}",
        Just("1e400".to_string()),
        Just("-0".to_string()),
        Just("NaN".to_string()),
    ]
}

fn ws() -> impl Strategy<Value = &'static str> {
    prop_oneof![8 => Just(""), 1 => Just(" "), 1 => Just("\t \n")]
}

fn hand() -> impl Strategy<Value = String> {
    (
        proptest::collection::vec((number(), number(), number()), 19..23),
        prop_oneof![
            Just(None),
            Just(Some("\"Right\"".to_string())),
            Just(Some("null".to_string())),
            Just(Some("\"L\\u0065ft\"".to_string())),
            Just(Some("3".to_string()))
        ],
        prop_oneof![
            Just(None),
            number().prop_map(Some),
            Just(Some("\"0.9\"".to_string()))
        ],
        ws(),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(|(pts, hd, sc, w, dup, swap)| {
            let lms: Vec<String> = pts
                .iter()
                .map(|(x, y, z)| format!("[{x},{w}{y},{z}]"))
                .collect();
            let mut fields = vec![format!("\"landmarks\"{w}:[{}]", lms.join(","))];
            if let Some(h) = hd {
                fields.push(format!("\"handedness\":{h}"));
            }
            if let Some(s) = sc {
                fields.push(format!("{w}\"score\":{s}"));
            }
            if swap {
                fields.reverse();
            }
            if dup {
                fields.push(fields[0].clone());
            }
            format!("{{{}}}", fields.join(","))
        })
}

fn line() -> impl Strategy<Value = String> {
    (
        number(),
        proptest::collection::vec(hand(), 0..3),
        any::<bool>(),
        ws(),
        prop_oneof![8 => Just(""), 1 => Just(",\"meta\":{}"), 1 => Just(",\"t\":1")],
    )
        .prop_map(|(t, hands, swap, w, extra)| {
            let tf = format!("\"t\"{w}:{w}{t}");
            let hf = format!("\"hands\":[{}]", hands.join(","));
            let (a, b) = if swap { (hf, tf) } else { (tf, hf) };
            format!("{w}{{{a},{b}{extra}}}{w}")
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    #[test]
    fn the_fast_path_takes_only_what_serde_json_reads_the_same(l in line()) {
        let diff = differs_from_serde(l.as_bytes());
        prop_assert!(diff.is_none(), "{}", diff.unwrap_or_default());
    }

    #[test]
    fn lines_of_the_common_shape_are_taken(
        t in 0.0f64..1e5,
        pts in proptest::collection::vec((-2.0f64..2.0, -2.0f64..2.0, -2.0f64..2.0), 21),
        score in 0.0f64..1.0,
    ) {
        let lms: Vec<String> = pts.iter().map(|(x, y, z)| format!("[{x:.5},{y:.5},{z:.5}]")).collect();
        let l = format!(r#"{{"t":{t:.4},"hands":[{{"handedness":"Right","score":{score:.3},"landmarks":[{}]}}]}}"#, lms.join(","));
        let mut ff = FastFrame::default();
        prop_assert!(parse_frame(l.as_bytes(), &mut ff), "{}", l);
        prop_assert!(reference(&l).is_some());
        // Lines of the common shape are read with the same values as serde_json reads them.
        let diff = differs_from_serde(l.as_bytes());
        prop_assert!(diff.is_none(), "{}", diff.unwrap_or_default());
    }
}
