//! The real-hand evaluation (`gesturec_lab::real_eval`) and the MediaPipe details it needs
//! from the session reader: duplicate hands merged, `--fps` for untimed lines, the legacy
//! `mp.solutions.hands` dump.
use gesturec::hands::landmarks::Landmarks;
use gesturec::hands::pose::{PoseClassifier, PoseLabel};
use gesturec::hands::session::{SessionOptions, SessionReader};
use gesturec_lab::real_eval::*;

fn hand(x0: f64) -> Landmarks {
    let mut lm = [[0.0; 3]; 21];
    for (i, p) in lm.iter_mut().enumerate() {
        *p = [
            x0 + 0.01 * (i % 5) as f64,
            0.8 - 0.02 * (i / 4) as f64,
            -0.001 * i as f64,
        ];
    }
    lm
}

fn objs(lm: &Landmarks) -> String {
    let p: Vec<String> = lm
        .iter()
        .map(|p| format!(r#"{{"x":{},"y":{},"z":{}}}"#, p[0], p[1], p[2]))
        .collect();
    format!("[{}]", p.join(","))
}

fn frames(text: &str, opts: &SessionOptions) -> Vec<gesturec::hands::landmarks::Frame> {
    let mut r = SessionReader::open(text.as_bytes(), "t.jsonl", opts).unwrap();
    let mut out = vec![];
    while let Some(f) = r.next_frame() {
        out.push(f);
    }
    r.finish().unwrap();
    out
}

#[test]
fn a_hand_reported_twice_is_merged_and_hands_keep_their_input_index() {
    let a = hand(0.3);
    let mut dup = a;
    for p in dup.iter_mut() {
        p[0] += 0.004; // 0.2 of this hand's size: MediaPipe's duplicate in frame 92 of the phone video
    }
    let other = hand(0.6);
    let line = format!(
        r#"{{"timestampMs":0,"landmarks":[{},{},{}]}}"#,
        objs(&a),
        objs(&dup),
        objs(&other)
    );
    let f = frames(&line, &SessionOptions::default());
    assert_eq!(
        f[0].hands.len(),
        2,
        "the duplicate is dropped, the other hand kept"
    );
    assert_eq!(f[0].input_index(0), 0);
    assert_eq!(
        f[0].input_index(1),
        2,
        "the kept hands name their place in the input line"
    );
    // Two distinct hands are never merged.
    let line = format!(
        r#"{{"timestampMs":0,"landmarks":[{},{}]}}"#,
        objs(&a),
        objs(&other)
    );
    let f = frames(&line, &SessionOptions::default());
    assert_eq!(f[0].hands.len(), 2);
    assert_eq!(f[0].input_index(1), 1);
}

#[test]
fn untimed_lines_and_the_legacy_dump_read_with_fps() {
    let a = hand(0.3);
    // The legacy mp.solutions.hands result as MessageToDict writes it, no timestamp.
    let legacy = format!(
        r#"{{"multi_hand_landmarks":[{{"landmark":{}}}],"multi_handedness":[{{"classification":[{{"index":1,"score":0.97,"label":"Right"}}]}}]}}"#,
        objs(&a)
    );
    let text = format!("{legacy}\n{legacy}\n{legacy}\n");
    let opts = SessionOptions {
        fps: Some(30.0),
        ..Default::default()
    };
    let f = frames(&text, &opts);
    assert_eq!(f.len(), 3);
    assert!(
        (f[2].t - 2.0 / 30.0).abs() < 1e-9,
        "line 2 at 2/30 s, got {}",
        f[2].t
    );
    assert_eq!(f[0].hands[0].handedness.as_deref(), Some("Right"));
    assert_eq!(f[0].hands[0].landmarks[3], a[3]);
    // Without --fps an untimed line is skipped with a hint to give it.
    let mut r =
        SessionReader::open(text.as_bytes(), "t.jsonl", &SessionOptions::default()).unwrap();
    while r.next_frame().is_some() {}
    let e = match r.finish() {
        Err(gesturec::Error::Rejected(d)) => format!("{d:?}"),
        other => panic!("expected a rejection, got {other:?}"),
    };
    assert!(e.contains("--fps"), "{e}");
}

/// A classifier that gives the labels of a script in turn (one per row, confidence 0.9).
struct Scripted(Vec<PoseLabel>, usize);
impl PoseClassifier for Scripted {
    fn feature_len(&self) -> usize {
        gesturec::hands::normalise::FEATURE_LEN
    }
    fn classify_batch(
        &mut self,
        _f: &[f32],
        n: usize,
    ) -> Result<Vec<f32>, gesturec::hands::pose::ClassifyError> {
        let mut out = vec![0.0; n * PoseLabel::COUNT];
        for k in 0..n {
            let l = self.0[self.1];
            self.1 += 1;
            out[k * PoseLabel::COUNT + l.index()] = 0.9;
            out[k * PoseLabel::COUNT + if l == PoseLabel::None { 1 } else { 0 }] = 0.1;
        }
        Ok(out)
    }
}

fn row(label: &str, lm: &Landmarks) -> String {
    let p: Vec<String> = lm
        .iter()
        .map(|p| format!("[{},{},{}]", p[0], p[1], p[2]))
        .collect();
    format!(
        r#"{{"label":"{label}","image_width":640,"image_height":480,"landmarks":[{}]}}"#,
        p.join(",")
    )
}

#[test]
fn eval_real_counts_labels_oov_and_calibration() {
    let h = hand(0.3);
    let text = [
        row("point", &h),
        row("point", &h),
        row("oov:rock", &h),
        row("oov:call", &h),
        row("mixed:three/ok", &h),
        "not json".to_string(),
    ]
    .join("\n");
    use PoseLabel::{None as N, Ok as K, Point as P};
    let mut clf = Scripted(vec![P, N, N, P, K], 0);
    let rep = evaluate_hands(text.as_bytes(), "t", &mut clf, 2).unwrap();
    assert_eq!(rep.skipped, 1);
    assert_eq!(rep.skipped_first.len(), 1);
    assert_eq!(rep.skipped_first[0].0, 6, "{:?}", rep.skipped_first);
    let acc = rep.accuracy();
    assert_eq!(acc, vec![(PoseLabel::Point, 0.5, 2)]);
    assert_eq!(rep.macro_accuracy(), Some(0.5));
    assert_eq!(
        rep.oov_called_pose(),
        (1, 2),
        "the `call` hand was called a pose"
    );
    // Two hands say little: the intervals are the shares' sampling uncertainty.
    assert_eq!(
        rep.oov_interval(),
        Some(gesturec::util::wilson_interval(1, 2, gesturec::util::Z95))
    );
    let (lo, hi) = rep.macro_interval().unwrap();
    assert!(lo < 0.2 && hi > 0.8, "macro 0.5 of two hands: {lo}..{hi}");
    let mixed = &rep.rows[&Expected::Mixed("three/ok".into())];
    assert_eq!(mixed.n, 1);
    // Four scored hands at confidence 0.9, two right: |0.5 - 0.9| = 0.4.
    assert!((rep.ece().unwrap() - 0.4).abs() < 1e-6, "{:?}", rep.ece());
}

#[test]
fn other_datasets_label_names_are_read_through_the_alias_table() {
    let h = hand(0.3);
    // HaGRID's and MediaPipe's names, another case and separators; two-hand and unsure
    // names stay unknown.
    let labels = [
        "like",
        "Thumb_Up",
        "thumbs-up",
        "peace_inverted",
        "stop inverted",
        "call",
        "no_gesture",
        "Closed_Fist",
        "FIST",
        "point",
        "hand_heart",
        "three3",
        "none",
        "None",
    ];
    let text: Vec<String> = labels.iter().map(|l| row(l, &h)).collect();
    let mut clf = Scripted(vec![PoseLabel::None; labels.len()], 0);
    let rep = evaluate_hands(text.join("\n").as_bytes(), "t", &mut clf, 4).unwrap();
    let n = |e: Expected| rep.rows.get(&e).map(|r| r.n).unwrap_or(0);
    assert_eq!(n(Expected::Pose(PoseLabel::ThumbUp)), 3);
    assert_eq!(n(Expected::Pose(PoseLabel::Two)), 1);
    assert_eq!(n(Expected::Pose(PoseLabel::Palm)), 1);
    assert_eq!(n(Expected::Pose(PoseLabel::Fist)), 2);
    assert_eq!(n(Expected::Pose(PoseLabel::Point)), 1);
    assert_eq!(n(Expected::Oov("call".into())), 1);
    assert_eq!(n(Expected::Oov("no_gesture".into())), 1);
    // `none` is no pose: scored as out of vocabulary, never in the macro accuracy.
    assert_eq!(n(Expected::Oov("none".into())), 2);
    assert_eq!(n(Expected::Pose(PoseLabel::None)), 0);
    assert_eq!(rep.skipped, 2, "{:?}", rep.skipped_first);
    assert!(rep.skipped_first[0]
        .1
        .contains("unknown label `hand_heart`"));
    assert!(rep.skipped_first[1].1.contains("unknown label `three3`"));
    // Every aliased hand is reported with the alias it came through; own names are not.
    assert_eq!(rep.aliases.values().sum::<u64>(), 10);
    assert_eq!(rep.aliases[&("like", "thumb_up".to_string())], 1);
    assert_eq!(rep.aliases[&("thumbs_up", "thumb_up".to_string())], 1);
    assert_eq!(rep.aliases[&("thumb_up", "thumb_up".to_string())], 1);
    assert_eq!(rep.aliases[&("fist", "fist".to_string())], 1);
    // Every alias names a label gesturec reads, and no alias shadows a gesturec name.
    for (k, v) in LABEL_ALIASES {
        assert!(Expected::parse(v).is_some(), "{k} -> {v}");
        assert!(Expected::parse(k).is_none(), "{k} is a gesturec name");
    }
}

#[test]
fn lines_without_an_image_size_take_the_given_one_or_are_skipped() {
    let h = hand(0.3);
    let sized = row("point", &h);
    let bare = sized.replace(r#""image_width":640,"image_height":480,"#, "");
    let half = sized.replace(r#""image_height":480,"#, "");
    assert_ne!(bare, sized);
    let text = [sized.as_str(), bare.as_str(), half.as_str()].join("\n");
    let run = |size: Option<(f64, f64)>| {
        let mut clf = Scripted(vec![PoseLabel::Point; 3], 0);
        let mut rows = Vec::new();
        let rep = evaluate_hands_with(text.as_bytes(), "t", &mut clf, 2, size, &mut |c| {
            rows.push(c.features.to_vec())
        })
        .unwrap();
        (rep, rows)
    };
    let (rep, _) = run(None);
    assert_eq!(rep.accuracy(), vec![(PoseLabel::Point, 1.0, 1)]);
    assert_eq!(rep.skipped, 2);
    assert!(
        rep.skipped_first[0].1.contains("--image-size"),
        "{:?}",
        rep.skipped_first
    );
    assert_eq!(rep.sized_by_option, 0);
    // With the line's own size: the same feature row as the sized line. A line that
    // gives only one of the two is still no hand.
    let (rep, rows) = run(Some((640.0, 480.0)));
    assert_eq!(rep.accuracy(), vec![(PoseLabel::Point, 1.0, 2)]);
    assert_eq!((rep.sized_by_option, rep.skipped), (1, 1));
    assert!(rep.skipped_first[0].1.contains("no `image_height`"));
    assert_eq!(rows[0], rows[1]);
    // Another size changes the aspect correction of the bare line only.
    let (_, rows) = run(Some((480.0, 480.0)));
    assert_ne!(rows[0], rows[1]);
}

#[test]
fn world_landmarks_tell_a_wrong_image_size() {
    // A hand 0.4 m by 0.3 m of world seen as the full width and height: a 4:3 image.
    let world: Vec<[f64; 3]> = (0..21)
        .map(|i| {
            let f = i as f64;
            [0.004 * (i % 5) as f64 - 0.01, 0.005 * f - 0.05, -0.001 * f]
        })
        .collect();
    let pts = |v: Vec<[f64; 3]>| {
        let p: Vec<String> = v
            .iter()
            .map(|p| format!("[{},{},{}]", p[0], p[1], p[2]))
            .collect();
        p.join(",")
    };
    let image: Vec<[f64; 3]> = world
        .iter()
        .map(|w| [0.5 + w[0] / 0.4, 0.5 + w[1] / 0.3, w[2] / 0.4])
        .collect();
    let line = |w: u32, h: u32| {
        format!(
            r#"{{"label":"point","image_width":{w},"image_height":{h},"landmarks":[{}],"world_landmarks":[{}]}}"#,
            pts(image.clone()),
            pts(world.clone())
        )
    };
    let check = |w: u32, h: u32, n: usize| {
        let text = vec![line(w, h); n].join("\n");
        let mut clf = Scripted(vec![PoseLabel::Point; n], 0);
        evaluate_hands(text.as_bytes(), "t", &mut clf, 4)
            .unwrap()
            .aspect_check()
    };
    let right = check(640, 480, 10).unwrap();
    assert_eq!(right.hands, 10);
    assert!((right.median_ratio - 1.0).abs() < 1e-9, "{right:?}");
    assert!(!right.disagrees);
    let wrong = check(1280, 720, 10).unwrap();
    assert!((wrong.median_ratio - 0.75).abs() < 1e-9, "{wrong:?}");
    assert!(wrong.disagrees);
    // 5 % off is within the tolerance; fewer than eight hands give no verdict.
    assert!(!check(672, 480, 10).unwrap().disagrees);
    assert_eq!(check(1280, 720, 7), None);
}

/// [`row`] with an `image` path.
fn row_in(label: &str, image: &str, lm: &Landmarks) -> String {
    let r = row(label, lm);
    format!(r#"{{"image":"{image}",{}"#, &r[1..])
}

#[test]
fn hands_are_broken_down_by_their_image_folder() {
    let h = hand(0.3);
    let text = [
        row_in("palm", "hagrid/stop/a.jpg", &h),
        row_in("palm", "hagrid/stop_inverted/b.jpg", &h),
        row_in("palm", r"hagrid\\stop_inverted\\c.jpg", &h),
        row_in("point", "hagrid/one/d.jpg", &h),
        row_in("point", "e.jpg", &h),
        row("point", &h),
    ]
    .join("\n");
    use PoseLabel::{Four as F, Palm as M, Point as P};
    let mut clf = Scripted(vec![M, F, M, P, P, P], 0);
    let rep = evaluate_hands(text.as_bytes(), "t", &mut clf, 4).unwrap();
    let palm = Expected::Pose(PoseLabel::Palm);
    let inv = &rep.folders[&(palm.clone(), "stop_inverted".to_string())];
    assert_eq!(
        (inv.n, inv.correct(&palm)),
        (2, 1),
        "back-slashed paths too"
    );
    assert_eq!(rep.folders[&(palm.clone(), "stop".to_string())].n, 1);
    // Hands without a folder are scored but not broken down.
    assert_eq!(rep.rows[&Expected::Pose(PoseLabel::Point)].n, 3);
    assert_eq!(rep.folders.len(), 3);
    // Only the labels whose hands come from more than one folder are shown split.
    let split: Vec<(String, String)> = rep
        .split_folders()
        .map(|(l, f, _)| (l.name(), f.to_string()))
        .collect();
    assert_eq!(
        split,
        vec![
            ("palm".to_string(), "stop".to_string()),
            ("palm".to_string(), "stop_inverted".to_string())
        ]
    );
    assert_eq!(rep.folders_dropped, 0);
}

#[test]
fn a_file_of_endless_folders_keeps_its_folder_rows_bounded() {
    let h = hand(0.3);
    let n = MAX_FOLDERS + 30;
    let long = "x".repeat(MAX_FOLDER_CHARS + 100);
    let mut text: Vec<String> = (0..n)
        .map(|k| row_in("palm", &format!("set/{long}{k}/i.jpg"), &h))
        .collect();
    text.push(row_in("palm", "set/short/i.jpg", &h));
    let mut clf = Scripted(vec![PoseLabel::Palm; n + 1], 0);
    let rep = evaluate_hands(text.join("\n").as_bytes(), "t", &mut clf, 64).unwrap();
    // Folder names are cut, so the long ones fall together into one row.
    assert_eq!(rep.folders.len(), 2);
    assert!(rep
        .folders
        .keys()
        .all(|(_, f)| f.chars().count() <= MAX_FOLDER_CHARS));
    assert_eq!(rep.rows[&Expected::Pose(PoseLabel::Palm)].n, n as u64 + 1);
    let distinct: Vec<String> = (0..n).map(|k| format!("set/f{k}/i.jpg")).collect();
    let text: Vec<String> = distinct.iter().map(|i| row_in("palm", i, &h)).collect();
    let mut clf = Scripted(vec![PoseLabel::Palm; n], 0);
    let rep = evaluate_hands(text.join("\n").as_bytes(), "t", &mut clf, 64).unwrap();
    assert_eq!(rep.folders.len(), MAX_FOLDERS);
    assert_eq!(rep.folders_dropped, 30);
    assert_eq!(rep.rows[&Expected::Pose(PoseLabel::Palm)].n, n as u64);
}

#[test]
fn a_file_of_endless_distinct_labels_keeps_its_rows_bounded() {
    let h = hand(0.3);
    let n = MAX_LABELS + 50;
    let text: Vec<String> = (0..n).map(|k| row(&format!("oov:shape{k}"), &h)).collect();
    let mut clf = Scripted(vec![PoseLabel::None; n], 0);
    let rep = evaluate_hands(text.join("\n").as_bytes(), "t", &mut clf, 64).unwrap();
    assert_eq!(rep.rows.len(), MAX_LABELS);
    assert_eq!(rep.skipped, 50);
    assert!(
        rep.skipped_first[0].1.contains("distinct"),
        "{:?}",
        rep.skipped_first
    );
    // A label already met is still read after the cap.
    let mut more = text.clone();
    more.push(row("oov:shape0", &h));
    let mut clf = Scripted(vec![PoseLabel::None; n + 1], 0);
    let rep = evaluate_hands(more.join("\n").as_bytes(), "t", &mut clf, 64).unwrap();
    assert_eq!(rep.rows[&Expected::Oov("shape0".into())].n, 2);
}

#[test]
fn unreadable_lines_are_counted_and_the_first_five_kept_with_their_reasons() {
    let h = hand(0.3);
    // A BOM and CRLF endings on good lines, then 40 bad lines of three kinds.
    let mut text = format!("\u{feff}{}\r\n", row("point", &h)).into_bytes();
    for k in 0..40 {
        match k % 3 {
            0 => text.extend_from_slice(b"{\"label\":\"point\""),
            1 => text.extend_from_slice(&[0xff, 0xfe, b'x']),
            _ => text.extend_from_slice(row("waving", &h).as_bytes()),
        }
        text.extend_from_slice(b"\r\n");
    }
    text.extend_from_slice(row("point", &h).as_bytes());
    let mut clf = Scripted(vec![PoseLabel::Point; 2], 0);
    let rep = evaluate_hands(&text[..], "t", &mut clf, 7).unwrap();
    assert_eq!(rep.skipped, 40);
    assert_eq!(rep.skipped_first.len(), SKIPPED_KEPT);
    let lines: Vec<u64> = rep.skipped_first.iter().map(|(l, _)| *l).collect();
    assert_eq!(lines, vec![2, 3, 4, 5, 6]);
    assert!(
        rep.skipped_first[0].1.starts_with("not JSON"),
        "{:?}",
        rep.skipped_first
    );
    assert_eq!(rep.skipped_first[1].1, "not UTF-8 text");
    assert!(rep.skipped_first[2].1.contains("unknown label `waving`"));
    assert_eq!(
        rep.accuracy(),
        vec![(PoseLabel::Point, 1.0, 2)],
        "both good lines read"
    );
}

#[test]
fn a_line_longer_than_any_hand_is_skipped_in_bounded_memory() {
    use std::io::Read;
    let h = hand(0.3);
    let good = format!("{}\n", row("point", &h));
    // 3 MiB of one line, then a good hand: the long line is skipped, the hand read.
    let long = std::io::repeat(b'x').take(3 << 20);
    let input = std::io::BufReader::new(long.chain(std::io::Cursor::new(format!("\n{good}"))));
    let mut clf = Scripted(vec![PoseLabel::Point], 0);
    let rep = evaluate_hands(input, "t", &mut clf, 4).unwrap();
    assert_eq!(rep.skipped, 1);
    assert_eq!(rep.skipped_first[0].0, 1);
    assert!(
        rep.skipped_first[0].1.starts_with("longer than"),
        "{:?}",
        rep.skipped_first
    );
    assert_eq!(rep.accuracy(), vec![(PoseLabel::Point, 1.0, 1)]);
}

#[test]
fn an_endless_line_ends_the_reading_with_an_error() {
    let input = std::io::BufReader::new(std::io::repeat(b'x'));
    let mut clf = Scripted(vec![], 0);
    let e = evaluate_hands(input, "endless", &mut clf, 4).unwrap_err();
    assert!(matches!(e, HandsError::NotHands(_)), "{e:?}");
    let e = e.to_string();
    assert!(e.contains("line 1") && e.contains("over-long lines"), "{e}");
}

#[test]
fn calibration_error_is_zero_when_confidence_matches_accuracy() {
    let c: Vec<(f32, bool)> = (0..100).map(|i| (0.75, i % 4 != 0)).collect();
    assert!(expected_calibration_error(&c, 15).unwrap() < 1e-6);
    let over: Vec<(f32, bool)> = (0..100).map(|i| (0.95, i % 2 == 0)).collect();
    assert!((expected_calibration_error(&over, 15).unwrap() - 0.45).abs() < 1e-6);
}

#[test]
fn session_manifest_parses() {
    let m = r#"{"format":"gesturec-real-session","session":"v.jsonl","image_size":[720,1280],"expect":["palm","yes"]}"#;
    let s = parse_session_spec(m, std::path::Path::new("/data")).unwrap();
    assert_eq!(s.session, std::path::PathBuf::from("/data/v.jsonl"));
    assert_eq!(s.image_size, Some((720.0, 1280.0)));
    assert_eq!(s.expect, vec!["palm".to_string(), "yes".to_string()]);
    assert!(parse_session_spec(r#"{"format":"other"}"#, std::path::Path::new(".")).is_err());
    // A frame rate must be a positive number (the fuzz target `real_hands` found `-0`).
    let with_fps = |f: &str| {
        parse_session_spec(
            &m.replace(r#""expect""#, &format!(r#""fps":{f},"expect""#)),
            std::path::Path::new("."),
        )
    };
    assert_eq!(with_fps("30").unwrap().fps, Some(30.0));
    assert_eq!(with_fps("null").unwrap().fps, None);
    for bad in ["0", "-0", "-5", "\"30\"", "[30]"] {
        let e = with_fps(bad).unwrap_err();
        assert!(e.contains("`fps`"), "{bad}: {e}");
    }
    let c = SessionCheck {
        name: "v".into(),
        expect: s.expect.clone(),
        got: vec![("palm".into(), 0.3), ("yes".into(), 5.6)],
    };
    assert!(c.exact());
    let c2 = SessionCheck {
        got: vec![
            ("palm".into(), 0.3),
            ("palm".into(), 2.0),
            ("yes".into(), 5.6),
        ],
        ..c
    };
    assert!(!c2.exact());
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(256))]
    /// Whatever the bytes (good hands, hands cut or flipped anywhere, noise), every
    /// non-blank line is either a hand or a counted skip, the kept reasons are the
    /// first ones in line order, and nothing panics.
    #[test]
    fn every_line_is_a_hand_or_a_counted_skip(
        parts in proptest::collection::vec(
            (0u8..4, proptest::collection::vec(proptest::prelude::any::<u8>(), 0..40), 0usize..400),
            0..30,
        ),
        batch in 1usize..5,
    ) {
        let good = row("two", &hand(0.3));
        let mut lines: Vec<Vec<u8>> = Vec::new();
        for (kind, noise, at) in &parts {
            let mut l = good.clone().into_bytes();
            match kind {
                0 => {}
                1 => l.truncate(*at % l.len()),
                2 => {
                    let i = *at % l.len();
                    l[i] = noise.first().copied().unwrap_or(0);
                }
                _ => l = noise.clone(),
            }
            l.retain(|b| *b != b'\n');
            lines.push(l);
        }
        let text = lines.join(&b'\n');
        let mut clf = Scripted(vec![PoseLabel::None; lines.len()], 0);
        let rep = evaluate_hands(&text[..], "p", &mut clf, batch).unwrap();
        let non_blank = non_blank_lines(&text);
        let hands: u64 = rep.rows.values().map(|r| r.n).sum();
        proptest::prop_assert_eq!(hands + rep.skipped, non_blank);
        proptest::prop_assert_eq!(rep.skipped_first.len() as u64, rep.skipped.min(SKIPPED_KEPT as u64));
        let numbers: Vec<u64> = rep.skipped_first.iter().map(|(l, _)| *l).collect();
        proptest::prop_assert!(numbers.windows(2).all(|w| w[0] < w[1]));
        proptest::prop_assert!(numbers.iter().all(|l| *l >= 1 && *l <= lines.len() as u64));
    }
}

#[test]
fn a_landmark_without_a_numeric_z_is_no_hand() {
    let h = hand(0.3);
    let flat: Vec<String> = h.iter().map(|p| format!("[{},{}]", p[0], p[1])).collect();
    let no_z = format!(
        r#"{{"label":"point","image_width":640,"image_height":480,"landmarks":[{}]}}"#,
        flat.join(",")
    );
    let text_z = row("point", &h).replace(&format!(",{}]", h[3][2]), r#","deep"]"#);
    assert_ne!(text_z, row("point", &h));
    let objects: Vec<String> = h
        .iter()
        .map(|p| {
            format!(
                r#"{{"x":{},"y":{},"z":{},"visibility":0.9}}"#,
                p[0], p[1], p[2]
            )
        })
        .collect();
    let objects = format!(
        r#"{{"label":"point","image_width":640,"image_height":480,"landmarks":[{}]}}"#,
        objects.join(",")
    );
    let text = [no_z, text_z, objects, row("point", &h)].join("\n");
    let mut clf = Scripted(vec![PoseLabel::Point; 2], 0);
    let rep = evaluate_hands(text.as_bytes(), "t", &mut clf, 4).unwrap();
    assert_eq!(rep.skipped, 2, "{:?}", rep.skipped_first);
    assert!(
        rep.skipped_first
            .iter()
            .all(|(_, why)| why.contains("z is required")),
        "{:?}",
        rep.skipped_first
    );
    assert_eq!(rep.accuracy(), vec![(PoseLabel::Point, 1.0, 2)]);
}
