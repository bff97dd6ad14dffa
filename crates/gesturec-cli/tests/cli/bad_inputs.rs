//! The bad-input corpus, whole commands (issue 13): every case of
//! `tests/data/bad/cli/cases.txt` through the real executable, with its exit code
//! and the first line of stderr compared with `tests/data/bad/cli/golden/NAME.txt`
//! (bless: `UPDATE_GOLDEN=1`, the one switch of `tests/it/golden.rs`); and the
//! cases that need pipes, stdin or temporary files.

#[allow(dead_code)] // the whole bless helper is shared; this module uses part of it
#[path = "../../../../tests/it/golden.rs"]
mod golden;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn gesturec(args: &[&str], stdin: Option<&[u8]>) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_gesturec"))
        .args(args)
        .current_dir(root())
        .stdin(if stdin.is_some() {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run gesturec");
    if let Some(bytes) = stdin {
        let mut w = child.stdin.take().unwrap();
        let bytes = bytes.to_vec();
        std::thread::spawn(move || {
            let _ = w.write_all(&bytes);
        });
    }
    child.wait_with_output().expect("wait for gesturec")
}

fn outcome(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr);
    let first = err
        .lines()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("(no diagnostic)");
    format!(
        "exit {}\n{first}\n",
        out.status
            .code()
            .map_or("signal".to_string(), |c| c.to_string())
    )
}

#[test]
fn every_command_case_gives_its_golden_outcome() {
    let cases = std::fs::read_to_string(root().join("tests/data/bad/cli/cases.txt")).unwrap();
    let before = std::fs::read(root().join("examples/tasks/task4.gest")).unwrap();
    let scene_before = std::fs::read(root().join("examples/scenes/study.json")).unwrap();
    let mut failures = Vec::new();
    let mut n = 0;
    for line in cases
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
    {
        let (name, args) = line.split_once('|').expect("NAME | ARGS");
        let (name, args) = (name.trim(), args.split_whitespace().collect::<Vec<_>>());
        let t = Instant::now();
        let out = gesturec(&args, None);
        assert!(
            t.elapsed() < Duration::from_secs(20),
            "{name}: took {:?}",
            t.elapsed()
        );
        let got = outcome(&out);
        assert!(
            !got.starts_with("exit signal"),
            "{name}: killed by a signal"
        );
        assert!(
            !String::from_utf8_lossy(&out.stderr).contains("panicked"),
            "{name}: panicked"
        );
        assert!(
            !String::from_utf8_lossy(&out.stdout).contains("inf"),
            "{name}: a non-finite number in the output"
        );
        let path = root()
            .join("tests/data/bad/cli/golden")
            .join(format!("{name}.txt"));
        if let Some(d) = golden::compare(&path, &got) {
            failures.push(d);
        }
        n += 1;
    }
    assert!(n >= 15, "only {n} cases");
    assert_eq!(
        std::fs::read(root().join("examples/tasks/task4.gest")).unwrap(),
        before,
        "an input was overwritten"
    );
    assert_eq!(
        std::fs::read(root().join("examples/scenes/study.json")).unwrap(),
        scene_before,
        "the scene was overwritten"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

fn tempdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gesturec-bad-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn stdin_is_read_once_by_dash_and_dev_stdin() {
    let script = std::fs::read(root().join("examples/tasks/task1.gest")).unwrap();
    let want = gesturec(
        &[
            "compile",
            "examples/tasks/task1.gest",
            "--scene",
            "examples/scenes/study.json",
        ],
        None,
    );
    assert_eq!(want.status.code(), Some(0));
    for input in ["-", "/dev/stdin"] {
        let out = gesturec(
            &["compile", input, "--scene", "examples/scenes/study.json"],
            Some(&script),
        );
        assert_eq!(
            out.status.code(),
            Some(0),
            "{input}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(
            out.stdout, want.stdout,
            "{input}: the piped script gave another program"
        );
    }
    // A session on stdin, and a scene on stdin.
    let session = std::fs::read(root().join("examples/sessions/task1.jsonl")).unwrap();
    let out = gesturec(&["compile", "-", "--emit", "tokens"], Some(&session));
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!out.stdout.is_empty());
    let scene = std::fs::read(root().join("examples/scenes/study.json")).unwrap();
    let out = gesturec(
        &["simulate", "examples/tasks/task1.gest", "--scene", "-"],
        Some(&scene),
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = gesturec(&["simulate", "-", "--scene", "-"], Some(&scene));
    assert_eq!(out.status.code(), Some(2));
}

#[cfg(unix)]
#[test]
fn a_named_pipe_is_read_once_and_does_not_block() {
    let d = tempdir("fifo");
    let fifo = d.join("script.fifo");
    let ok = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !ok {
        eprintln!("mkfifo is not available: skipping the named-pipe case");
        return;
    }
    let script = std::fs::read(root().join("examples/tasks/task1.gest")).unwrap();
    for cmd in ["compile", "simulate"] {
        let (f, s) = (fifo.clone(), script.clone());
        let writer = std::thread::spawn(move || {
            let mut w = std::fs::OpenOptions::new().write(true).open(f).unwrap();
            let _ = w.write_all(&s);
        });
        let t = Instant::now();
        let out = gesturec(
            &[
                cmd,
                fifo.to_str().unwrap(),
                "--scene",
                "examples/scenes/study.json",
            ],
            None,
        );
        assert_eq!(
            out.status.code(),
            Some(0),
            "{cmd}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(t.elapsed() < Duration::from_secs(20));
        writer.join().unwrap();
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn an_output_that_is_an_input_is_refused_even_through_a_link() {
    let d = tempdir("same");
    let script = d.join("task1.gest");
    std::fs::copy(root().join("examples/tasks/task1.gest"), &script).unwrap();
    let before = std::fs::read(&script).unwrap();
    let hard = d.join("other-name.gest");
    std::fs::hard_link(&script, &hard).unwrap();
    for out_path in [&script, &hard] {
        let out = gesturec(
            &[
                "compile",
                script.to_str().unwrap(),
                "-o",
                out_path.to_str().unwrap(),
            ],
            None,
        );
        assert_eq!(
            out.status.code(),
            Some(2),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(String::from_utf8_lossy(&out.stderr).contains("E0903"));
        assert_eq!(std::fs::read(&script).unwrap(), before);
    }
    // A failed run leaves an existing output as it was, and no temporary file.
    let target = d.join("out.json");
    std::fs::write(&target, "keep me").unwrap();
    let out = gesturec(
        &[
            "compile",
            "tests/data/bad/lib/gest_bad_utf8.gest",
            "--scene",
            "examples/scenes/study.json",
            "-o",
            target.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep me");
    let ok = gesturec(
        &[
            "compile",
            script.to_str().unwrap(),
            "--scene",
            "examples/scenes/study.json",
            "-o",
            target.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    assert!(std::fs::read_to_string(&target)
        .unwrap()
        .contains("gesturec-ir"));
    let names: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(names.len(), 3, "a temporary file was left: {names:?}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn classify_never_prints_non_finite_times() {
    let out = gesturec(
        &["classify", "tests/data/bad/lib/mp_inf_time.mp.jsonl"],
        None,
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(!text.contains("inf") && !text.contains("NaN"), "{text}");
    for l in text.lines() {
        serde_json::from_str::<serde_json::Value>(l).expect("every line is JSON");
    }
}

#[test]
fn the_labs_streaming_outputs_are_written_atomically() {
    // synth, synth-idle: a rejected run leaves an existing `-o` file as it was
    // (and no temporary file); `-o` naming the script is refused (E0903).
    let d = tempdir("synth");
    let target = d.join("session.jsonl");
    std::fs::write(&target, "keep me").unwrap();
    let bad = d.join("bad.gest");
    std::fs::write(&bad, "point @red frobnicate\n").unwrap();
    let t = target.to_str().unwrap();
    let out = gesturec(&["synth", bad.to_str().unwrap(), "-o", t], None);
    assert_eq!(out.status.code(), Some(1), "{}", outcome(&out));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep me");
    let out = gesturec(&["synth-idle", "--seconds=-1", "-o", t], None);
    assert_eq!(out.status.code(), Some(1), "{}", outcome(&out));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep me");
    let script = d.join("task1.gest");
    std::fs::copy(root().join("examples/tasks/task1.gest"), &script).unwrap();
    let before = std::fs::read(&script).unwrap();
    let s = script.to_str().unwrap();
    let out = gesturec(&["synth", s, "-o", s], None);
    assert_eq!(out.status.code(), Some(2), "{}", outcome(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("E0903"));
    assert_eq!(std::fs::read(&script).unwrap(), before);
    let ok = gesturec(
        &["synth", s, "--scene", "examples/scenes/study.json", "-o", t],
        None,
    );
    assert_eq!(ok.status.code(), Some(0), "{}", outcome(&ok));
    assert!(std::fs::read_to_string(&target)
        .unwrap()
        .contains("gesturec-session"));
    let names: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(names.len(), 3, "a temporary file was left: {names:?}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// Opens `pipe` for writing without blocking and closes it at once: a reader still
/// waiting in `open` (the command under test never opened the pipe) then reads an empty
/// stream instead of waiting for ever; with no reader left the open fails, harmlessly.
#[cfg(unix)]
fn unblock_reader(pipe: &std::path::Path) {
    use std::os::unix::fs::OpenOptionsExt;
    #[cfg(target_os = "linux")]
    const O_NONBLOCK: i32 = 0o4000;
    #[cfg(not(target_os = "linux"))]
    const O_NONBLOCK: i32 = 0x4;
    let _ = std::fs::OpenOptions::new()
        .write(true)
        .custom_flags(O_NONBLOCK)
        .open(pipe);
}

#[cfg(unix)]
#[test]
fn an_output_through_a_link_or_into_a_pipe_keeps_the_link_and_the_pipe() {
    // `-o` naming a symbolic link replaces the link's target (the link stays); naming a
    // pipe (or a device such as /dev/null) writes into it instead of replacing it by a
    // regular file (crates/gesturec-fsio).
    use std::os::unix::fs::FileTypeExt;
    let d = tempdir("links");
    let real = d.join("real.json");
    std::fs::write(&real, "old").unwrap();
    let link = d.join("link.json");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let out = gesturec(
        &[
            "compile",
            "examples/tasks/task1.gest",
            "--scene",
            "examples/scenes/study.json",
            "-o",
            link.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(out.status.code(), Some(0), "{}", outcome(&out));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::read_to_string(&real)
        .unwrap()
        .contains("gesturec-ir"));
    let pipe = d.join("pipe");
    let made = std::process::Command::new("mkfifo").arg(&pipe).status();
    if made.is_ok_and(|s| s.success()) {
        let reader = {
            let p = pipe.clone();
            std::thread::spawn(move || std::fs::read_to_string(p).unwrap())
        };
        let out = gesturec(
            &[
                "compile",
                "examples/tasks/task1.gest",
                "--emit",
                "tokens",
                "-o",
                pipe.to_str().unwrap(),
            ],
            None,
        );
        // Had the pipe been replaced by a regular file, the reader would wait for ever
        // on the old one: check that first, and never join a reader left waiting.
        assert!(
            std::fs::metadata(&pipe).unwrap().file_type().is_fifo(),
            "the pipe was replaced by a regular file"
        );
        unblock_reader(&pipe);
        assert_eq!(out.status.code(), Some(0), "{}", outcome(&out));
        let got = reader.join().unwrap();
        assert!(got.contains("point"), "{got}");
    } else {
        eprintln!("mkfifo is not available: the pipe case is skipped");
    }
    let names: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert!(
        names.iter().all(|n| !n.to_string_lossy().ends_with(".tmp")),
        "a temporary file was left: {names:?}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[cfg(unix)]
#[test]
fn an_interrupted_run_leaves_its_output_as_it_was_and_no_temporary_file() {
    // Ctrl-C (SIGINT) or `kill` (SIGTERM) in the middle of a long `-o FILE` run: the
    // file keeps its old bytes, the hidden temporary file the run was writing is
    // deleted, and the exit status is 128 + the signal's number.
    let d = tempdir("interrupt");
    let out = d.join("idle.jsonl");
    for (signal, number) in [("INT", libc::SIGINT), ("TERM", libc::SIGTERM)] {
        std::fs::write(&out, "old").unwrap();
        let child = Command::new(env!("CARGO_BIN_EXE_gesturec"))
            .args(["synth-idle", "--seconds", "1000000", "-o"])
            .arg(&out)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("run gesturec");
        let temporaries = || -> Vec<String> {
            std::fs::read_dir(&d)
                .unwrap()
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".tmp"))
                .collect()
        };
        // Wait until the run is writing (its temporary file has bytes), at most 60 s.
        let start = Instant::now();
        let writing = loop {
            let busy = temporaries()
                .iter()
                .any(|n| std::fs::metadata(d.join(n)).is_ok_and(|m| m.len() > 0));
            if busy || start.elapsed() > Duration::from_secs(60) {
                break busy;
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        // SAFETY: kill(2) on the child's pid, which has not been waited for yet (so it
        // cannot have been reused).
        let sent = unsafe { libc::kill(child.id() as libc::pid_t, number) };
        assert_eq!(sent, 0, "kill -{signal}");
        let done = child.wait_with_output().expect("wait for gesturec");
        assert!(writing, "the run never started writing its temporary file");
        assert_eq!(done.status.code(), Some(128 + number), "SIG{signal}");
        let err = String::from_utf8_lossy(&done.stderr);
        assert!(
            err.contains(&format!("interrupted (SIG{signal})")) && err.contains("not written"),
            "{err}"
        );
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "old", "SIG{signal}");
        assert!(
            temporaries().is_empty(),
            "SIG{signal} left {:?}",
            temporaries()
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn files_saved_with_a_byte_order_mark_read_as_without_one() {
    // Windows editors start UTF-8 files with EF BB BF: every reader (script, scene,
    // session, tactile forces, circle arena) gives the same result as without it.
    let d = tempdir("bom");
    let with_bom = |src: &str, name: &str| {
        let mut bytes = b"\xEF\xBB\xBF".to_vec();
        bytes.extend(std::fs::read(root().join(src)).unwrap());
        let p = d.join(name);
        std::fs::write(&p, bytes).unwrap();
        p.to_str().unwrap().to_string()
    };
    let gest = with_bom("examples/tasks/task1.gest", "task1.gest");
    let scene = with_bom("examples/scenes/study.json", "study.json");
    let session = with_bom("examples/sessions/task1.jsonl", "task1.jsonl");
    let forces = with_bom("examples/tactile/widen_rectangle.jsonl", "forces.jsonl");
    let arena = with_bom("examples/circle/thesis-r2r3-left.json", "arena.json");
    let runs: [(Vec<&str>, Vec<&str>); 4] = [
        (
            vec!["compile", &gest, "--scene", &scene],
            vec![
                "compile",
                "examples/tasks/task1.gest",
                "--scene",
                "examples/scenes/study.json",
            ],
        ),
        (
            vec!["tokens", &session],
            vec!["tokens", "examples/sessions/task1.jsonl"],
        ),
        (
            vec![
                "tactile",
                &forces,
                "--shape",
                "rectangle",
                "--width",
                "0.3",
                "--height",
                "0.2",
            ],
            vec![
                "tactile",
                "examples/tactile/widen_rectangle.jsonl",
                "--shape",
                "rectangle",
                "--width",
                "0.3",
                "--height",
                "0.2",
            ],
        ),
        (
            vec!["circle", &arena],
            vec!["circle", "examples/circle/thesis-r2r3-left.json"],
        ),
    ];
    for (bom, plain) in runs {
        let a = gesturec(&bom, None);
        let b = gesturec(&plain, None);
        assert_eq!(a.status.code(), Some(0), "{bom:?}: {}", outcome(&a));
        assert_eq!(b.status.code(), Some(0), "{plain:?}: {}", outcome(&b));
        // The outputs agree except where they name their input file.
        let strip = |o: &std::process::Output, names: &[&str]| {
            let mut t = String::from_utf8_lossy(&o.stdout).into_owned();
            for n in names {
                t = t.replace(n, "INPUT");
            }
            t
        };
        assert_eq!(
            strip(&a, &bom[1..2]),
            strip(&b, &plain[1..2]),
            "{bom:?} and {plain:?} differ"
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}
