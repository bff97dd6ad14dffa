//! Safe input and output: every read capped, `-` for stdin, every input read
//! once, outputs written through a temporary file renamed at the end, and an
//! output that is one of the inputs refused; strict JSON (duplicate keys rejected).
//!
//! Takes: paths (or `-`), the caps ([`Limits`]), output text.
//! Gives: bytes or UTF-8 text of an input (E0902 too large, E0904 invalid UTF-8
//! with line and column: exit 1; E0901 unreadable: exit 2), [`write_atomic`]
//! (E0901), [`refuse_same_file`] (E0903), [`json_value`] (one rule for
//! duplicate keys in every JSON reader: rejected, with line and column).
//! Must never: hold a stage's logic, read without a cap, or leave a half-written
//! output behind.
//!
//! The caps and their flags are listed in `docs/errors.md`, "Resource limits".

use crate::diagnostics::{Diagnostic, Error, Severity};
use std::io::{BufRead, Read, Write};
use std::path::Path;

/// Default cap on a whole-file input (`.gest` script, scene, IR, calibration): 64 MiB.
pub const DEFAULT_MAX_INPUT_BYTES: u64 = 64 << 20;

/// The caps on reading one input (whole files; session lines have their own in
/// [`crate::hands::session::SessionLimits`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// The most bytes a whole-file input may have (`--max-input-bytes`).
    pub max_input_bytes: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_input_bytes: DEFAULT_MAX_INPUT_BYTES,
        }
    }
}

/// True for the path `-`, which names stdin (or stdout for `-o -`).
pub fn is_stdin(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// The name of an input in messages: its path, or `stdin` for `-`.
pub fn display_name(path: &Path) -> String {
    if is_stdin(path) {
        "stdin".to_string()
    } else {
        path.display().to_string()
    }
}

/// Opens an input once for streaming: a file, or stdin for `-`.
pub fn open(path: &Path) -> Result<Box<dyn BufRead>, Error> {
    if is_stdin(path) {
        return Ok(Box::new(std::io::BufReader::with_capacity(
            1 << 16,
            std::io::stdin(),
        )));
    }
    let f = std::fs::File::open(path).map_err(|e| Error::io(&display_name(path), &e))?;
    let mut r = std::io::BufReader::with_capacity(1 << 16, f);
    skip_bom(&mut r).map_err(|e| Error::io(&display_name(path), &e))?;
    Ok(Box::new(r))
}

/// The UTF-8 byte order mark (`gesturec_fsio::BOM`): dropped where inputs are opened.
pub use gesturec_fsio::{strip_bom, BOM};

/// Consumes a leading [`BOM`] from a freshly opened file reader (a file's first read
/// gives at least 3 bytes unless the file is shorter).
fn skip_bom(r: &mut impl BufRead) -> std::io::Result<()> {
    let buf = loop {
        match r.fill_buf() {
            Ok(b) => break b,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        }
    };
    if buf.starts_with(BOM) {
        r.consume(BOM.len());
    }
    Ok(())
}

/// Opens an input once and reads its first bytes (up to 512, or to the first
/// non-blank byte) to tell its format, without reading it twice: gives those
/// bytes and a reader that yields the whole input from the start.
pub fn open_sniffed(path: &Path) -> Result<(Vec<u8>, Box<dyn BufRead>), Error> {
    let mut r = open(path)?;
    let mut head = Vec::with_capacity(512);
    loop {
        let buf = match r.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(Error::io(&display_name(path), &e)),
        };
        if buf.is_empty() {
            break;
        }
        let n = buf.len().min(512 - head.len());
        head.extend_from_slice(&buf[..n]);
        r.consume(n);
        if head.len() >= 512 || head.iter().any(|b| !b.is_ascii_whitespace()) {
            break;
        }
    }
    let rest: Box<dyn BufRead> = Box::new(std::io::BufReader::with_capacity(
        1 << 16,
        std::io::Cursor::new(head.clone()).chain(r),
    ));
    Ok((head, rest))
}

/// Reads a whole input from `reader` up to `limits.max_input_bytes` (E0902, exit 1, beyond).
pub fn read_capped(mut reader: impl Read, name: &str, limits: &Limits) -> Result<Vec<u8>, Error> {
    let mut out = Vec::new();
    let max = limits.max_input_bytes;
    (&mut reader)
        .take(max.saturating_add(1))
        .read_to_end(&mut out)
        .map_err(|e| Error::io(name, &e))?;
    if out.len() as u64 > max {
        return Err(too_big(name, max));
    }
    Ok(out)
}

fn too_big(name: &str, max: u64) -> Error {
    Error::Rejected(crate::Diagnostics::one(
        Diagnostic::unlocated(
            "E0902",
            Severity::Error,
            format!("{name} is larger than {max} bytes, the input limit"),
        )
        .with_help("raise the limit with --max-input-bytes if the input really is this large"),
    ))
}

/// Reads a whole file (or stdin for `-`) once, capped.
pub fn read_bytes(path: &Path, limits: &Limits) -> Result<Vec<u8>, Error> {
    let name = display_name(path);
    if !is_stdin(path) {
        // A regular file over the cap is refused before reading it.
        if let Ok(m) = std::fs::metadata(path) {
            if m.is_file() && m.len() > limits.max_input_bytes {
                return Err(too_big(&name, limits.max_input_bytes));
            }
        }
    }
    read_capped(open(path)?, &name, limits)
}

/// Reads a whole text file (or stdin for `-`) once, capped, as UTF-8.
pub fn read_text(path: &Path, limits: &Limits) -> Result<String, Error> {
    utf8(read_bytes(path, limits)?, &display_name(path))
}

/// The bytes as UTF-8, or E0904 (exit 1) naming the line and column of the first bad byte.
pub fn utf8(bytes: Vec<u8>, name: &str) -> Result<String, Error> {
    if let Some(problem) = gesturec_fsio::utf16_problem(&bytes) {
        return Err(Error::Rejected(crate::Diagnostics::one(
            Diagnostic::unlocated("E0904", Severity::Error, format!("{name} is {problem}"))
                .with_help(gesturec_fsio::UTF16_HELP),
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let good = &e.as_bytes()[..at];
        let line = good.iter().filter(|b| **b == b'\n').count() + 1;
        let line_start = good.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1);
        let col = String::from_utf8_lossy(&good[line_start..]).chars().count() + 1;
        Error::Rejected(crate::Diagnostics::one(
            Diagnostic::unlocated(
                "E0904",
                Severity::Error,
                format!("{name}: line {line}, column {col}: invalid UTF-8 (byte 0x{:02x} at offset {at})", e.as_bytes()[at]),
            )
            .with_help("save the file as UTF-8 text"),
        ))
    })
}

/// Refuses (E0903, exit 2) an output that is the same file as one of the inputs
/// (compared by device and inode, so links and other spellings are caught).
pub fn refuse_same_file(output: Option<&Path>, inputs: &[&Path]) -> Result<(), Error> {
    let Some(out) = output.filter(|p| !is_stdin(p)) else {
        return Ok(());
    };
    for input in inputs.iter().filter(|p| !is_stdin(p)) {
        if gesturec_fsio::same_file(out, input) {
            return Err(Error::Io(
                Diagnostic::unlocated(
                    "E0903",
                    Severity::Error,
                    format!(
                        "the output {} is the input {}: writing it would destroy the input",
                        out.display(),
                        input.display()
                    ),
                )
                .with_help("write the output to another file"),
            ));
        }
    }
    Ok(())
}

/// An output file written through a temporary file beside it, renamed over the
/// destination by [`AtomicFile::commit`]; dropped without commit, the temporary file is
/// removed and the destination is untouched. An existing device or pipe (`-o
/// /dev/null`) is written directly and a link is followed (`gesturec_fsio`): neither is
/// ever replaced by a regular file. Errors are E0901 naming the output.
pub struct AtomicFile {
    inner: gesturec_fsio::AtomicFile,
    name: String,
}

impl AtomicFile {
    /// Opens the output (E0901 when it cannot be: a directory, a missing folder, no
    /// permission).
    pub fn create(dest: &Path) -> Result<AtomicFile, Error> {
        let name = display_name(dest);
        match gesturec_fsio::AtomicFile::create(dest) {
            Ok(inner) => Ok(AtomicFile { inner, name }),
            Err(e) => Err(output_error(dest, &name, &e)),
        }
    }

    /// Flushes, syncs and renames the temporary file over the destination.
    pub fn commit(self) -> Result<(), Error> {
        let name = self.name;
        self.inner.commit().map_err(|e| Error::io(&name, &e))
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.inner.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// E0901 for an output that cannot be opened (a missing folder named as such).
fn output_error(dest: &Path, name: &str, e: &std::io::Error) -> Error {
    let d = Diagnostic::unlocated(
        "E0901",
        Severity::Error,
        format!(
            "cannot write {name}: {}",
            gesturec_fsio::create_problem(dest, e)
        ),
    );
    Error::Io(match gesturec_fsio::create_help(dest, e) {
        Some(h) => d.with_help(h),
        None => d,
    })
}

/// Writes `bytes` to `path` through a temporary file renamed at the end
/// (`-`: stdout). A failure leaves the destination as it was.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    if is_stdin(path) {
        let mut out = std::io::stdout().lock();
        return out
            .write_all(bytes)
            .and_then(|_| out.flush())
            .map_err(|e| Error::io("stdout", &e));
    }
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes)
        .map_err(|e| Error::io(&display_name(path), &e))?;
    f.commit()
}

/// The deepest JSON nesting the readers accept (objects and lists inside one
/// another): enough for IR of the deepest script the parser allows.
pub const MAX_JSON_DEPTH: usize = 1024;

/// Parses JSON text into a value with one rule for every reader: a duplicate
/// key in an object is an error (with line and column, as serde_json's other
/// errors). Nesting deeper than [`MAX_JSON_DEPTH`] is an error too.
pub fn json_value(bytes: &[u8]) -> Result<serde_json::Value, serde_json::Error> {
    let bytes = strip_bom(bytes);
    let strict = || {
        let mut de = serde_json::Deserializer::from_slice(bytes);
        // Depth is bounded by `Strict` itself (serde_json's own limit is 128).
        de.disable_recursion_limit();
        let v = serde::de::DeserializeSeed::deserialize(Strict(0), &mut de)?;
        de.end()?;
        Ok(v)
    };
    if scan_depth(bytes) <= SHALLOW {
        strict()
    } else {
        deep_stack(strict)
    }
}

/// Nesting up to which readers run on the caller's stack.
const SHALLOW: usize = 64;

/// The deepest nesting of `[` and `{` outside strings (no recursion; the text
/// need not be valid JSON).
fn scan_depth(bytes: &[u8]) -> usize {
    let (mut depth, mut deepest, mut in_str, mut esc) = (0usize, 0usize, false, false);
    for &b in bytes {
        if in_str {
            match (esc, b) {
                (true, _) => esc = false,
                (false, b'\\') => esc = true,
                (false, b'"') => in_str = false,
                _ => {}
            }
            continue;
        }
        match b {
            b'"' => in_str = true,
            b'[' | b'{' => {
                depth += 1;
                deepest = deepest.max(depth);
            }
            b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    deepest
}

/// Runs `f` on a thread whose stack holds [`MAX_JSON_DEPTH`] levels of nesting.
fn deep_stack<T: Send>(
    f: impl FnOnce() -> Result<T, serde_json::Error> + Send,
) -> Result<T, serde_json::Error> {
    use serde::de::Error as _;
    std::thread::scope(|s| {
        std::thread::Builder::new()
            .stack_size(256 << 20)
            .spawn_scoped(s, f)
            .map_err(|e| serde_json::Error::custom(format!("cannot start the reader: {e}")))?
            .join()
            .unwrap_or_else(|_| Err(serde_json::Error::custom("the JSON reader failed")))
    })
}

/// Deserialises a typed value from JSON text after checking it with
/// [`json_value`]'s rules (duplicate keys anywhere, depth), without serde_json's
/// recursion limit of 128 (so the compiler's deepest IR reads back).
pub fn json_typed<T: serde::de::DeserializeOwned + Send>(
    text: &str,
) -> Result<T, serde_json::Error> {
    let text = text.strip_prefix('\u{FEFF}').unwrap_or(text);
    let typed = || {
        json_value(text.as_bytes())?;
        let mut de = serde_json::Deserializer::from_str(text);
        de.disable_recursion_limit();
        let v = T::deserialize(&mut de)?;
        de.end()?;
        Ok(v)
    };
    if scan_depth(text.as_bytes()) <= SHALLOW {
        typed()
    } else {
        deep_stack(typed)
    }
}

struct Strict(usize);

impl<'de> serde::de::DeserializeSeed<'de> for Strict {
    type Value = serde_json::Value;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        if self.0 > MAX_JSON_DEPTH {
            return Err(serde::de::Error::custom(format!(
                "nested deeper than {MAX_JSON_DEPTH} levels"
            )));
        }
        d.deserialize_any(self)
    }
}

impl<'de> serde::de::Visitor<'de> for Strict {
    type Value = serde_json::Value;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_i64<E>(self, v: i64) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_u64<E>(self, v: u64) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_f64<E>(self, v: f64) -> Result<Self::Value, E> {
        Ok(serde_json::Number::from_f64(v)
            .map_or(serde_json::Value::Null, serde_json::Value::Number))
    }
    fn visit_str<E>(self, v: &str) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_string<E>(self, v: String) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_unit<E>(self) -> Result<Self::Value, E> {
        Ok(serde_json::Value::Null)
    }
    fn visit_none<E>(self) -> Result<Self::Value, E> {
        Ok(serde_json::Value::Null)
    }
    fn visit_some<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        serde::de::DeserializeSeed::deserialize(self, d)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut out = Vec::new();
        while let Some(v) = seq.next_element_seed(Strict(self.0 + 1))? {
            out.push(v);
        }
        Ok(serde_json::Value::Array(out))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut out = serde_json::Map::new();
        while let Some(k) = map.next_key::<String>()? {
            if out.contains_key(&k) {
                return Err(serde::de::Error::custom(format!("duplicate key `{k}`")));
            }
            let v = map.next_value_seed(Strict(self.0 + 1))?;
            out.insert(k, v);
        }
        Ok(serde_json::Value::Object(out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_byte_order_mark_is_not_part_of_the_input() {
        // Windows editors start UTF-8 files with EF BB BF; every reader drops it.
        let dir = std::env::temp_dir().join(format!("gesturec-bom-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("bom.json");
        std::fs::write(&p, b"\xEF\xBB\xBF{\"a\": 1}\n").unwrap();
        let text = read_text(&p, &Limits::default()).unwrap();
        assert_eq!(text, "{\"a\": 1}\n");
        let (head, mut rest) = open_sniffed(&p).unwrap();
        assert_eq!(head.first(), Some(&b'{'));
        let mut all = String::new();
        rest.read_to_string(&mut all).unwrap();
        assert_eq!(all, text);
        // Only a leading mark is dropped, and library callers get the same rule.
        assert!(json_value(b"\xEF\xBB\xBF{\"a\": 1}").is_ok());
        assert!(json_typed::<serde_json::Value>("\u{FEFF}[1, 2]").is_ok());
        assert!(json_value(b"{\"a\": 1}\xEF\xBB\xBF").is_err());
        std::fs::write(&p, b"\xEF\xBB").unwrap();
        assert_eq!(read_bytes(&p, &Limits::default()).unwrap(), b"\xEF\xBB");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn duplicate_keys_are_rejected_with_a_position() {
        let e = json_value(b"{\"a\":1,\n \"a\":2}").unwrap_err();
        assert!(e.to_string().contains("duplicate key `a`"), "{e}");
        assert_eq!(e.line(), 2);
        assert!(json_value(b"{\"a\":{\"b\":1},\"c\":{\"b\":2}}").is_ok());
    }

    #[test]
    fn deep_nesting_is_bounded_without_overflowing() {
        let deep = "[".repeat(100_000) + &"]".repeat(100_000);
        let e = json_value(deep.as_bytes()).unwrap_err();
        assert!(e.to_string().contains("nested deeper"), "{e}");
        // Deeper than serde_json's own limit of 128, within ours: read.
        let ok = "[".repeat(400) + &"]".repeat(400);
        assert!(json_typed::<serde_json::Value>(&ok).is_ok());
    }

    #[test]
    fn invalid_utf8_names_line_and_column() {
        let e = utf8(b"ab\ncd\xffe".to_vec(), "x.gest").unwrap_err();
        assert_eq!(e.exit_code(), 1);
        assert!(e.to_string().contains("line 2, column 3"), "{e}");
    }

    #[test]
    fn read_capped_refuses_past_the_cap() {
        let l = Limits { max_input_bytes: 4 };
        assert!(read_capped(&b"1234"[..], "x", &l).is_ok());
        let e = read_capped(std::io::repeat(0), "zero", &l).unwrap_err();
        assert_eq!(e.exit_code(), 1);
    }

    #[test]
    fn atomic_write_replaces_only_at_the_end() {
        let dir = std::env::temp_dir().join(format!("gesturec-io-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("out.txt");
        std::fs::write(&p, "old").unwrap();
        {
            let mut f = AtomicFile::create(&p).unwrap();
            f.write_all(b"new").unwrap();
            // dropped without commit: the old content stays
        }
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old");
        write_atomic(&p, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        assert!(refuse_same_file(Some(&p), &[&p]).is_err());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
