//! Fuzz target: arbitrary bytes after a valid header (and as a whole file)
//! must never panic the session reader, and every frame line must be either
//! read or counted as skipped; read step by step as a live caller reads it, the
//! reader says the same (`streamed_differs`).
#![no_main]

use gesturec::hands::session::{streamed_differs, SessionOptions, SessionReader};
use libfuzzer_sys::fuzz_target;

fn drain(bytes: &[u8]) {
    if let Ok(mut r) = SessionReader::open(bytes, "fuzz", &SessionOptions::default()) {
        let mut n = 0u64;
        while r.next_frame().is_some() {
            n += 1;
        }
        let read = r.report().frames_read;
        assert_eq!(n, read);
        let _ = r.finish();
    }
    // Read as a live caller reads it, the reader says the same.
    if let Some(d) = streamed_differs(bytes, &SessionOptions::default()) {
        panic!("{d}");
    }
}

fuzz_target!(|data: &[u8]| {
    drain(data);
    let mut with_header =
        b"{\"format\":\"gesturec-session\",\"version\":1,\"frame\":\"workspace\"}\n".to_vec();
    with_header.extend_from_slice(data);
    drain(&with_header);
});
