//! Plausibility of the kinematic hand model (src/handmodel.rs).
use gesturec_lab::handmodel::*;
use gesturec::hands::pose::PoseLabel;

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
            let h = Hand { anatomy: an.clone(), art, wrist: [0.4, 0.0, 0.2], rot, left: false };
            let lm = h.landmarks();
            assert!(lm.iter().flatten().all(|v| v.is_finite()));
            // bone lengths are kept by posing
            let d = norm(sub(lm[6], lm[5]));
            assert!((d - an.bones[1][0]).abs() < 1e-9);
            // no fingertip further from the wrist than a hand length
            for tip in [4, 8, 12, 16, 20] {
                assert!(norm(sub(lm[tip], lm[0])) < 2.2 * an.palm, "{label:?}: tip {tip} too far");
            }
        }
    }
}

#[test]
fn orientation_ranges_hold() {
    let mut rng = Rng::new(9);
    for _ in 0..100 {
        let an = Anatomy::sample(&mut rng, 0.09);
        for (label, sign) in [(PoseLabel::ThumbUp, 1.0), (PoseLabel::ThumbDown, -1.0)] {
            let (art, side) = sample_articulation(&mut rng, &an, label);
            let left = rng.chance(0.5);
            let rot = sample_orientation(&mut rng, &an, &art, label, side, left);
            let h = Hand { anatomy: an.clone(), art, wrist: [0.0; 3], rot, left };
            let lm = h.landmarks();
            let t = normalize(sub(lm[4], lm[2]));
            assert!(sign * t[2] > 30f64.to_radians().cos() - 1e-9, "{label:?}: thumb at z {}", t[2]);
        }
    }
}

#[test]
fn noise_is_millimetres_and_projection_is_image_normalised() {
    let mut rng = Rng::new(2);
    let an = Anatomy::average(0.09);
    let (art, _) = sample_articulation(&mut rng, &an, PoseLabel::Palm);
    let h = Hand { anatomy: an, art, wrist: [0.4, 0.0, 0.2], rot: axis_angle([0.0, 0.0, 1.0], 0.3), left: false };
    let clean = h.landmarks();
    let mut noisy = clean;
    Noise { jitter: 0.002, outlier_p: 0.0, outlier: 0.0 }.apply(&mut rng, &mut noisy);
    let mean: f64 = (0..21).map(|i| norm(sub(noisy[i], clean[i]))).sum::<f64>() / 21.0;
    assert!(mean > 0.001 && mean < 0.006, "mean jitter {mean}");
    let cam = Camera::sample(&mut rng, clean[9]);
    let img = cam.project(&clean, &mut rng, 0.0).unwrap();
    for p in img.iter() {
        assert!(p[0] > -0.5 && p[0] < 1.5 && p[1] > -0.5 && p[1] < 1.5);
    }
    assert!(img[0][2].abs() < 1e-9, "z is relative to the wrist");
}
