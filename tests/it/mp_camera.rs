//! MediaPipe result lines of a known camera, for the tests of the image-size check (W0215).

/// MediaPipe result lines of one hand (in metres: `world`) filmed by a `w` x `h` camera
/// (orthographic, 3,000 px per metre), moving a little from frame to frame.
pub fn mp_session_seen_by(w: f64, h: f64, frames: usize) -> String {
    let mut out = String::new();
    for k in 0..frames {
        let world: Vec<[f64; 3]> = (0..21)
            .map(|i| {
                let a = i as f64 * 0.7 + 0.01 * k as f64;
                [
                    0.04 * a.cos() + 0.002 * i as f64,
                    -0.05 * a.sin().abs() - 0.003 * i as f64,
                    0.01 * a.sin(),
                ]
            })
            .collect();
        let pt = |p: [f64; 3]| format!(r#"{{"x":{},"y":{},"z":{}}}"#, p[0], p[1], p[2]);
        let img: Vec<String> = world
            .iter()
            .map(|p| {
                pt([
                    0.5 + p[0] * 3000.0 / w + 0.001 * k as f64,
                    0.5 + p[1] * 3000.0 / h,
                    p[2] * 3000.0 / w,
                ])
            })
            .collect();
        let wl: Vec<String> = world.iter().map(|p| pt(*p)).collect();
        out.push_str(&format!(
            "{{\"timestampMs\":{},\"landmarks\":[[{}]],\"worldLandmarks\":[[{}]],\"handedness\":[[{{\"score\":0.9,\"categoryName\":\"Right\"}}]]}}\n",
            33 * k,
            img.join(","),
            wl.join(",")
        ));
    }
    out
}
