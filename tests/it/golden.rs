//! The one bless switch of the golden files: `UPDATE_GOLDEN=1 cargo test` rewrites
//! every golden file from the current output; without it, a difference fails the test.

use std::path::Path;

/// Whether this run blesses (rewrites) the golden files.
pub fn blessing() -> bool {
    std::env::var_os("UPDATE_GOLDEN").is_some()
}

/// Compares `actual` with the golden file at `path` (writing it when blessing);
/// returns a description of the difference, if any.
pub fn compare(path: &Path, actual: &str) -> Option<String> {
    if blessing() {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).expect("create the golden folder");
        }
        std::fs::write(path, actual).expect("write the golden file");
        return None;
    }
    match std::fs::read_to_string(path) {
        Ok(expected) if expected == actual => None,
        Ok(expected) => Some(format!(
            "{} differs\n--- expected\n{expected}\n--- actual\n{actual}",
            path.display()
        )),
        Err(_) => Some(format!(
            "{} is missing (bless with UPDATE_GOLDEN=1)",
            path.display()
        )),
    }
}

/// Asserts that `actual` equals the golden file at `path` (writing it when blessing).
pub fn assert_golden(path: &Path, actual: &str) {
    if let Some(diff) = compare(path, actual) {
        panic!("{diff}");
    }
}
