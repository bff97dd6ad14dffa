//! Fuzz target: arbitrary bytes as MediaPipe HandLandmarker result lines (after
//! a valid first result, with and without a calibration) must never panic the
//! session reader; every frame read is counted, no frame time is non-finite, and read
//! step by step as a live caller reads it, the reader says the same (`streamed_differs`).
#![no_main]

use gesturec::hands::session::{streamed_differs, Calibration, SessionOptions, SessionReader};
use libfuzzer_sys::fuzz_target;

const FIRST: &[u8] = b"{\"timestampMs\":0,\"landmarks\":[],\"handedness\":[]}\n";
const CAL: &str = r#"{"camera_to_workspace":[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]],
  "fx":900,"fy":900,"cx":640,"cy":360,"image_width":1280,"image_height":720}"#;

fn drain(bytes: &[u8], opts: &SessionOptions) {
    if let Ok(mut r) = SessionReader::open(bytes, "fuzz", opts) {
        let mut n = 0u64;
        while let Some(f) = r.next_frame() {
            assert!(f.t.is_finite());
            n += 1;
        }
        assert_eq!(n, r.report().frames_read);
        let _ = r.finish();
    }
    // Read as a live caller reads it, the reader says the same.
    if let Some(d) = streamed_differs(bytes, opts) {
        panic!("{d}");
    }
}

fuzz_target!(|data: &[u8]| {
    let mut lines = FIRST.to_vec();
    lines.extend_from_slice(data);
    let plain = SessionOptions::default();
    drain(&lines, &plain);
    let cal = SessionOptions {
        calibration: Calibration::from_json(CAL).ok(),
        ..Default::default()
    };
    drain(&lines, &cal);
});
