//! Fuzz target: arbitrary bytes as a force stream (split into lines) must
//! never panic the line reader or the running agents; every rejected line is
//! a coded diagnostic at its own line, and no event holds a non-finite number.
#![no_main]

use gesturec_tactile::agents::Config;
use gesturec_tactile::engine::{RunOptions, Session};
use gesturec_tactile::forces::Reader;
use gesturec_tactile::trajectory::{Params, Shape};
use libfuzzer_sys::fuzz_target;
use serde_json::Value;
use std::sync::OnceLock;

fn finite_only(v: &Value) -> bool {
    match v {
        Value::Null => false,
        Value::Array(a) => a.iter().all(finite_only),
        Value::Object(o) => o.values().all(finite_only),
        _ => true,
    }
}

fuzz_target!(|data: &[u8]| {
    static CONFIG: OnceLock<Config> = OnceLock::new();
    let config = CONFIG.get_or_init(Config::default_config);
    // traces are left out for speed (they only repeat the confidences)
    let opts = RunOptions { trace: None };
    let mut s = Session::new(Shape::Rectangle, Params::default(), config, opts).expect("bundled config");
    let mut r = Reader::new();
    let mut events = Vec::new();
    for (i, line) in data.split(|&b| b == b'\n').enumerate() {
        match r.parse_line(line) {
            Ok(Some(item)) => s.push_item(&item, &mut events),
            Ok(None) => {}
            Err(d) => {
                assert_eq!(d.line, Some(i + 1), "{d}");
                assert!(d.to_string().contains(d.code.as_str()));
                s.bad_samples += 1;
            }
        }
    }
    s.finish(&mut events);
    for e in &events {
        let v: Value = serde_json::from_str(&e.to_json()).expect("events are JSON");
        assert!(finite_only(&v), "{}", e.to_json());
    }
});
