//! Differential fuzz target: whenever the session reader's hand-written fast path
//! (`hands::session::fast`) takes a line, serde_json (the full reader's JSON) must read
//! it as a frame of the common shape with the same values, bit for bit
//! (`fast::differs_from_serde`). Inputs are taken as one line each, and also with a valid
//! frame's landmarks spliced in front, so that mutations land inside number lists.
#![no_main]

use gesturec::hands::session::fast::differs_from_serde;
use libfuzzer_sys::fuzz_target;

const PREFIX: &[u8] = br#"{"t":1.5,"hands":[{"handedness":"Right","score":0.9,"landmarks":[[0.12345,-0.5,0.00001],"#;

fuzz_target!(|data: &[u8]| {
    if let Some(d) = differs_from_serde(data) {
        panic!("{d}");
    }
    let mut spliced = PREFIX.to_vec();
    spliced.extend_from_slice(data);
    if let Some(d) = differs_from_serde(&spliced) {
        panic!("{d}");
    }
});
