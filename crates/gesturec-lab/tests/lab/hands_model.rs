//! Plausibility of the kinematic hand model (src/handmodel.rs).
use gesturec::hands::pose::PoseLabel;
use gesturec_lab::handmodel::*;

#[test]
fn bones_scale_with_hand_size_and_stay_anatomical() {
    let mut rng = Rng::new(11);
    for _ in 0..200 {
        let palm = rng.range(0.06, 0.125);
        let an = Anatomy::sample(&mut rng, palm);
        // fingers: the middle finger is the longest, the pinky the shortest
        let len = |k: usize| an.bones[k].iter().sum::<f64>();
        assert!(len(2) > len(4), "middle finger shorter than pinky");
        for k in 0..5 {
            let l = len(k) / palm;
            assert!((0.6..1.25).contains(&l), "finger {k} is {l} palm lengths");
        }
        let width = norm(sub(an.knuckles[0], an.knuckles[3])) / palm;
        assert!((0.55..0.9).contains(&width), "knuckle width {width}");
    }
}

#[test]
fn every_label_gives_finite_hands_within_joint_limits() {
    let mut rng = Rng::new(5);
    for label in PoseLabel::ALL {
        for _ in 0..50 {
            let an = Anatomy::sample(&mut rng, 0.09);
            let (art, side) = sample_articulation(&mut rng, &an, label);
            for f in &art.fingers {
                let c = f.clamp();
                assert_eq!(*f, c, "{label:?}: a finger outside its joint limits");
            }
            let left = rng.chance(0.5);
            let rot = sample_orientation(&mut rng, &an, &art, label, side, left);
            let h = Hand {
                anatomy: an.clone(),
                art,
                wrist: [0.4, 0.0, 0.2],
                rot,
                left: false,
            };
            let lm = h.landmarks();
            assert!(lm.iter().flatten().all(|v| v.is_finite()));
            // bone lengths are kept by posing
            let d = norm(sub(lm[6], lm[5]));
            assert!((d - an.bones[1][0]).abs() < 1e-9);
            // no fingertip further from the wrist than a hand length
            for tip in [4, 8, 12, 16, 20] {
                assert!(
                    norm(sub(lm[tip], lm[0])) < 2.2 * an.palm,
                    "{label:?}: tip {tip} too far"
                );
            }
        }
    }
}

#[test]
fn orientation_ranges_hold() {
    let mut rng = Rng::new(9);
    let mut steep = 0;
    for _ in 0..100 {
        let an = Anatomy::sample(&mut rng, 0.09);
        for (label, sign) in [(PoseLabel::ThumbUp, 1.0), (PoseLabel::ThumbDown, -1.0)] {
            let (art, side) = sample_articulation(&mut rng, &an, label);
            let left = rng.chance(0.5);
            let rot = sample_orientation(&mut rng, &an, &art, label, side, left);
            let h = Hand {
                anatomy: an.clone(),
                art,
                wrist: [0.0; 3],
                rot,
                left,
            };
            let lm = h.landmarks();
            let t = normalize(sub(lm[4], lm[2]));
            // Either the fist held as real people do (the world's up near the recipe's axis in
            // the hand frame, i.e. in the features), or the thumb itself near vertical.
            let f = gesturec::hands::normalise::features(&lm, [0.0, 0.0, 1.0]).unwrap();
            let o = gesturec::hands::normalise::layout::UP;
            let up_in_hand = [f[o] as f64, f[o + 1] as f64, f[o + 2] as f64];
            let axis = normalize(if sign > 0.0 {
                THUMB_UP_AXIS
            } else {
                THUMB_DOWN_AXIS
            });
            let level = dot(up_in_hand, axis) > 31f64.to_radians().cos();
            let vertical = sign * t[2] > THUMB_MAX_LEAN.cos() - 1e-9;
            assert!(
                level || vertical,
                "{label:?}: up in the hand frame {up_in_hand:?}, thumb at z {}",
                t[2]
            );
            // Either way the fingers are near level: never a fist held up or hanging
            // (unless the thumb lies too close to the fingers for both, rare).
            let fingers = h.dir_to_world([0.0, 1.0, 0.0]);
            if fingers[2].abs() > THUMB_MAX_FINGER_RISE + 1e-9 {
                steep += 1;
            }
            // And the thumb points up (down), never sideways.
            assert!(
                sign * t[2] > THUMB_MAX_LEAN.cos() - 1e-9,
                "{label:?}: thumb at z {}",
                t[2]
            );
        }
    }
    assert!(
        steep <= 4,
        "{steep} of 200 thumbs-ups/downs with the fingers steep"
    );
}

#[test]
fn noise_is_millimetres_and_projection_is_image_normalised() {
    let mut rng = Rng::new(2);
    let an = Anatomy::average(0.09);
    let (art, _) = sample_articulation(&mut rng, &an, PoseLabel::Palm);
    let h = Hand {
        anatomy: an,
        art,
        wrist: [0.4, 0.0, 0.2],
        rot: axis_angle([0.0, 0.0, 1.0], 0.3),
        left: false,
    };
    let clean = h.landmarks();
    let mut noisy = clean;
    Noise {
        jitter: 0.002,
        outlier_p: 0.0,
        outlier: 0.0,
    }
    .apply(&mut rng, &mut noisy);
    let mean: f64 = (0..21).map(|i| norm(sub(noisy[i], clean[i]))).sum::<f64>() / 21.0;
    assert!(mean > 0.001 && mean < 0.006, "mean jitter {mean}");
    let cam = Camera::sample(&mut rng, clean[9]);
    let img = cam.project(&clean, &mut rng, 0.0).unwrap();
    for p in img.iter() {
        assert!(p[0] > -0.5 && p[0] < 1.5 && p[1] > -0.5 && p[1] < 1.5);
    }
    assert!(img[0][2].abs() < 1e-9, "z is relative to the wrist");
}

#[test]
fn ok_and_thumbs_are_made_as_people_make_them() {
    // OK: the tips 3.6 cm apart or less (MediaPipe reports touching tips about 2 cm apart),
    // the thumb not folded, the other three fingers up. Thumbs: a straight thumb.
    let mut rng = Rng::new(21);
    let straightness = |lm: &[[f64; 3]; 21]| {
        let chain = norm(sub(lm[2], lm[1])) + norm(sub(lm[3], lm[2])) + norm(sub(lm[4], lm[3]));
        norm(sub(lm[4], lm[1])) / chain
    };
    for _ in 0..200 {
        let palm = rng.range(0.07, 0.12);
        let an = Anatomy::sample(&mut rng, palm);
        let (ok, _) = sample_articulation(&mut rng, &an, PoseLabel::Ok);
        let lm = ok.local_landmarks(&an);
        let gap = norm(sub(lm[4], lm[8]));
        assert!(gap < 0.036, "ok: tips {gap} m apart");
        assert!(
            straightness(&lm) > 0.6,
            "ok: thumb straightness {}",
            straightness(&lm)
        );
        for f in &ok.fingers[1..] {
            assert!(
                f.pip < 31f64.to_radians() && f.mcp < 29f64.to_radians(),
                "ok: a curled finger {f:?}"
            );
        }
        for label in [PoseLabel::ThumbUp, PoseLabel::ThumbDown] {
            let (t, _) = sample_articulation(&mut rng, &an, label);
            let lm = t.local_landmarks(&an);
            assert!(
                straightness(&lm) > 0.9,
                "{label:?}: thumb straightness {}",
                straightness(&lm)
            );
            // The thumb lies near the palm plane: its tip at most 0.85 palm lengths in front of
            // it (its base is 0.19 in front; real thumbs-down: 0.54 median in the image).
            assert!(
                lm[4][2] / an.palm < 0.85,
                "{label:?}: thumb tip {} palm lengths out of the palm",
                lm[4][2] / an.palm
            );
        }
    }
}

#[test]
fn presented_views_face_the_palm_mostly() {
    let mut rng = Rng::new(4);
    for label in PoseLabel::ALL {
        let n = 400;
        let palm_side = (0..n)
            .filter(|_| presented_view(&mut rng, label)[2] > 0.0)
            .count() as f64
            / n as f64;
        let want = if label == PoseLabel::ThumbUp {
            0.0..0.5
        } else {
            0.6..1.0
        };
        assert!(
            want.contains(&palm_side),
            "{label:?}: {palm_side} of the views from the palm side"
        );
    }
}
