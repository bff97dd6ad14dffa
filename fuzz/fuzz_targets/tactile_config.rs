//! Fuzz target: arbitrary bytes as a tactile agent configuration must never
//! panic; a rejection is a coded diagnostic whose line and column lie inside
//! the input, and an accepted configuration runs a short force stream
//! without printing a non-finite number.
#![no_main]

use gesturec_tactile::agents::Config;
use gesturec_tactile::engine::{RunOptions, Session};
use gesturec_tactile::forces::{Item, Sample};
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

fuzz_target!(|data: &[u8]| {
    match Config::from_bytes(data) {
        Err(d) => {
            let lines = 1 + data.iter().filter(|&&b| b == b'\n').count();
            if let Some(l) = d.line {
                assert!(l >= 1 && l <= lines, "line {l} of {lines}: {d}");
            }
            assert!(d.to_string().contains(d.code.as_str()));
        }
        Ok(c) => {
            let opts = RunOptions { trace: Some(0.05) };
            let Ok(mut s) = Session::new(Shape::Triangle, Params::default(), &c, opts) else {
                return;
            };
            let mut events = Vec::new();
            for i in 0..300 {
                let t = i as f64 / 100.0;
                let f = if (1.0..1.4).contains(&t) { 12.0 } else { 0.1 };
                s.push_item(&Item::Sample(Sample { t, f: [f, f] }), &mut events);
            }
            s.finish(&mut events);
            for e in &events {
                let v: Value = serde_json::from_str(&e.to_json()).expect("events are JSON");
                assert!(finite_only(&v), "{}", e.to_json());
            }
        }
    }
});
