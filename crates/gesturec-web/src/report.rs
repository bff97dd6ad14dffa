//! `gesturec report SESSION --scene S -o report.html`: one self-contained HTML
//! file about a recorded teaching session.
//!
//! Takes: a landmark session, a scene, the model and dwell options.
//! Gives: an HTML page with no external references: per hand an SVG timeline
//! of every pose's probability (one series per pose) with the dwell threshold,
//! each token's dwell window and emission marked; the tokens with their times;
//! the scene's top view with every pointing ray, palm group and taught move;
//! the program, its checked listing, and every diagnostic.
//! Must never: implement a stage (it chains the library's pipeline, parser,
//! semantics, emitters and simulator), or refuse to write a report because the
//! session does not compile (the diagnostics are the report then).

use crate::svg::{self, esc, GroupMark, MoveMark, Series, TokenMark, TopView};
use gesturec::diagnostics::{Diagnostic, Diagnostics, Error, Severity};
use gesturec::hands::pipeline::{classify_reader, tokens_from_reader, PipelineOptions};
use gesturec::hands::pose::{PoseClassifier, PoseLabel};
use gesturec::ir::{Node, Pick};
use gesturec::language::token::{Deixis, Span, Token};
use gesturec::world::scene::Scene;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::BufRead;

/// Most points kept per hand and pose on a timeline (longer sessions are decimated evenly).
pub const MAX_POINTS: usize = 4000;

/// What the report shows, computed from a session and a scene.
#[derive(Clone, Debug)]
pub struct ReportData {
    pub session_name: String,
    pub scene_name: String,
    pub scene: Scene,
    pub series: Vec<Series>,
    pub t_range: (f64, f64),
    pub tokens: Vec<Token>,
    pub emitted_at: Vec<f64>,
    pub threshold: f64,
    pub reading_summary: String,
    pub program: Option<String>,
    pub listing: Option<String>,
    pub diagnostics: Diagnostics,
    pub view: TopView,
    /// The simulated run's steps, described.
    pub trace: Vec<String>,
}

/// Runs the library on the session (`open` gives a fresh reader for each of
/// the two passes: probabilities, then tokens) and the scene.
pub fn analyse<R: BufRead>(
    mut open: impl FnMut() -> Result<R, Error>,
    session_name: &str,
    scene: &Scene,
    scene_name: &str,
    clf: &mut dyn PoseClassifier,
    opts: &PipelineOptions,
) -> Result<ReportData, Error> {
    let mut by_hand: BTreeMap<usize, Series> = BTreeMap::new();
    let (mut t0, mut t1) = (f64::INFINITY, f64::NEG_INFINITY);
    classify_reader(open()?, session_name, clf, opts, |c| {
        t0 = t0.min(c.frame.t);
        t1 = t1.max(c.frame.t);
        for (k, tr) in c.tracks.iter().enumerate() {
            let s = by_hand.entry(tr.id).or_insert_with(|| Series {
                hand: tr.id,
                ..Series::default()
            });
            s.t.push(c.frame.t);
            s.p.push(c.probs[k]);
        }
    })?;
    let series: Vec<Series> = by_hand.into_values().map(decimate).collect();
    if !t0.is_finite() {
        (t0, t1) = (0.0, 1.0);
    }
    let out = tokens_from_reader(open()?, session_name, clf, opts)?;
    let mut diagnostics = out.warnings.clone();
    let parsed = gesturec::language::parser::parse(out.tokens.clone());
    diagnostics.extend(parsed.diagnostics);
    let mut view = TopView::default();
    // (palm points are drawn with their groups)
    for (i, t) in out.tokens.iter().enumerate() {
        if let Some(Deixis::Ray { origin, direction }) = t.payload.deixis() {
            let label = format!("token {} {}", i + 1, t.terminal.keyword());
            if let Some(m) = svg::ray_mark(scene, *origin, *direction, label) {
                view.rays.push(m);
            }
        }
    }
    let (mut program, mut listing, mut trace) = (None, None, Vec::new());
    if let Some(p) = parsed.program.filter(|_| !diagnostics.has_errors()) {
        program = Some(p.pretty());
        match gesturec::compile(&p, scene) {
            Ok((ir, warnings)) => {
                diagnostics.extend(warnings);
                listing = Some(gesturec::emit::listing::emit(&ir));
                marks(&ir.program, &mut BTreeMap::new(), &mut view);
                match gesturec::simulate::run(
                    &ir,
                    scene,
                    &gesturec::simulate::SimOptions::default(),
                ) {
                    Ok(run) => trace = run.trace.iter().map(|e| e.describe()).collect(),
                    Err(ds) => diagnostics.extend(ds),
                }
            }
            Err(ds) => diagnostics.extend(ds),
        }
    }
    Ok(ReportData {
        session_name: session_name.to_string(),
        scene_name: scene_name.to_string(),
        scene: scene.clone(),
        series,
        t_range: (t0, t1),
        tokens: out.tokens,
        emitted_at: out.emitted_at,
        threshold: opts.dwell.threshold_for(out.kind),
        reading_summary: out.report.summary(session_name),
        program,
        listing,
        diagnostics,
        view,
        trace,
    })
}

fn decimate(s: Series) -> Series {
    if s.t.len() <= MAX_POINTS {
        return s;
    }
    let n = s.t.len();
    let keep: Vec<usize> = (0..MAX_POINTS)
        .map(|i| i * (n - 1) / (MAX_POINTS - 1))
        .collect();
    Series {
        hand: s.hand,
        t: keep.iter().map(|&i| s.t[i]).collect(),
        p: keep.iter().map(|&i| s.p[i]).collect(),
    }
}

/// The moves and groups of the IR, for the top view; a pick of a for-each
/// element is drawn from every member of its group.
pub fn marks(nodes: &[Node], groups: &mut BTreeMap<String, Vec<[f64; 2]>>, view: &mut TopView) {
    for n in nodes {
        match n {
            Node::Move { pick, place, span } => {
                let label = format!("move ({})", span.describe());
                let from: Vec<[f64; 2]> = match pick {
                    Pick::At { position, .. } => vec![*position],
                    Pick::Element { var, .. } => groups.get(var).cloned().unwrap_or_default(),
                };
                for f in from {
                    view.moves.push(MoveMark {
                        from: f,
                        to: place.position,
                        label: label.clone(),
                    });
                }
            }
            Node::ForEach {
                var, group, body, ..
            } => {
                let members: Vec<[f64; 2]> = group.members.iter().map(|m| m.position).collect();
                let ids: Vec<&str> = group.members.iter().map(|m| m.id.as_str()).collect();
                view.groups.push(GroupMark {
                    palm: group.palm,
                    members: members.clone(),
                    label: format!("group {var}: {}", ids.join(", ")),
                });
                let old = groups.insert(var.clone(), members);
                marks(body, groups, view);
                match old {
                    Some(o) => groups.insert(var.clone(), o),
                    None => groups.remove(var),
                };
            }
            Node::Repeat { body, .. } | Node::While { body, .. } => marks(body, groups, view),
            Node::If { arms, .. } => {
                for a in arms {
                    marks(&a.body, groups, view);
                }
            }
        }
    }
}

fn span_text(s: &Span) -> String {
    s.describe()
}

fn diagnostic_item(d: &Diagnostic) -> String {
    let sev = match d.severity {
        Severity::Error => "error",
        Severity::Warning => "warning",
    };
    let mut s = format!(
        r#"<li class="diagnostic {sev}"><b>{sev}[{}]</b> {}"#,
        esc(d.code),
        esc(&d.message)
    );
    for l in &d.labels {
        let _ = write!(
            s,
            r#"<br><span class="where">{}: {}</span>"#,
            esc(&span_text(&l.span)),
            esc(&l.message)
        );
    }
    if let Some(h) = &d.help {
        let _ = write!(s, r#"<br><span class="help">help: {}</span>"#, esc(h));
    }
    s.push_str("</li>");
    s
}

const STYLE: &str = r#"
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:1.5rem auto;max-width:1180px;color:#222;background:#fafafa}
h1{font-size:1.5rem}h2{font-size:1.15rem;margin-top:2rem;border-bottom:1px solid #ddd}
pre{background:#fff;border:1px solid #ddd;padding:.7rem;overflow:auto;font-size:.9rem}
svg{background:#fff;border:1px solid #ddd;max-width:100%;height:auto}
.topview{max-height:640px}
table{border-collapse:collapse;font-size:.9rem}td,th{border:1px solid #ddd;padding:.2rem .5rem;text-align:left}
.legend{display:flex;flex-wrap:wrap;gap:.4rem 1rem;margin:.4rem 0;font-size:.85rem;padding:0;list-style:none}
.legend button{border:1px solid #ccc;background:#fff;border-radius:3px;cursor:pointer;font:inherit;padding:.1rem .4rem}
.legend button[aria-pressed=false]{opacity:.4}
.swatch{display:inline-block;width:.9rem;height:.5rem;margin-right:.3rem;vertical-align:middle}
.diagnostic.error b{color:#b00}.diagnostic.warning b{color:#a60}.where,.help{color:#555;font-size:.9rem}
.meta{color:#555}
"#;

/// Shows or hides a pose's series on every timeline (the legend's buttons).
const SCRIPT: &str = r#"
document.querySelectorAll('.legend button').forEach(function (b) {
  b.addEventListener('click', function () {
    var on = b.getAttribute('aria-pressed') !== 'true';
    b.setAttribute('aria-pressed', on ? 'true' : 'false');
    document.querySelectorAll('polyline.series[data-pose="' + b.dataset.pose + '"]').forEach(function (p) {
      p.style.display = on ? '' : 'none';
    });
  });
});
"#;

/// The report page.
pub fn html(d: &ReportData) -> String {
    let mut s = String::with_capacity(64 * 1024);
    let title = format!("gesturec report: {}", d.session_name);
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{}</title><style>{STYLE}</style></head><body>",
        esc(&title)
    );
    let _ = write!(
        s,
        "<h1>{}</h1><p class=\"meta\">scene <code>{}</code> · {}</p>",
        esc(&title),
        esc(&d.scene_name),
        esc(&d.reading_summary)
    );

    s.push_str("<h2>Pose probabilities over time</h2><ul class=\"legend\" aria-label=\"poses\">");
    for (k, p) in PoseLabel::ALL.iter().enumerate() {
        let _ = write!(
            s,
            "<li><button type=\"button\" aria-pressed=\"true\" data-pose=\"{}\"><span class=\"swatch\" style=\"background:{}\"></span>{}</button></li>",
            p.name(),
            svg::POSE_COLOURS[k],
            p.name()
        );
    }
    s.push_str("</ul><p class=\"meta\">Yellow bands: each token's dwell window (the span its pose was stable); black lines: when the token was emitted; red dashes: the dwell threshold.</p>");
    let marks: Vec<TokenMark> = d
        .tokens
        .iter()
        .zip(&d.emitted_at)
        .map(|(t, &at)| {
            let (a, b) = match t.span {
                Span::Session { t_start, t_end, .. } => (t_start, t_end),
                Span::Script { .. } => (at, at),
            };
            TokenMark {
                label: t.terminal.keyword().to_string(),
                t_start: a,
                t_end: b,
                emitted_at: at,
            }
        })
        .collect();
    if d.series.is_empty() {
        s.push_str("<p>No hand was seen in this session.</p>");
    }
    for series in &d.series {
        let _ = write!(s, "<h3>hand {}</h3>", series.hand);
        s.push_str(&svg::timeline(series, d.t_range, &marks, d.threshold));
    }

    s.push_str("<h2>Tokens</h2><table id=\"tokens\"><thead><tr><th>#</th><th>token</th><th>dwell window</th><th>emitted at</th></tr></thead><tbody>");
    for (i, (t, at)) in d.tokens.iter().zip(&d.emitted_at).enumerate() {
        let _ = write!(s, "<tr class=\"token\"><td>{}</td><td><code>{}</code></td><td>{}</td><td>{at:.2} s</td></tr>", i + 1, esc(&t.to_gest()), esc(&t.span.describe()));
    }
    s.push_str("</tbody></table>");

    s.push_str("<h2>The scene from above</h2><p class=\"meta\">Blue: pointing rays (to the object hit, else the table); green: palm groups; orange arrows: the taught moves. The robot looks up the page.</p>");
    s.push_str(&svg::top_view(&d.scene, &d.view, "scene"));

    s.push_str("<h2>Program</h2>");
    match &d.program {
        Some(p) => {
            let _ = write!(s, "<pre id=\"program\">{}</pre>", esc(p));
        }
        None => s.push_str(
            "<p id=\"program\">The tokens do not make a program (see the diagnostics).</p>",
        ),
    }
    s.push_str("<h2>Checked listing</h2>");
    match &d.listing {
        Some(l) => {
            let _ = write!(s, "<pre id=\"listing\">{}</pre>", esc(l));
        }
        None => s.push_str("<p id=\"listing\">No checked program (see the diagnostics).</p>"),
    }
    if !d.trace.is_empty() {
        s.push_str("<h2>Simulated run</h2><ol id=\"trace\">");
        for t in &d.trace {
            let _ = write!(s, "<li>{}</li>", esc(t));
        }
        s.push_str("</ol>");
    }
    let _ = write!(
        s,
        "<h2>Diagnostics ({})</h2><ul id=\"diagnostics\">",
        d.diagnostics.0.len()
    );
    if d.diagnostics.is_empty() {
        s.push_str("<li class=\"none\">none</li>");
    }
    for dg in d.diagnostics.iter() {
        s.push_str(&diagnostic_item(dg));
    }
    let _ = writeln!(s, "</ul><script>{SCRIPT}</script></body></html>");
    s
}
