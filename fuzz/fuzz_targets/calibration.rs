//! Fuzz target: any text as a camera calibration file gives a calibration or
//! one E0211 diagnostic, never a panic; an accepted calibration places a hand
//! at finite coordinates or refuses it.
#![no_main]

use gesturec::hands::session::Calibration;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match Calibration::from_json(text) {
        Ok(c) => {
            let mut image = [[0.0; 3]; 21];
            let mut world = [[0.0; 3]; 21];
            for (i, (p, w)) in image.iter_mut().zip(world.iter_mut()).enumerate() {
                let f = i as f64;
                *p = [0.4 + 0.01 * f, 0.5 - 0.005 * f, 0.0];
                *w = [0.001 * f, -0.002 * f, 0.0005 * f];
            }
            if let Some(placed) = c.place(&image, &world) {
                assert!(placed.iter().flatten().all(|x| x.is_finite()));
            }
        }
        Err(d) => assert_eq!(d.code, "E0211"),
    }
});
