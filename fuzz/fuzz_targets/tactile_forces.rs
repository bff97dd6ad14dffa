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

fn finite_only(v: &Value) -> bool {
    match v {
        Value::Null => false,
        Value::Array(a) => a.iter().all(finite_only),
        Value::Object(o) => o.values().all(finite_only),
        _ => true,
    }
}

thread_local! {
    /// A fresh session with the bundled agents, cloned for every input
    /// (building the agents costs more than running a short stream).
    /// Traces are left out for speed: they only repeat the confidences.
    static FRESH: Session = Session::new(Shape::Rectangle, Params::default(), &Config::default_config(), RunOptions { trace: None })
        .expect("bundled config");
}

fuzz_target!(|data: &[u8]| {
    let mut s = FRESH.with(Session::clone);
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
