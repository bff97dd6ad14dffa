//! The bad-input corpus (`tests/data/bad/`), replayed through the stand-alone
//! runner: every case's exit code and the first line of its diagnostic must
//! match its golden file, the case's own files must be unchanged afterwards
//! (no run may destroy its input), and no temporary output may be left.
//!
//! A case is `NAME.golden` (line 1: `exit N`, line 2: the first stderr line)
//! with its input `NAME.forces.jsonl` (run as the force stream) or
//! `NAME.config.json` (run as `--config` on `../forces_ok.jsonl`), or with
//! `NAME.args` giving the whole command line (`{}` stands for the case's
//! input file). Runs happen inside the corpus folder, so diagnostics name
//! files as `NAME.forces.jsonl`. `TACTILE_BLESS=1` rewrites the goldens.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad")
}

fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect()
}

fn args_of(dir: &Path, name: &str) -> Vec<String> {
    let input = ["forces.jsonl", "config.json"]
        .iter()
        .map(|ext| format!("{name}.{ext}"))
        .find(|f| dir.join(f).exists());
    let base = [
        "tactile",
        "--shape",
        "rectangle",
        "--width",
        "0.3",
        "--height",
        "0.2",
    ];
    let args_file = dir.join(format!("{name}.args"));
    if args_file.exists() {
        let text = std::fs::read_to_string(&args_file).unwrap();
        let input = input.unwrap_or_default();
        return text
            .split_whitespace()
            .map(|a| a.replace("{}", &input))
            .collect();
    }
    let input = input.unwrap_or_else(|| panic!("case {name} has no input file and no .args"));
    let mut v: Vec<String> = base.iter().map(|s| s.to_string()).collect();
    if input.ends_with(".config.json") {
        v.extend([
            "--config".to_string(),
            input,
            "../forces_ok.jsonl".to_string(),
        ]);
    } else {
        v.push(input);
    }
    v
}

#[test]
fn corpus_replays_its_goldens() {
    let dir = corpus();
    let bless = std::env::var_os("TACTILE_BLESS").is_some();
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let f = e.file_name().to_string_lossy().into_owned();
            let stem = f
                .strip_suffix(".golden")
                .or_else(|| f.strip_suffix(".args"))?;
            Some(stem.to_string())
        })
        .collect();
    for f in snapshot(&dir).keys() {
        for ext in [".forces.jsonl", ".config.json"] {
            if let Some(stem) = f.strip_suffix(ext) {
                names.push(stem.to_string());
            }
        }
    }
    names.sort();
    names.dedup();
    assert!(names.len() >= 40, "{} cases", names.len());
    let before = snapshot(&dir);
    let mut failures = Vec::new();
    for name in &names {
        let out = Command::new(env!("CARGO_BIN_EXE_gesturec-tactile"))
            .args(args_of(&dir, name))
            .current_dir(&dir)
            .output()
            .unwrap();
        let code = out
            .status
            .code()
            .map_or("signal".to_string(), |c| c.to_string());
        let stderr = String::from_utf8_lossy(&out.stderr);
        let got = format!("exit {code}\n{}\n", stderr.lines().next().unwrap_or(""));
        let golden = dir.join(format!("{name}.golden"));
        if bless {
            std::fs::write(&golden, &got).unwrap();
            continue;
        }
        let want = std::fs::read_to_string(&golden).unwrap_or_default();
        if got != want {
            failures.push(format!("{name}:\n  want {want:?}\n  got  {got:?}"));
        }
        if !(code == "0" || code == "1" || code == "2") {
            failures.push(format!("{name}: exit {code}"));
        }
        if !stderr.is_empty() && !stderr.lines().any(|l| l.contains("error[T")) {
            failures.push(format!("{name}: no coded diagnostic in {stderr}"));
        }
    }
    let after = snapshot(&dir);
    if !bless {
        assert_eq!(
            before.keys().collect::<Vec<_>>(),
            after.keys().collect::<Vec<_>>(),
            "files appeared or vanished"
        );
        for (k, v) in &before {
            assert!(after[k] == *v, "{k} was changed by its run");
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Every code the crate can report is listed in docs/tactile.md.
#[test]
fn every_code_is_documented() {
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/tactile.md"),
    )
    .unwrap();
    for c in gesturec_tactile::diag::Code::ALL {
        assert!(
            doc.contains(&format!("`{}`", c.as_str())),
            "{} missing from docs/tactile.md",
            c.as_str()
        );
    }
}
