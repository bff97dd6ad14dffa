//! End to end with the trained model: `synth` of a script → session → tokens
//! equal the script's tokens (terminals exactly, payloads within tolerance),
//! for a few scripts and seeds; and `classify`-style use on image frames.

use gesturec::hands::check::Tolerance;
use gesturec::hands::classify::OnnxClassifier;
use gesturec::hands::pipeline::{tokens_from_reader, PipelineOptions};
use gesturec_lab::eval::{compare, eval_scene};
use gesturec_lab::synth::{synth_session_from_script, SessionConfig};

const SCRIPTS: [&str; 3] = [
    "loop palm (0.42, 0.10)\n  branch pinch 0.04\n    point @cube_small\n    point @box\n  end\nend\n",
    "loop\n  point @ball point (0.3, 0.0)\nend\nten two yes\n",
    "branch yes\n  point @cyl three undo point @plate\nend\nbranch no\n  point @box point @cube_large\nend\n",
];

#[test]
fn synthesized_scripts_give_their_tokens() {
    let scene = eval_scene();
    let mut clf = OnnxClassifier::embedded().expect("built-in model");
    let mut exact = 0;
    let mut total = 0;
    for (k, script) in SCRIPTS.iter().enumerate() {
        for seed in [11u64, 12] {
            let expected = gesturec::language::lexer::lex(script).unwrap();
            let mut buf = Vec::new();
            let rep = synth_session_from_script(
                script,
                Some(&scene),
                &SessionConfig::new(seed),
                &mut buf,
            )
            .unwrap();
            let out =
                tokens_from_reader(&buf[..], "e2e", &mut clf, &PipelineOptions::default()).unwrap();
            let o = compare(
                k as u64,
                script,
                &expected,
                &rep.tokens,
                &out.tokens,
                &out.emitted_at,
                &scene,
                &Tolerance::default(),
            );
            eprintln!("script {k} seed {seed}: {:?}", o.problems);
            total += 1;
            if o.exact() {
                exact += 1;
            }
        }
    }
    // The evaluation (docs/session.md) measures 98.5-99.5 % exact on 200 sessions
    // (100 % same terminals); this small sample must be all exact.
    assert_eq!(exact, total, "{exact}/{total} exact");
}

/// What a webcam sees gives the scripted terminals (one token may be missed: a webcam
/// across the table is the weakest view, 66–76 % of 200 webcam sessions exact,
/// docs/model.md), and a selfie-mirrored view gives exactly the same probabilities and
/// terminals as the plain one (chirality comes from the geometry, never from handedness
/// labels or the image's left and right).
#[test]
fn webcam_sessions_give_the_terminals_and_mirroring_changes_nothing() {
    use gesturec::hands::pipeline::classify_reader;
    use gesturec_lab::synth::Webcam;
    let scene = eval_scene();
    let mut clf = OnnxClassifier::embedded().expect("built-in model");
    let script = SCRIPTS[0];
    let mut probs: Vec<Vec<f32>> = Vec::new();
    let mut terminals = Vec::new();
    for mirror in [false, true] {
        let mut cfg = SessionConfig::new(21);
        cfg.webcam = Some(Webcam {
            mirror,
            ..Webcam::default()
        });
        let mut buf = Vec::new();
        synth_session_from_script(script, Some(&scene), &cfg, &mut buf).unwrap();
        let out =
            tokens_from_reader(&buf[..], "webcam", &mut clf, &PipelineOptions::default()).unwrap();
        let got: Vec<_> = out.tokens.iter().map(|t| t.terminal).collect();
        let want: Vec<_> = gesturec::language::lexer::lex(script)
            .unwrap()
            .iter()
            .map(|t| t.terminal)
            .collect();
        assert!(
            gesturec::util::edit_distance_of(&got, &want) <= 1,
            "mirror {mirror}: got {got:?}, scripted {want:?}"
        );
        terminals.push(got);
        assert!(
            out.tokens
                .iter()
                .all(|t| t.payload == gesturec::language::token::Payload::None),
            "image frames carry no payloads"
        );
        let mut p = Vec::new();
        classify_reader(
            &buf[..],
            "webcam",
            &mut clf,
            &PipelineOptions::default(),
            |c| {
                for row in c.probs {
                    p.extend_from_slice(row);
                }
            },
        )
        .unwrap();
        probs.push(p);
    }
    assert_eq!(
        terminals[0], terminals[1],
        "mirroring changes the terminals"
    );
    assert_eq!(probs[0].len(), probs[1].len());
    assert!(!probs[0].is_empty());
    let worst = probs[0]
        .iter()
        .zip(&probs[1])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(
        worst < 1e-4,
        "mirrored view changes a probability by {worst}"
    );
}

/// The same webcam view written as MediaPipe HandLandmarker results (Tasks API JSON
/// lines, no header) reads without complaint and gives the scripted terminals.
#[test]
fn mediapipe_format_sessions_give_the_terminals() {
    use gesturec_lab::synth::Webcam;
    let scene = eval_scene();
    let mut clf = OnnxClassifier::embedded().expect("built-in model");
    let (mut wrong_sessions, mut wrong_tokens, mut scripted) = (0usize, 0usize, 0usize);
    for (k, script) in SCRIPTS.iter().enumerate() {
        let mut cfg = SessionConfig::new(31 + k as u64);
        cfg.webcam = Some(Webcam {
            mirror: k % 2 == 1,
            ..Webcam::default()
        });
        cfg.mediapipe = true;
        let mut buf = Vec::new();
        let rep = synth_session_from_script(script, Some(&scene), &cfg, &mut buf).unwrap();
        let text = String::from_utf8(buf.clone()).unwrap();
        assert!(text.starts_with("{\"timestampMs\":"), "{}", &text[..80]);
        assert_eq!(text.lines().count() as u64, rep.written);
        let out = tokens_from_reader(&buf[..], "mediapipe", &mut clf, &PipelineOptions::default())
            .unwrap();
        assert_eq!(out.report.frames_read, rep.written);
        assert_eq!(out.report.frames_skipped(), 0);
        assert_eq!(out.report.lines_with_unknown_fields, 0);
        let got: Vec<_> = out.tokens.iter().map(|t| t.terminal.keyword()).collect();
        let want: Vec<_> = gesturec::language::lexer::lex(script)
            .unwrap()
            .iter()
            .map(|t| t.terminal.keyword())
            .collect();
        if got != want {
            eprintln!("webcam script {k}: got {got:?}, scripted {want:?}");
            wrong_sessions += 1;
        }
        wrong_tokens += gesturec::util::edit_distance_of(&got, &want);
        scripted += want.len();
    }
    // The reading is exact (above). The tokens of a webcam across the table are the
    // pipeline's weakest view since the hands were remade after real people's
    // (docs/model.md, "Real hands"; 66 % of 200 webcam sessions exact with the image
    // frames' own threshold, docs/session.md): at most one session and one token in
    // twenty may differ (all of these sessions are exact at the default 0.55).
    assert!(
        wrong_sessions <= 1,
        "{wrong_sessions} of {} webcam sessions differ",
        SCRIPTS.len()
    );
    assert!(
        wrong_tokens * 20 <= scripted,
        "{wrong_tokens} of {scripted} webcam tokens differ"
    );
}

/// The shipped model keeps the "shh" boundary (docs/model.md, "Session 8"): a raised digit 1
/// shown to a webcam palm first is `point`, the same hand seen edge-on (MediaPipe's
/// flattened depth) is `none`, and a level point seen edge-on stays `point`.
#[test]
fn the_model_tells_a_raised_digit_one_from_the_shh_hand() {
    use gesturec::hands::landmarks::FrameKind;
    use gesturec::hands::normalise::features;
    use gesturec::hands::pose::{PoseClassifier, PoseLabel};
    use gesturec_lab::handmodel::*;
    let mut clf = OnnxClassifier::embedded().expect("built-in model");
    let mut rng = Rng::new(21);
    let mut called = |hand: &Hand, view: V3, rng: &mut Rng| -> PoseLabel {
        let lm = hand.landmarks();
        let mut cam = Camera::facing(rng, lm[9], hand.dir_to_world(normalize(view))).unwrap();
        cam.z_scale = 0.45;
        cam.raw_aspect = false;
        let img = cam.project(&lm, rng, 0.0).unwrap();
        let f = features(&img, FrameKind::Image.up()).unwrap();
        let p = clf.classify_batch(&f, 1).unwrap();
        let k = (0..PoseLabel::COUNT)
            .max_by(|&a, &b| p[a].total_cmp(&p[b]))
            .unwrap();
        PoseLabel::ALL[k]
    };
    let (mut facing, mut edge, mut level, n) = (0, 0, 0, 60);
    for _ in 0..n {
        let palm = rng.range(0.08, 0.1);
        let an = Anatomy::sample(&mut rng, palm);
        let (art, _) = sample_articulation(&mut rng, &an, PoseLabel::Point);
        let ray = ray_direction(&an, &art);
        let up = Hand {
            anatomy: an.clone(),
            art,
            wrist: [0.4, 0.0, 0.3],
            rot: rotation_between(ray, [0.0, 0.0, 1.0]),
            left: false,
        };
        facing += usize::from(called(&up, [-0.2, 0.28, 0.92], &mut rng) == PoseLabel::Point);
        edge += usize::from(called(&up, [-1.0, 0.1, 0.05], &mut rng) == PoseLabel::None);
        // Level, pointing across the image, seen from the side of the palm's edge.
        let mut flat = up.clone();
        flat.rot = rotation_between(ray, [1.0, 0.0, -0.2]);
        let side = normalize(reject([0.0, -1.0, 0.0], flat.dir_to_world([0.0, 0.0, 1.0])));
        let local_side = mat_vec(&transpose(&flat.rot), side);
        level += usize::from(called(&flat, local_side, &mut rng) == PoseLabel::Point);
    }
    eprintln!(
        "facing → point {facing}/{n}, edge-on → none {edge}/{n}, level edge-on → point {level}/{n}"
    );
    assert!(
        facing * 10 >= n * 9,
        "a raised digit 1 facing the camera: {facing}/{n} point"
    );
    assert!(edge * 10 >= n * 8, "the shh hand: {edge}/{n} none");
    assert!(
        level * 10 >= n * 8,
        "a level point seen edge-on: {level}/{n} point"
    );
}
