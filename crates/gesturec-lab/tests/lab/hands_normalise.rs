//! Invariances of the pose features (src/normalise.rs) on hands from the kinematic model.
use gesturec::hands::normalise::{features, layout, FEATURE_LEN};
use gesturec::hands::pose::PoseLabel;
use gesturec_lab::handmodel::{
    axis_angle, mat_mul, mat_vec, sample_articulation, sample_orientation, Anatomy, Hand, Rng,
};

fn hand(seed: u64, label: PoseLabel) -> Hand {
    let mut rng = Rng::new(seed);
    let an = Anatomy::sample(&mut rng, 0.09);
    let (art, side) = sample_articulation(&mut rng, &an, label);
    let rot = sample_orientation(&mut rng, &an, &art, label, side, false);
    Hand {
        anatomy: an,
        art,
        wrist: [0.4, 0.1, 0.2],
        rot,
        left: false,
    }
}

fn close(a: &[f32; FEATURE_LEN], b: &[f32; FEATURE_LEN], tol: f32) -> Result<(), String> {
    for i in 0..FEATURE_LEN {
        if (a[i] - b[i]).abs() > tol {
            return Err(format!("feature {i}: {} vs {}", a[i], b[i]));
        }
    }
    Ok(())
}

const UP: [f64; 3] = [0.0, 0.0, 1.0];

#[test]
fn translation_scale_rotation_about_up_and_mirror_do_not_change_features() {
    for (k, label) in PoseLabel::ALL.iter().enumerate() {
        let h = hand(100 + k as u64, *label);
        let lm = h.landmarks();
        let f0 = features(&lm, UP).unwrap();
        // translation
        let moved = lm.map(|p| [p[0] + 1.5, p[1] - 0.7, p[2] + 0.3]);
        close(&f0, &features(&moved, UP).unwrap(), 1e-4).unwrap();
        // scale (metres → millimetres, and a child's hand)
        for s in [1000.0, 0.7] {
            let scaled = lm.map(|p| [p[0] * s, p[1] * s, p[2] * s]);
            close(&f0, &features(&scaled, UP).unwrap(), 1e-4).unwrap();
        }
        // rotation about up
        let r = axis_angle(UP, 1.1);
        let rotated = lm.map(|p| mat_vec(&r, p));
        close(&f0, &features(&rotated, UP).unwrap(), 1e-4).unwrap();
        // mirror in a vertical plane (a left hand doing the same pose)
        let mirrored = lm.map(|p| [-p[0], p[1], p[2]]);
        close(&f0, &features(&mirrored, UP).unwrap(), 1e-4)
            .unwrap_or_else(|e| panic!("{label:?} mirrored: {e}"));
        // any rotation, with up rotated along: still the same
        let r2 = mat_mul(
            &axis_angle([1.0, 0.3, -0.2], 0.9),
            &axis_angle([0.0, 1.0, 0.0], -0.4),
        );
        let both = lm.map(|p| mat_vec(&r2, p));
        close(&f0, &features(&both, mat_vec(&r2, UP)).unwrap(), 1e-4).unwrap();
    }
}

#[test]
fn thumb_up_and_thumb_down_differ_in_the_up_features() {
    let h = hand(7, PoseLabel::ThumbUp);
    let lm = h.landmarks();
    let fu = features(&lm, UP).unwrap();
    // turn the hand upside down about a horizontal axis: a thumb-down of the same shape
    let r = axis_angle([1.0, 0.0, 0.0], std::f64::consts::PI);
    let down = lm.map(|p| mat_vec(&r, p));
    let fd = features(&down, UP).unwrap();
    let mut d = 0.0f32;
    for i in layout::UP..layout::UP + 3 {
        d += (fu[i] - fd[i]).powi(2);
    }
    assert!(d.sqrt() > 1.0, "up features barely differ: {d}");
    // the shape part is identical
    for i in 0..layout::UP {
        assert!((fu[i] - fd[i]).abs() < 1e-4);
    }
}

#[test]
fn degenerate_and_non_finite_hands_are_rejected() {
    let mut lm = hand(3, PoseLabel::Palm).landmarks();
    assert!(features(&lm, UP).is_some());
    lm[12][2] = f64::INFINITY;
    assert!(features(&lm, UP).is_none());
    let same = [[0.3, 0.2, 0.1]; 21];
    assert!(features(&same, UP).is_none());
}
