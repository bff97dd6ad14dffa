//! Session input: both formats, every bad-input path, the camera extrinsic,
//! the image aspect ratio, and arbitrary lines never panicking.

use crate::mp_camera::mp_session_seen_by;
use gesturec::diagnostics::Diagnostics;
use gesturec::diagnostics::Error as SessionError;
use gesturec::hands::landmarks::{Frame, FrameKind};
use gesturec::hands::session::{SessionOptions, SessionReader, SessionReport, SkipReason};
use proptest::prelude::*;

const WS: &str = r#"{"format":"gesturec-session","version":1,"frame":"workspace"}"#;

fn lms_json(x0: f64) -> String {
    let pts: Vec<String> = (0..21)
        .map(|i| format!("[{},{},{}]", x0 + i as f64 * 0.01, 0.02 * i as f64, 0.1))
        .collect();
    format!("[{}]", pts.join(","))
}

fn frame_line(t: f64, x0: f64) -> String {
    format!(
        r#"{{"t":{t},"hands":[{{"handedness":"Left","score":0.97,"landmarks":{}}}]}}"#,
        lms_json(x0)
    )
}

fn read(text: &str) -> Result<(Vec<Frame>, SessionReport, Diagnostics), SessionError> {
    read_opts(text, &SessionOptions::default())
}

fn read_opts(
    text: &str,
    opts: &SessionOptions,
) -> Result<(Vec<Frame>, SessionReport, Diagnostics), SessionError> {
    let mut r = SessionReader::open(text.as_bytes(), "test.jsonl", opts)?;
    let mut frames = vec![];
    while let Some(f) = r.next_frame() {
        frames.push(f);
    }
    let (rep, d) = r.finish()?;
    Ok((frames, rep, d))
}

/// A session with one bad line (line 3) between good ones: checks the code,
/// the line number in the message, the skip count, and the good frames.
fn one_bad(bad: &str, reason: SkipReason) {
    let text = format!(
        "{WS}\n{}\n{bad}\n{}\n",
        frame_line(0.0, 0.0),
        frame_line(0.1, 0.0)
    );
    let (frames, rep, d) = read(&text).expect("session accepted");
    assert_eq!(frames.len(), 2, "{bad}");
    assert_eq!(rep.frames_read, 2);
    assert_eq!(rep.frames_skipped(), 1);
    assert_eq!(rep.skipped_for(reason), 1, "{bad}: {rep:?}");
    let errs: Vec<_> = d.iter().filter(|d| d.is_error()).collect();
    assert_eq!(errs.len(), 1, "{d:?}");
    assert_eq!(errs[0].code, reason.code(), "{bad}: {}", errs[0].message);
    assert!(
        errs[0].message.starts_with("line 3:"),
        "{}",
        errs[0].message
    );
    assert!(errs[0].help.is_some());
    assert!(rep.summary("s").contains(reason.code()));
    // Frame indices count the skipped frame.
    assert_eq!(frames[1].index, 2);
}

#[test]
fn good_workspace_session() {
    let text = format!(
        "{WS}\n{}\n{}\n",
        frame_line(0.0, 0.0),
        frame_line(0.033, 0.001)
    );
    let (frames, rep, d) = read(&text).unwrap();
    assert_eq!(frames.len(), 2);
    assert!(d.is_empty(), "{d:?}");
    assert_eq!(rep.frames_skipped(), 0);
    assert_eq!(frames[0].kind, FrameKind::Workspace);
    assert_eq!(frames[1].hands[0].landmarks[3], [0.031, 0.06, 0.1]);
    assert_eq!(frames[0].hands[0].handedness.as_deref(), Some("Left"));
}

#[test]
fn nan_and_infinity_are_skipped() {
    let nan = frame_line(0.05, 0.0).replacen("0.1]", "NaN]", 1);
    one_bad(&nan, SkipReason::NonFinite);
    let inf = frame_line(0.05, 0.0).replacen("0.1]", "1e999]", 1);
    one_bad(&inf, SkipReason::NonFinite);
    let null = frame_line(0.05, 0.0).replacen("0.1]", "null]", 1);
    one_bad(&null, SkipReason::NonFinite);
}

#[test]
fn wrong_landmark_count_is_skipped() {
    let short = frame_line(0.05, 0.0).replacen("[0,0,0.1],", "", 1);
    one_bad(&short, SkipReason::LandmarkCount);
}

#[test]
fn time_going_backwards_is_skipped() {
    one_bad(&frame_line(-1.0, 0.0), SkipReason::TimeBackwards);
}

#[test]
fn empty_hand_is_skipped() {
    one_bad(
        r#"{"t":0.05,"hands":[{"handedness":"Right","landmarks":[]}]}"#,
        SkipReason::EmptyHand,
    );
    one_bad(
        r#"{"t":0.05,"hands":[{"handedness":"Right"}]}"#,
        SkipReason::EmptyHand,
    );
}

#[test]
fn bad_json_and_bad_fields_are_skipped() {
    one_bad(r#"{"t":0.05,"hands":[}"#, SkipReason::BadJson);
    one_bad(r#"{"hands":[]}"#, SkipReason::BadField);
    one_bad(r#"{"t":"soon","hands":[]}"#, SkipReason::BadField);
    one_bad(r#"[1,2,3]"#, SkipReason::BadJson);
    one_bad(WS, SkipReason::ExtraHeader);
}

#[test]
fn truncated_last_line_is_skipped_and_counted() {
    let full = frame_line(0.1, 0.0);
    let text = format!(
        "{WS}\n{}\n{}",
        frame_line(0.0, 0.0),
        &full[..full.len() / 2]
    );
    let (frames, rep, d) = read(&text).unwrap();
    assert_eq!(frames.len(), 1);
    assert_eq!(rep.skipped_for(SkipReason::Truncated), 1);
    let e = d.iter().find(|d| d.code == "E0205").expect("E0205");
    assert!(
        e.message.starts_with("line 3:") && e.message.contains("last line"),
        "{}",
        e.message
    );
}

#[test]
fn unknown_fields_are_warned_once_and_ignored() {
    let extra = frame_line(0.05, 0.0).replacen("{\"t\"", "{\"mood\":\"happy\",\"t\"", 1);
    let extra2 = frame_line(0.06, 0.0).replacen("{\"t\"", "{\"mood\":\"sad\",\"t\"", 1);
    let text = format!("{WS}\n{extra}\n{extra2}\n");
    let (frames, rep, d) = read(&text).unwrap();
    assert_eq!(frames.len(), 2, "frames with unknown fields are kept");
    assert_eq!(rep.frames_skipped(), 0);
    assert_eq!(rep.lines_with_unknown_fields, 2);
    let w: Vec<_> = d.iter().filter(|d| d.code == "W0201").collect();
    assert_eq!(w.len(), 1, "once per field");
    assert!(w[0].message.contains("`mood`") && w[0].message.starts_with("line 2:"));
}

#[test]
fn wholly_malformed_files_are_rejected() {
    for text in [
        "",
        "\n\n",
        "hello\n",
        "[1,2]\n",
        "{\"x\":1}\n",
        "{\"format\":\"other\",\"version\":1,\"frame\":\"image\"}\n",
    ] {
        match read(text) {
            Err(SessionError::Rejected(d)) => assert!(d.has_errors(), "{text:?}"),
            other => panic!("{text:?} accepted: {:?}", other.map(|x| x.1)),
        }
    }
    // A valid header but every frame line broken: rejected, E0200, with the line diagnostics.
    let text = format!("{WS}\nnot json\n{{\"t\":1}}\n");
    match read(&text) {
        Err(SessionError::Rejected(d)) => {
            assert!(d.iter().any(|d| d.code == "E0200"));
            assert!(d.iter().any(|d| d.code == "E0201"));
        }
        other => panic!("accepted: {:?}", other.map(|x| x.1)),
    }
    // Header errors.
    for h in [
        r#"{"format":"gesturec-session","version":2,"frame":"workspace"}"#,
        r#"{"format":"gesturec-session","version":1,"frame":"moon"}"#,
        r#"{"format":"gesturec-session","version":1,"frame":"camera"}"#,
        r#"{"format":"gesturec-session","version":1,"frame":"camera","camera_to_workspace":[[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}"#,
    ] {
        match read(&format!("{h}\n{}\n", frame_line(0.0, 0.0))) {
            Err(SessionError::Rejected(d)) => assert_eq!(d.0[0].code, "E0210", "{h}"),
            other => panic!("{h} accepted: {:?}", other.map(|x| x.1)),
        }
    }
}

#[test]
fn header_only_session_is_empty_but_valid() {
    let (frames, rep, _) = read(&format!("{WS}\n")).unwrap();
    assert!(frames.is_empty());
    assert_eq!(rep.frames_read, 0);
}

#[test]
fn camera_extrinsic_is_applied() {
    // Camera 1 m above the table looking down: x_ws = x_cam + 0.5, y_ws = -y_cam, z_ws = 1 - z_cam.
    let h = r#"{"format":"gesturec-session","version":1,"frame":"camera","camera_to_workspace":[[1,0,0,0.5],[0,-1,0,0],[0,0,-1,1],[0,0,0,1]]}"#;
    let (frames, _, d) = read(&format!("{h}\n{}\n", frame_line(0.0, 0.0))).unwrap();
    assert!(d.is_empty(), "{d:?}");
    assert_eq!(frames[0].kind, FrameKind::Workspace);
    let p = frames[0].hands[0].landmarks[2]; // camera (0.02, 0.04, 0.1)
    assert!(
        (p[0] - 0.52).abs() < 1e-12 && (p[1] + 0.04).abs() < 1e-12 && (p[2] - 0.9).abs() < 1e-12,
        "{p:?}"
    );
}

#[test]
fn image_aspect_ratio_scales_x() {
    let h = r#"{"format":"gesturec-session","version":1,"frame":"image","image_width":1280,"image_height":720}"#;
    let (frames, _, _) = read(&format!("{h}\n{}\n", frame_line(0.0, 0.0))).unwrap();
    assert_eq!(frames[0].kind, FrameKind::Image);
    let p = frames[0].hands[0].landmarks[2];
    assert!((p[0] - 0.02 * 1280.0 / 720.0).abs() < 1e-12 && (p[1] - 0.04).abs() < 1e-12);
    // The option overrides the header.
    let opts = SessionOptions {
        image_size: Some((100.0, 100.0)),
        ..Default::default()
    };
    let (frames, _, _) = read_opts(&format!("{h}\n{}\n", frame_line(0.0, 0.0)), &opts).unwrap();
    assert!((frames[0].hands[0].landmarks[2][0] - 0.02).abs() < 1e-12);
}

fn mp_hand_objs(x0: f64) -> String {
    let pts: Vec<String> = (0..21)
        .map(|i| {
            format!(
                r#"{{"x":{},"y":{},"z":{},"visibility":0}}"#,
                x0 + i as f64 * 0.01,
                0.5 + 0.01 * i as f64,
                -0.01
            )
        })
        .collect();
    format!("[{}]", pts.join(","))
}

#[test]
fn mediapipe_js_field_names() {
    let line = |ms: f64, hands: &str, cats: &str| {
        format!(
            r#"{{"timestampMs":{ms},"landmarks":{hands},"worldLandmarks":[],"handedness":{cats}}}"#
        )
    };
    let cat = r#"[[{"score":0.98,"index":0,"categoryName":"Right","displayName":"Right"}]]"#;
    let text = format!(
        "{}\n{}\n{}\n",
        line(1000.0, &format!("[{}]", mp_hand_objs(0.3)), cat),
        line(1033.0, "[]", "[]"),
        line(
            1066.0,
            &format!("[{},{}]", mp_hand_objs(0.3), mp_hand_objs(0.6)),
            "[]"
        )
    );
    let (frames, rep, d) = read(&text).unwrap();
    assert!(d.is_empty(), "{d:?}");
    assert_eq!(rep.frames_read, 3);
    assert_eq!(frames[0].kind, FrameKind::Image);
    assert_eq!(frames[0].t, 0.0);
    assert!((frames[2].t - 0.066).abs() < 1e-9);
    assert_eq!(frames[0].hands[0].handedness.as_deref(), Some("Right"));
    assert_eq!(frames[0].hands[0].score, Some(0.98));
    assert!(frames[1].hands.is_empty());
    assert_eq!(frames[2].hands.len(), 2);
    assert_eq!(frames[2].hands[1].landmarks[1], [0.61, 0.51, -0.01]);
    // The deprecated `handednesses`.
    let text = format!(
        r#"{{"timestampMs":5,"landmarks":[{}],"handednesses":{cat}}}"#,
        mp_hand_objs(0.0)
    );
    let (frames, _, _) = read(&text).unwrap();
    assert_eq!(frames[0].hands[0].handedness.as_deref(), Some("Right"));
}

#[test]
fn mediapipe_python_field_names_and_bad_lines() {
    let cat = r#"[[{"score":0.9,"index":1,"category_name":"Left","display_name":"Left"}]]"#;
    let good = |ms: u32| {
        format!(
            r#"{{"timestamp_ms":{ms},"hand_landmarks":[{}],"hand_world_landmarks":[],"handedness":{cat}}}"#,
            mp_hand_objs(0.1)
        )
    };
    let short = r#"{"timestamp_ms":40,"hand_landmarks":[[{"x":0,"y":0,"z":0}]]}"#.to_string();
    let back = good(10);
    let nan = good(60).replacen("\"z\":-0.01", "\"z\":NaN", 1);
    let text = format!("{}\n{short}\n{back}\n{nan}\n{}\n", good(20), good(80));
    let (frames, rep, d) = read(&text).unwrap();
    assert_eq!(frames.len(), 2);
    assert_eq!(frames[0].hands[0].handedness.as_deref(), Some("Left"));
    assert_eq!(rep.skipped_for(SkipReason::LandmarkCount), 1);
    assert_eq!(rep.skipped_for(SkipReason::TimeBackwards), 1);
    assert_eq!(rep.skipped_for(SkipReason::NonFinite), 1);
    let lines: Vec<&str> = d
        .iter()
        .map(|d| d.message.split(':').next().unwrap_or(""))
        .collect();
    assert_eq!(lines, vec!["line 2", "line 3", "line 4"]);
    assert!(
        (frames[1].t - 0.06).abs() < 1e-9,
        "time is relative to the first frame"
    );
}

#[test]
fn too_many_errors_are_capped_but_counted() {
    let mut text = format!("{WS}\n{}\n", frame_line(0.0, 0.0));
    for _ in 0..50 {
        text.push_str("garbage\n");
    }
    let (_, rep, d) = read(&text).unwrap();
    assert_eq!(rep.skipped_for(SkipReason::BadJson), 50);
    assert_eq!(
        d.iter().filter(|d| d.code == "E0201").count(),
        gesturec::hands::session::MAX_DIAGNOSTICS_PER_CODE
    );
    assert!(d
        .iter()
        .any(|d| d.code == "W0209" && d.message.contains("40 more")));
}

#[test]
fn overlong_line_is_skipped() {
    let long = format!(
        "{{\"t\":0.05,\"hands\":[],\"pad\":\"{}\"}}",
        "x".repeat(gesturec::hands::session::MAX_LINE + 10)
    );
    one_bad(&long, SkipReason::LineTooLong);
}

#[test]
fn fast_path_and_serde_path_agree() {
    use gesturec::hands::session::fast::{parse_frame, FastFrame};
    let line = format!(
        r#"{{"hands":[{{"score":0.5,"landmarks":{},"handedness":"Right"}}], "t" : 1.2345e0}}"#,
        lms_json(0.123456789012345)
    );
    let mut ff = FastFrame::default();
    assert!(parse_frame(line.as_bytes(), &mut ff));
    // The same line through the serde path (an unknown field forces it).
    let slow = line.replacen("\"t\"", "\"zz\":0,\"t\"", 1);
    let (frames, _, _) = read(&format!("{WS}\n{slow}\n")).unwrap();
    assert_eq!(frames[0].t, ff.t);
    assert_eq!(frames[0].hands[0].landmarks, ff.hands[0].landmarks);
    for bad in [
        "{\"t\":01,\"hands\":[]}",
        "{\"t\":1.,\"hands\":[]}",
        "{\"t\":1,\"hands\":[]} x",
        "{\"t\":-,\"hands\":[]}",
    ] {
        assert!(!parse_frame(bad.as_bytes(), &mut ff), "{bad}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_lines_never_panic(lines in proptest::collection::vec(
        prop_oneof![
            ".*",
            "\\{\"t\":[-0-9.eE+]{0,8},\"hands\":\\[.{0,40}\\]\\}",
            "\\{\"timestampMs\":[0-9]{1,4},\"landmarks\":\\[\\[.{0,30}\\]\\]\\}",
        ], 0..8),
        header in prop_oneof![Just(WS.to_string()), Just(String::new()), ".*"]) {
        let mut text = header;
        for l in &lines {
            text.push('\n');
            text.push_str(l);
        }
        let _ = read(&text);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let mut text = WS.as_bytes().to_vec();
        text.push(b'\n');
        text.extend(bytes);
        if let Ok(mut r) = SessionReader::open(&text[..], "fuzz", &SessionOptions::default()) {
            while r.next_frame().is_some() {}
            let _ = r.finish();
        }
    }
}

#[test]
fn mediapipe_with_calibration_gives_workspace_frames() {
    use gesturec::hands::session::Calibration;
    // A hand in camera coordinates (metres), 0.5 m in front of the camera.
    let world: Vec<[f64; 3]> = (0..21)
        .map(|i| {
            [
                0.004 * i as f64 - 0.04,
                0.003 * (i % 5) as f64 - 0.006,
                0.001 * (i % 3) as f64,
            ]
        })
        .collect();
    let centre = [0.05, -0.02, 0.5];
    let (fx, fy, cx, cy, w, h) = (600.0, 600.0, 320.0, 240.0, 640.0, 480.0);
    let wm = world.iter().fold([0.0; 3], |a, p| {
        [a[0] + p[0] / 21.0, a[1] + p[1] / 21.0, a[2] + p[2] / 21.0]
    });
    let cam: Vec<[f64; 3]> = world
        .iter()
        .map(|p| {
            [
                centre[0] + p[0] - wm[0],
                centre[1] + p[1] - wm[1],
                centre[2] + p[2] - wm[2],
            ]
        })
        .collect();
    // Weak-perspective image of the hand (all points at the centre's depth).
    let img: Vec<[f64; 2]> = cam
        .iter()
        .map(|p| {
            [
                (fx * p[0] / centre[2] + cx) / w,
                (fy * p[1] / centre[2] + cy) / h,
            ]
        })
        .collect();
    let obj = |v: &[[f64; 3]]| {
        v.iter()
            .map(|p| format!(r#"{{"x":{},"y":{},"z":{}}}"#, p[0], p[1], p[2]))
            .collect::<Vec<_>>()
            .join(",")
    };
    let img3: Vec<[f64; 3]> = img.iter().map(|p| [p[0], p[1], 0.0]).collect();
    let line = format!(
        r#"{{"timestampMs":0,"landmarks":[[{}]],"worldLandmarks":[[{}]]}}"#,
        obj(&img3),
        obj(&world)
    );
    let cal = Calibration::from_json(
        r#"{"camera_to_workspace":[[1,0,0,0.4],[0,-1,0,0],[0,0,-1,0.8],[0,0,0,1]],"fx":600,"fy":600,"cx":320,"cy":240,"image_width":640,"image_height":480}"#,
    )
    .unwrap();
    let opts = SessionOptions {
        calibration: Some(cal),
        ..Default::default()
    };
    let (frames, _, d) = read_opts(&format!("{line}\n"), &opts).unwrap();
    assert!(d.is_empty(), "{d:?}");
    assert_eq!(frames[0].kind, FrameKind::Workspace);
    for (got, c) in frames[0].hands[0].landmarks.iter().zip(&cam) {
        let want = [c[0] + 0.4, -c[1], 0.8 - c[2]];
        for k in 0..3 {
            assert!((got[k] - want[k]).abs() < 1e-6, "{got:?} vs {want:?}");
        }
    }
    // Without worldLandmarks a calibrated session skips the frame (E0207).
    let bare = format!(r#"{{"timestampMs":0,"landmarks":[[{}]]}}"#, obj(&img3));
    let opts2 = SessionOptions {
        calibration: opts.calibration.clone(),
        ..Default::default()
    };
    assert!(
        matches!(read_opts(&format!("{bare}\n"), &opts2), Err(SessionError::Rejected(d)) if d.iter().any(|d| d.code == "E0207"))
    );
    assert_eq!(Calibration::from_json("{}").unwrap_err().code, "E0211");
}

fn w0215(d: &Diagnostics) -> Vec<String> {
    d.iter()
        .filter(|d| d.code == "W0215")
        .map(|d| format!("{} / {}", d.message, d.help.clone().unwrap_or_default()))
        .collect()
}

#[test]
fn a_missing_or_swapped_image_size_is_caught_by_the_world_landmarks() {
    let text = mp_session_seen_by(720.0, 1280.0, 40);
    let size = |w: f64, h: f64| SessionOptions {
        image_size: Some((w, h)),
        ..Default::default()
    };
    // No size: read as square, the hands are squashed; the warning names the ratio and a size.
    let (frames, _, d) = read(&text).unwrap();
    assert_eq!(frames.len(), 40, "it only advises: every frame is kept");
    let w = w0215(&d);
    assert_eq!(w.len(), 1, "once: {w:?}");
    assert!(
        w[0].contains("9:16") && w[0].contains("--image-size 720x1280"),
        "{w:?}"
    );
    assert!(w[0].starts_with("line 30:"), "after 30 hands: {w:?}");
    // The right size: nothing to say, and the frames are those of the corrected reading.
    let (right, _, d) = read_opts(&text, &size(720.0, 1280.0)).unwrap();
    assert!(w0215(&d).is_empty(), "{:?}", w0215(&d));
    // A swapped size is caught too.
    let (_, _, d) = read_opts(&text, &size(1280.0, 720.0)).unwrap();
    let w = w0215(&d);
    assert!(
        w.len() == 1 && w[0].contains("1280x720") && w[0].contains("disagrees"),
        "{w:?}"
    );
    // A square camera read without a size: no warning.
    let (_, _, d) = read(&mp_session_seen_by(480.0, 480.0, 40)).unwrap();
    assert!(w0215(&d).is_empty(), "{:?}", w0215(&d));
    // A session shorter than the probe: the verdict at the end, from its 10 hands.
    let (_, _, d) = read(&mp_session_seen_by(640.0, 480.0, 10)).unwrap();
    let w = w0215(&d);
    assert!(
        w.len() == 1 && w[0].contains("4:3") && w[0].contains("from 10 hands"),
        "{w:?}"
    );
    // Too few hands to tell: no warning.
    let (_, _, d) = read(&mp_session_seen_by(640.0, 480.0, 5)).unwrap();
    assert!(w0215(&d).is_empty());
    // The warning changes no frame: the squashed reading is the square one.
    let (square, _, _) = read_opts(&text, &size(1000.0, 1000.0)).unwrap();
    let (plain, _, _) = read(&text).unwrap();
    assert_eq!(
        square
            .iter()
            .map(|f| f.hands[0].landmarks)
            .collect::<Vec<_>>(),
        plain
            .iter()
            .map(|f| f.hands[0].landmarks)
            .collect::<Vec<_>>()
    );
    assert_ne!(right[0].hands[0].landmarks, plain[0].hands[0].landmarks);
}
