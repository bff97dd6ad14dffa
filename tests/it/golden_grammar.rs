//! Golden tests for the language: `tests/data/golden/ok/*.gest` → `.ast`,
//! `tests/data/golden/err/*.gest` → `.err` (rendered diagnostics),
//! `tests/data/golden/warn/*.gest` → `.out` (warnings, then the AST).
//! Run with `UPDATE_GOLDEN=1 cargo test --test golden_grammar` to bless.

use gesturec::diagnostics::{render_all, Source};
use gesturec::language::parser;
use std::fs;
use std::path::{Path, PathBuf};

fn cases(dir: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/golden")
        .join(dir);
    let mut v: Vec<PathBuf> = fs::read_dir(&root)
        .unwrap_or_else(|e| panic!("{}: {e}", root.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "gest"))
        .collect();
    v.sort();
    assert!(!v.is_empty(), "no golden cases in {}", root.display());
    v
}

fn check(path: &Path, ext: &str, actual: &str, failures: &mut Vec<String>) {
    failures.extend(crate::golden::compare(&path.with_extension(ext), actual));
}

fn name_of(path: &Path, dir: &str) -> String {
    format!("{dir}/{}", path.file_name().unwrap().to_string_lossy())
}

#[test]
fn ok_scripts_parse_to_their_golden_ast_and_round_trip() {
    let mut failures = Vec::new();
    for path in cases("ok") {
        let src = fs::read_to_string(&path).unwrap();
        let parsed = parser::parse(
            gesturec::language::lexer::lex(&src)
                .unwrap_or_else(|d| panic!("{}: {d}", path.display())),
        );
        assert!(
            parsed.diagnostics.is_empty(),
            "{}: unexpected diagnostics {}",
            path.display(),
            parsed.diagnostics
        );
        let program = parsed.program.expect("program");
        let pretty = program.pretty();
        check(&path, "ast", &pretty, &mut failures);
        // The printed .gest form parses back to the same AST.
        let again = gesturec::parse_script(&program.to_gest())
            .unwrap_or_else(|d| panic!("{}: reprint does not parse: {d}", path.display()));
        assert_eq!(
            again.pretty(),
            pretty,
            "{}: round trip changed the AST",
            path.display()
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn err_scripts_give_their_golden_diagnostics() {
    let mut failures = Vec::new();
    for path in cases("err") {
        let src = fs::read_to_string(&path).unwrap();
        let name = name_of(&path, "err");
        let ds = match gesturec::parse_script(&src) {
            Ok(p) => panic!(
                "{}: expected an error, parsed to\n{}",
                path.display(),
                p.pretty()
            ),
            Err(ds) => ds,
        };
        for d in ds.iter() {
            assert!(
                d.code.starts_with('E') || d.code.starts_with('W'),
                "{name}: bad code {}",
                d.code
            );
            assert!(d.span().is_some(), "{name}: diagnostic {d} has no location");
            assert!(d.help.is_some(), "{name}: diagnostic {d} has no hint");
        }
        check(
            &path,
            "err",
            &render_all(
                &ds,
                Source::Script {
                    name: &name,
                    text: &src,
                },
            ),
            &mut failures,
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn warn_scripts_parse_with_their_golden_warnings() {
    let mut failures = Vec::new();
    for path in cases("warn") {
        let src = fs::read_to_string(&path).unwrap();
        let name = name_of(&path, "warn");
        let parsed = parser::parse(gesturec::language::lexer::lex(&src).unwrap());
        let program = parsed
            .program
            .unwrap_or_else(|| panic!("{name}: {}", parsed.diagnostics));
        assert!(!parsed.diagnostics.is_empty(), "{name}: expected warnings");
        assert!(
            !parsed.diagnostics.has_errors(),
            "{name}: expected only warnings"
        );
        let out = format!(
            "{}\n{}",
            render_all(
                &parsed.diagnostics,
                Source::Script {
                    name: &name,
                    text: &src
                }
            ),
            program.pretty()
        );
        check(&path, "out", &out, &mut failures);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}
