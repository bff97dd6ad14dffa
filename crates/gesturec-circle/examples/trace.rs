//! Diagnostic: print one robot's filtered hand track (time, filtered speed in
//! face sizes/s and its noise sd, gate result) for an arena file.
//! `cargo run --release -p gesturec-circle --example trace -- ARENA.json r2`
use gesturec_circle::config::Config;
use gesturec_circle::input::parse_arena;
use gesturec_circle::track::{FaceTrack, HandTrack};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let text = std::fs::read_to_string(&args[1]).expect("read arena");
    let arena = parse_arena(&text).expect("arena");
    let cfg = Config::default();
    let r = arena
        .robots
        .iter()
        .find(|r| r.id == args[2])
        .expect("robot id");
    let mut faces = FaceTrack::new();
    let mut hand = HandTrack::new();
    for f in &r.frames {
        if let Some(x) = f.face {
            faces.push(f.t, x, &cfg);
        }
        let Some(face) = faces.estimate() else {
            continue;
        };
        let sigma = faces.noise_px(&cfg);
        let (g, p) =
            hand.step_near_face(f.t, f.hand, Some([face.u, face.v]), sigma, face.size, &cfg);
        if let Some(p) = p {
            println!(
                "{:.2} speed {:.2} sd {:.2} {:?} sigma {:.1} u {:.0} v {:.0} face {:.0} {:.0} {:.0}",
                f.t,
                p.speed(face.size),
                p.speed_sd(face.size),
                g,
                sigma,
                p.u,
                p.v,
                face.u,
                face.v,
                face.size
            );
        }
    }
}
