//! Clean generated SVG: the scene's top view and the pose-probability timeline.
//!
//! Takes: a [`Scene`], rays, moves and groups in workspace metres; per-hand
//! probability series with token marks.
//! Gives: SVG text (no scripts, no external references) for the report, and
//! the scene's base drawing for the live monitor, which draws rays and moves
//! over it in the same coordinates.
//! Must never: compute geometry of its own beyond projecting to the page
//! (hits and table points come from `gesturec::world::geometry`).
//!
//! Top-view coordinates: the robot looks along +x with +y to its left, so the
//! page shows +x upwards and +y to the left: page `(u, v) = (-y, -x)` in
//! millimetres. The monitor's script uses the same mapping (`data-mapping`).

use gesturec::hands::pose::PoseLabel;
use gesturec::world::geometry;
use gesturec::world::scene::Scene;
use std::fmt::Write as _;

/// Escapes text for HTML and SVG element content and attribute values (gesturec's one
/// markup escape, [`gesturec::emit::escape_text`]: line breaks kept for `<pre>` blocks).
pub use gesturec::emit::escape_text as esc;

/// One colour per pose, in [`PoseLabel::ALL`] order (distinguishable, colour-blind aware first).
pub const POSE_COLOURS: [&str; PoseLabel::COUNT] = [
    "#9e9e9e", "#0072b2", "#e69f00", "#009e73", "#cc79a7", "#56b4e9", "#d55e00", "#f0e442",
    "#000000", "#8c564b", "#7b3294", "#e7298a",
];

/// Page coordinates (mm) of a workspace point.
pub fn page(x: f64, y: f64) -> (f64, f64) {
    (-y * 1000.0, -x * 1000.0)
}

/// A pointing ray seen from above: where it starts, where it ends (the object
/// it hits, else the table point, else a fixed length), and the object hit.
#[derive(Clone, Debug, PartialEq)]
pub struct RayMark {
    pub from: [f64; 2],
    pub to: [f64; 2],
    pub hit: Option<String>,
    pub label: String,
}

/// A taught move seen from above.
#[derive(Clone, Debug, PartialEq)]
pub struct MoveMark {
    pub from: [f64; 2],
    pub to: [f64; 2],
    pub label: String,
}

/// A palm group seen from above.
#[derive(Clone, Debug, PartialEq)]
pub struct GroupMark {
    pub palm: [f64; 2],
    pub members: Vec<[f64; 2]>,
    pub label: String,
}

/// Everything drawn on the top view.
#[derive(Clone, Debug, Default)]
pub struct TopView {
    pub rays: Vec<RayMark>,
    pub moves: Vec<MoveMark>,
    pub groups: Vec<GroupMark>,
}

/// The pointing ray of a token, ended as the semantics would end it.
pub fn ray_mark(
    scene: &Scene,
    origin: [f64; 3],
    direction: [f64; 3],
    label: String,
) -> Option<RayMark> {
    let dir = geometry::normalise(direction)?;
    let hit = geometry::first_hit(&scene.objects, origin, dir, None);
    let to = match hit {
        Some((_, l)) => [origin[0] + l * dir[0], origin[1] + l * dir[1]],
        None => geometry::table_point(scene.table.z, origin, dir)
            .unwrap_or([origin[0] + dir[0], origin[1] + dir[1]]),
    };
    Some(RayMark {
        from: [origin[0], origin[1]],
        to,
        hit: hit.map(|(i, _)| scene.objects[i].id.clone()),
        label,
    })
}

/// The page box (min u, min v, width, height), mm, around everything drawn, with a margin.
fn bounds(scene: &Scene, view: &TopView) -> (f64, f64, f64, f64) {
    let mut pts: Vec<[f64; 2]> = Vec::new();
    let b = scene.robot.base;
    pts.extend([[b[0] - 0.1, b[1] - 0.1], [b[0] + 0.1, b[1] + 0.1]]);
    for o in &scene.objects {
        pts.extend(geometry::footprint_outline(o));
    }
    for m in &view.rays {
        pts.extend([m.from, m.to]);
    }
    for m in &view.moves {
        pts.extend([m.from, m.to]);
    }
    for g in &view.groups {
        pts.push(g.palm);
        pts.extend(g.members.iter().copied());
    }
    let (mut u0, mut v0, mut u1, mut v1) = (
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    );
    for p in pts.iter().filter(|p| p[0].is_finite() && p[1].is_finite()) {
        let (u, v) = page(p[0], p[1]);
        u0 = u0.min(u);
        v0 = v0.min(v);
        u1 = u1.max(u);
        v1 = v1.max(v);
    }
    let m = 60.0;
    (u0 - m, v0 - m, (u1 - u0) + 2.0 * m, (v1 - v0) + 2.0 * m)
}

fn points(pts: &[[f64; 2]]) -> String {
    let mut s = String::new();
    for (i, p) in pts.iter().enumerate() {
        let (u, v) = page(p[0], p[1]);
        if i > 0 {
            s.push(' ');
        }
        let _ = write!(s, "{u:.1},{v:.1}");
    }
    s
}

/// The scene's top view as an `<svg>` element with id `id`: the table area,
/// the robot and its reach, every object (class `object`, `data-id`), then the
/// rays (`ray`), groups (`group`) and moves (`move`, arrows).
pub fn top_view(scene: &Scene, view: &TopView, id: &str) -> String {
    let (u0, v0, w, h) = bounds(scene, view);
    let mut s = String::new();
    let _ = write!(
        s,
        r##"<svg id="{id}" class="topview" xmlns="http://www.w3.org/2000/svg" viewBox="{u0:.1} {v0:.1} {w:.1} {h:.1}" data-mapping="u=-y*1000,v=-x*1000" role="img" aria-label="top view of the scene">"##
    );
    let _ = write!(
        s,
        r##"<defs><marker id="{id}-arrow" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="7" markerHeight="7" orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" fill="#d55e00"/></marker></defs>"##
    );
    let _ = write!(
        s,
        r##"<rect x="{u0:.1}" y="{v0:.1}" width="{w:.1}" height="{h:.1}" fill="#f7f4ee"/>"##
    );
    let (bu, bv) = page(scene.robot.base[0], scene.robot.base[1]);
    let r = scene.robot.reach * 1000.0;
    let _ = write!(
        s,
        r##"<g class="robot"><circle cx="{bu:.1}" cy="{bv:.1}" r="{r:.1}" fill="none" stroke="#bbb" stroke-dasharray="12 8" stroke-width="3"/><circle cx="{bu:.1}" cy="{bv:.1}" r="30" fill="#555"/><text x="{bu:.1}" y="{:.1}" font-size="28" text-anchor="middle" fill="#555">robot (reach {:.2} m)</text></g>"##,
        bv + 60.0,
        scene.robot.reach
    );
    s.push_str(r#"<g class="objects">"#);
    for o in &scene.objects {
        let (cu, cv) = page(o.center[0], o.center[1]);
        let _ = write!(
            s,
            r##"<g class="object" data-id="{}"><polygon points="{}" fill="#cfe3f3" stroke="#2b6ca3" stroke-width="3"/><text x="{cu:.1}" y="{cv:.1}" font-size="18" text-anchor="middle" dominant-baseline="middle" fill="#123">{}</text></g>"##,
            esc(&o.id),
            points(&geometry::footprint_outline(o)),
            esc(&o.id)
        );
    }
    s.push_str("</g>");
    s.push_str(r#"<g class="groups">"#);
    for g in &view.groups {
        let (pu, pv) = page(g.palm[0], g.palm[1]);
        let _ = write!(s, r##"<g class="group" data-label="{}">"##, esc(&g.label));
        for m in &g.members {
            let (mu, mv) = page(m[0], m[1]);
            let _ = write!(
                s,
                r##"<circle cx="{mu:.1}" cy="{mv:.1}" r="45" fill="none" stroke="#009e73" stroke-width="4"/><line x1="{pu:.1}" y1="{pv:.1}" x2="{mu:.1}" y2="{mv:.1}" stroke="#009e73" stroke-width="2" stroke-dasharray="6 6"/>"##
            );
        }
        let _ = write!(
            s,
            r##"<rect x="{:.1}" y="{:.1}" width="24" height="24" fill="#009e73"/><title>{}</title></g>"##,
            pu - 12.0,
            pv - 12.0,
            esc(&g.label)
        );
    }
    s.push_str("</g>");
    s.push_str(r#"<g class="rays">"#);
    for m in &view.rays {
        let (fu, fv) = page(m.from[0], m.from[1]);
        let (tu, tv) = page(m.to[0], m.to[1]);
        let _ = write!(
            s,
            r##"<g class="ray" data-hit="{}"><line x1="{fu:.1}" y1="{fv:.1}" x2="{tu:.1}" y2="{tv:.1}" stroke="#0072b2" stroke-width="3"/><circle cx="{fu:.1}" cy="{fv:.1}" r="8" fill="#0072b2"/><circle cx="{tu:.1}" cy="{tv:.1}" r="10" fill="none" stroke="#0072b2" stroke-width="3"/><title>{}</title></g>"##,
            esc(m.hit.as_deref().unwrap_or("")),
            esc(&m.label)
        );
    }
    s.push_str("</g>");
    s.push_str(r#"<g class="moves">"#);
    for m in &view.moves {
        let (fu, fv) = page(m.from[0], m.from[1]);
        let (tu, tv) = page(m.to[0], m.to[1]);
        let _ = write!(
            s,
            r##"<g class="move"><line x1="{fu:.1}" y1="{fv:.1}" x2="{tu:.1}" y2="{tv:.1}" stroke="#d55e00" stroke-width="6" marker-end="url(#{id}-arrow)"/><title>{}</title></g>"##,
            esc(&m.label)
        );
    }
    s.push_str("</g></svg>");
    s
}

/// One hand's probabilities over time: `t` and one row per frame.
#[derive(Clone, Debug, Default)]
pub struct Series {
    pub hand: usize,
    pub t: Vec<f64>,
    pub p: Vec<[f32; PoseLabel::COUNT]>,
}

/// A token on the timeline: its dwell window (the stable span) and when it was emitted.
#[derive(Clone, Debug)]
pub struct TokenMark {
    pub label: String,
    pub t_start: f64,
    pub t_end: f64,
    pub emitted_at: f64,
}

/// The timeline of one hand: one polyline per pose (class `series`,
/// `data-pose`), the dwell threshold, and each token's dwell window (`dwell`)
/// and emission (`token`).
pub fn timeline(
    series: &Series,
    t_range: (f64, f64),
    tokens: &[TokenMark],
    threshold: f64,
) -> String {
    let (w, h) = (1100.0, 300.0);
    let (l, r, top, bottom) = (50.0, 10.0, 30.0, 30.0);
    let (t0, t1) = t_range;
    let span = if t1 > t0 { t1 - t0 } else { 1.0 };
    let x = |t: f64| l + (t - t0) / span * (w - l - r);
    let y = |p: f64| top + (1.0 - p.clamp(0.0, 1.0)) * (h - top - bottom);
    let mut s = String::new();
    let _ = write!(
        s,
        r##"<svg class="timeline" data-hand="{}" xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w} {h}" role="img" aria-label="pose probabilities of hand {} over time">"##,
        series.hand, series.hand
    );
    let _ = write!(
        s,
        r##"<rect x="{l}" y="{top}" width="{}" height="{}" fill="#fff" stroke="#ccc"/>"##,
        w - l - r,
        h - top - bottom
    );
    for k in 0..=4 {
        let p = k as f64 / 4.0;
        let _ = write!(
            s,
            r##"<line x1="{l}" x2="{}" y1="{y:.1}" y2="{y:.1}" stroke="#eee"/><text x="{}" y="{:.1}" font-size="11" text-anchor="end" fill="#555">{p:.2}</text>"##,
            w - r,
            l - 4.0,
            y(p) + 4.0,
            y = y(p)
        );
    }
    let step = nice_step(span);
    let mut t = (t0 / step).ceil() * step;
    while t <= t1 + 1e-9 {
        let _ = write!(
            s,
            r##"<line x1="{xx:.1}" x2="{xx:.1}" y1="{top}" y2="{}" stroke="#eee"/><text x="{xx:.1}" y="{}" font-size="11" text-anchor="middle" fill="#555">{t:.0} s</text>"##,
            h - bottom,
            h - bottom + 14.0,
            xx = x(t)
        );
        t += step;
    }
    s.push_str(r#"<g class="dwells">"#);
    for m in tokens {
        let (a, b) = (x(m.t_start), x(m.t_end.max(m.t_start)));
        let _ = write!(
            s,
            r##"<rect class="dwell" x="{a:.1}" y="{top}" width="{:.1}" height="{}" fill="#ffd54f" fill-opacity="0.35"><title>{} dwell window {:.2}-{:.2} s</title></rect>"##,
            (b - a).max(1.0),
            h - top - bottom,
            esc(&m.label),
            m.t_start,
            m.t_end
        );
    }
    s.push_str("</g>");
    let _ = write!(
        s,
        r##"<line class="threshold" x1="{l}" x2="{}" y1="{yy:.1}" y2="{yy:.1}" stroke="#c00" stroke-dasharray="5 4"><title>dwell threshold {threshold}</title></line>"##,
        w - r,
        yy = y(threshold)
    );
    s.push_str(r#"<g class="series-all">"#);
    for (k, pose) in PoseLabel::ALL.iter().enumerate() {
        let mut pts = String::new();
        for (i, (t, p)) in series.t.iter().zip(&series.p).enumerate() {
            if i > 0 {
                pts.push(' ');
            }
            let _ = write!(pts, "{:.1},{:.1}", x(*t), y(p[k] as f64));
        }
        let _ = write!(
            s,
            r##"<polyline class="series" data-pose="{}" points="{pts}" fill="none" stroke="{}" stroke-width="1.6"><title>{}</title></polyline>"##,
            pose.name(),
            POSE_COLOURS[k],
            pose.name()
        );
    }
    s.push_str("</g>");
    s.push_str(r#"<g class="tokens">"#);
    for m in tokens {
        let xx = x(m.emitted_at);
        let _ = write!(
            s,
            r##"<g class="token"><line x1="{xx:.1}" x2="{xx:.1}" y1="{}" y2="{}" stroke="#333" stroke-width="1.5"/><text x="{xx:.1}" y="{}" font-size="12" text-anchor="middle" fill="#222">{}</text></g>"##,
            top - 4.0,
            h - bottom,
            top - 8.0,
            esc(&m.label)
        );
    }
    s.push_str("</g></svg>");
    s
}

fn nice_step(span: f64) -> f64 {
    let raw = span / 10.0;
    let mag = 10f64.powf(raw.log10().floor());
    for m in [1.0, 2.0, 5.0, 10.0] {
        if raw <= m * mag {
            return m * mag;
        }
    }
    10.0 * mag
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup() {
        assert_eq!(
            esc("<a href=\"x\">&'"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
    }
}
