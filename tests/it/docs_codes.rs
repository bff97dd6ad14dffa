//! Every diagnostic code used in the sources is documented under `docs/`.

use std::collections::BTreeSet;
use std::path::Path;

fn files(dir: &Path, ext: &str, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            files(&p, ext, out);
        } else if p.extension().is_some_and(|x| x == ext) {
            out.push(p);
        }
    }
}

fn codes(text: &str) -> BTreeSet<String> {
    let b = text.as_bytes();
    let mut out = BTreeSet::new();
    for i in 0..b.len().saturating_sub(4) {
        let word_start = i == 0 || !b[i - 1].is_ascii_alphanumeric();
        let word_end = i + 5 >= b.len() || !b[i + 5].is_ascii_alphanumeric();
        if word_start
            && word_end
            && (b[i] == b'E' || b[i] == b'W')
            && b[i + 1] == b'0'
            && b[i + 2..i + 5].iter().all(u8::is_ascii_digit)
        {
            out.insert(text[i..i + 5].to_string());
        }
    }
    out
}

#[test]
fn every_code_in_src_is_documented() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut src = Vec::new();
    for dir in ["src", "crates/gesturec-lab/src", "crates/gesturec-cli/src"] {
        files(&root.join(dir), "rs", &mut src);
    }
    let mut docs = Vec::new();
    files(&root.join("docs"), "md", &mut docs);
    let used: BTreeSet<String> = src
        .iter()
        .flat_map(|p| codes(&std::fs::read_to_string(p).unwrap()))
        .collect();
    let documented: BTreeSet<String> = docs
        .iter()
        .flat_map(|p| codes(&std::fs::read_to_string(p).unwrap()))
        .collect();
    assert!(used.len() > 20, "found only {} codes in src/", used.len());
    let missing: Vec<&String> = used.difference(&documented).collect();
    assert!(
        missing.is_empty(),
        "codes used in src/ but described in no docs/*.md: {missing:?}"
    );
}
