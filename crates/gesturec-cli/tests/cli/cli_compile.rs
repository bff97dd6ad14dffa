//! The `gesturec compile` command line: outputs and exit codes (0 ok, 1 rejected, 2 usage/I-O).

use std::process::Command;

fn gesturec(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gesturec"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .expect("run gesturec")
}

#[test]
fn task4_ast_shows_the_for_each_branch_structure() {
    let out = gesturec(&["compile", "examples/tasks/task4.gest", "--emit", "ast"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let fe = text.find("for-each group palm").expect("for-each");
    let br = text.find("if pinch 0.04").expect("branch");
    let mv = text.find("move pick @cube_small place @box").expect("move");
    assert!(fe < br && br < mv, "{text}");
}

#[test]
fn emitted_tokens_reparse_to_the_same_ast() {
    let dir = tempdir();
    let toks = gesturec(&[
        "compile",
        "tests/data/golden/ok/nest_deep_mixed.gest",
        "--emit",
        "tokens",
    ]);
    assert_eq!(toks.status.code(), Some(0));
    let path = dir.join("tokens.gest");
    std::fs::write(&path, &toks.stdout).unwrap();
    let a = gesturec(&[
        "compile",
        "tests/data/golden/ok/nest_deep_mixed.gest",
        "--emit",
        "ast",
    ]);
    let b = gesturec(&["compile", path.to_str().unwrap(), "--emit", "ast"]);
    assert_eq!(a.stdout, b.stdout);
    assert!(!a.stdout.is_empty());
}

#[test]
fn ast_json_is_valid_json() {
    let out = gesturec(&[
        "compile",
        "examples/tasks/task4.gest",
        "--emit",
        "ast",
        "--format",
        "json",
    ]);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(v["body"][0]["stmt"], "for_each");
}

#[test]
fn rejected_input_exits_1_with_a_located_coded_diagnostic() {
    let out = gesturec(&[
        "compile",
        "tests/data/golden/err/unclosed_loop.gest",
        "--emit",
        "ast",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("E0102") && err.contains("unclosed_loop.gest:1:1"),
        "{err}"
    );
}

#[test]
fn missing_file_and_bad_usage_exit_2() {
    assert_eq!(
        gesturec(&["compile", "no/such/file.gest"]).status.code(),
        Some(2)
    );
    assert_eq!(gesturec(&["compile"]).status.code(), Some(2));
    assert_eq!(
        gesturec(&["compile", "examples/tasks/task4.gest", "--emit", "nonsense"])
            .status
            .code(),
        Some(2)
    );
    assert_eq!(gesturec(&["--help"]).status.code(), Some(0));
}

fn tempdir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!(
        "gesturec-cli-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}
