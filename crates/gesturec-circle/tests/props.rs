//! Property tests: outside input never panics and is always accounted for;
//! the geometric primitives behave.

use gesturec_circle::config::Config;
use gesturec_circle::input::{parse_arena, parse_jsonl};
use gesturec_circle::segment::{EndReason, Gesture, Sample};
use gesturec_circle::selection::{read_selection, winding_number};
use proptest::prelude::*;

fn frame_line() -> impl Strategy<Value = String> {
    let num = prop_oneof![
        any::<f64>().prop_map(|x| format!("{x}")),
        Just("NaN".to_string()),
        Just("-Infinity".to_string()),
        Just("null".to_string()),
        Just("\"7\"".to_string()),
        (-1000.0f64..1000.0).prop_map(|x| format!("{x:.2}")),
    ];
    let arr = |n: usize| {
        proptest::collection::vec(num.clone(), n..=n).prop_map(|v| format!("[{}]", v.join(",")))
    };
    prop_oneof![
        (num.clone(), arr(3), arr(2))
            .prop_map(|(t, f, h)| format!("{{\"t\": {t}, \"face\": {f}, \"hand\": {h}}}")),
        (num.clone(), arr(2)).prop_map(|(t, h)| format!("{{\"t\": {t}, \"hand\": {h}}}")),
        ".{0,40}".prop_map(|s| s),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, .. ProptestConfig::default() })]

    #[test]
    fn jsonl_never_panics_and_counts_every_line(lines in proptest::collection::vec(frame_line(), 0..30)) {
        let text = lines.join("\n");
        let r = parse_jsonl("r1", &text);
        let nonblank = text.lines().filter(|l| !l.trim().is_empty()).count();
        prop_assert_eq!(r.frames.len() + r.skipped.len(), nonblank);
        prop_assert!(r.frames.windows(2).all(|w| w[0].t < w[1].t));
        prop_assert!(r.frames.iter().all(|f| f.t.is_finite()
            && f.face.is_none_or(|x| x.u.is_finite() && x.v.is_finite() && x.size > 0.0)
            && f.hand.is_none_or(|h| h[0].is_finite() && h[1].is_finite())));
    }

    #[test]
    fn arena_parser_never_panics(s in ".{0,200}") {
        let _ = parse_arena(&s);
        let wrapped = format!(
            "{{\"format\": \"gesturec-circle\", \"version\": 1, \"image\": {{\"width\": 640, \"height\": 480}}, \"robots\": [{{\"id\": \"a\", \"frames\": [{s}]}}]}}"
        );
        let _ = parse_arena(&wrapped);
    }

    #[test]
    fn winding_flips_with_direction(pts in proptest::collection::vec((-100.0f64..100.0, -100.0f64..100.0), 3..20),
                                    p in (-100.0f64..100.0, -100.0f64..100.0)) {
        let poly: Vec<[f64; 2]> = pts.iter().map(|&(x, y)| [x, y]).collect();
        let mut rev = poly.clone();
        rev.reverse();
        prop_assert_eq!(winding_number(&poly, [p.0, p.1]), -winding_number(&rev, [p.0, p.1]));
    }

    #[test]
    fn selection_reader_never_panics(pts in proptest::collection::vec((-1e4f64..1e4, -1e4f64..1e4), 0..80),
                                     face in (-1e4f64..1e4, -1e4f64..1e4), scale in 0.5f64..200.0) {
        let samples: Vec<Sample> = pts.iter().enumerate().map(|(k, &(u, v))| Sample { t: k as f64 / 30.0, u, v }).collect();
        let t_end = samples.last().map(|s| s.t).unwrap_or(0.0);
        let g = Gesture { t_start: 0.0, t_end, samples, scale, ended: EndReason::Slow };
        let r = read_selection(&g, [face.0, face.1], &Config::default());
        prop_assert!(!r.face_inside || r.is_selection);
    }
}
