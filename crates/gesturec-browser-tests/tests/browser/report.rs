//! `gesturec report` opened in Chromium: no console errors, one series per pose
//! per hand with a point per frame, and the page's text is what the compiler's
//! other commands print for the same session.

use crate::support::{gesturec, Browser};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::time::Duration;

const SESSION: &str = "examples/sessions/task4.jsonl";
const SCENE: &str = "examples/scenes/study.json";

fn write_report() -> (std::path::PathBuf, String) {
    let out = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("report-task4.html");
    let html_path = out.display().to_string();
    gesturec(&["report", SESSION, "--scene", SCENE, "-o", &html_path]);
    let html = std::fs::read_to_string(&out).unwrap();
    (out, html)
}

#[test]
fn report_is_self_contained() {
    let (_, html) = write_report();
    assert!(html.starts_with("<!DOCTYPE html>"));
    for bad in [
        "<link",
        "src=\"http",
        "href=\"http",
        "@import",
        "url(http",
        "src=\"/",
        "href=\"/",
    ] {
        assert!(
            !html.contains(bad),
            "the report refers outside itself: {bad}"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn report_opens_without_console_errors_and_plots_every_pose() {
    let (file, _) = write_report();
    // What the other commands say about the same session.
    let classify = gesturec(&["classify", SESSION, "--quiet"]);
    let mut frames_per_hand: BTreeMap<u64, usize> = BTreeMap::new();
    let mut poses: Vec<String> = Vec::new();
    for line in classify.lines() {
        let v: Value = serde_json::from_str(line).unwrap();
        *frames_per_hand
            .entry(v["hand"].as_u64().unwrap())
            .or_default() += 1;
        if poses.is_empty() {
            poses = v["p"].as_object().unwrap().keys().cloned().collect();
        }
    }
    let tokens = gesturec(&["tokens", SESSION, "--quiet"]);
    let n_tokens = tokens
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .count();
    let program = gesturec(&["compile", SESSION, "--emit", "ast"]);
    let listing = gesturec(&["compile", SESSION, "--scene", SCENE, "--emit", "listing"]);

    let Some(b) = Browser::start(
        "report_opens_without_console_errors_and_plots_every_pose",
        &[],
    )
    .await
    else {
        return;
    };
    b.client
        .goto(&format!("file://{}", file.display()))
        .await
        .unwrap();
    b.wait_for(
        "the report",
        "return document.readyState === 'complete'",
        Duration::from_secs(10),
    )
    .await;

    // every hand's timeline: one series per pose, in the model's order, a point per frame of that hand
    let plots = b
        .js(r#"return [...document.querySelectorAll('svg.timeline')].map(s => [Number(s.dataset.hand),
              [...s.querySelectorAll('polyline.series')].map(p => [p.dataset.pose, p.points.numberOfItems])]);"#)
        .await;
    let plots = plots.as_array().unwrap();
    assert_eq!(plots.len(), frames_per_hand.len(), "one plot per hand");
    assert!(poses.len() >= 10, "{poses:?}");
    for plot in plots {
        let hand = plot[0].as_u64().unwrap();
        let series = plot[1].as_array().unwrap();
        let names: Vec<&str> = series.iter().map(|p| p[0].as_str().unwrap()).collect();
        assert_eq!(
            names,
            poses.iter().map(String::as_str).collect::<Vec<_>>(),
            "one series per pose, in order"
        );
        for p in series {
            assert_eq!(
                p[1].as_u64().unwrap() as usize,
                frames_per_hand[&hand],
                "{p}"
            );
        }
    }
    // the tokens, their dwell windows, and the text that matters
    assert_eq!(
        b.js("return document.querySelectorAll('#tokens tr.token').length")
            .await,
        json!(n_tokens)
    );
    let dwells = b
        .js("return document.querySelectorAll('svg.timeline rect.dwell').length")
        .await;
    assert_eq!(dwells, json!(n_tokens * plots.len()));
    assert_eq!(
        b.js("return document.getElementById('program').textContent")
            .await,
        json!(program)
    );
    assert_eq!(
        b.js("return document.getElementById('listing').textContent")
            .await,
        json!(listing)
    );
    // task 4 points at cube_small, then at the box; every member of the palm's group is moved
    let rays = b
        .js("return [...document.querySelectorAll('#scene g.ray')].map(r => r.dataset.hit)")
        .await;
    assert_eq!(rays, json!(["cube_small", "box"]));
    let moves = b
        .js("return document.querySelectorAll('#scene g.move').length")
        .await
        .as_u64()
        .unwrap();
    let groups = b
        .js("return document.querySelectorAll('#scene g.group circle').length")
        .await
        .as_u64()
        .unwrap();
    assert!(
        moves >= 2 && moves == groups,
        "a move arrow from each group member: {moves} moves, {groups} members"
    );
    assert!(
        b.js("return document.querySelectorAll('#trace li').length")
            .await
            .as_u64()
            .unwrap()
            >= 1
    );
    assert_eq!(
        b.js("return document.querySelector('#diagnostics li').textContent")
            .await,
        json!("none")
    );

    // the legend hides a pose's series
    b.js("document.querySelector('.legend button[data-pose=point]').click(); return 0")
        .await;
    let hidden = b
        .js("return [...document.querySelectorAll('polyline.series[data-pose=point]')].every(p => getComputedStyle(p).display === 'none')")
        .await;
    assert_eq!(hidden, json!(true));
    b.js("document.querySelector('.legend button[data-pose=point]').click(); return 0")
        .await;

    b.client.set_window_size(1280, 2300).await.unwrap();
    let shot = b.screenshot("report-task4").await;
    let errors: Vec<_> = b
        .console()
        .await
        .into_iter()
        .filter(|(level, _)| level == "SEVERE")
        .collect();
    assert!(errors.is_empty(), "console errors: {errors:?}");
    eprintln!("report screenshot: {}", shot.display());
    b.close().await;
}
