//! Bounded reading and safe writing of the command line's files.
//!
//! Takes: paths (`-` is standard input), size and line-length caps.
//! Gives: whole-file reads that stop at a size cap, a line reader that stops
//! at a line-length cap (so an endless line never allocates without bound),
//! the test whether two paths name the same file (device and inode, not
//! names), and an [`Output`] that writes through a temporary file renamed
//! over the destination only when the run succeeds (standard output is
//! flushed after every batch of events instead).
//! Must never: open an output before the caller has compared it with the
//! inputs, leave a half-written output behind, or read past a cap.

use crate::diag::{Code, Diagnostic};
use std::fs::File;
use std::io::{self, BufRead, BufWriter, Read, Write};
use std::path::Path;

/// Default cap on a configuration file (bytes).
pub const DEFAULT_MAX_FILE_BYTES: u64 = 4 * 1024 * 1024;
/// Default cap on one line of a force stream (bytes).
pub const DEFAULT_MAX_LINE_BYTES: usize = 1024 * 1024;

fn label(p: &Path) -> String {
    if p == Path::new("/dev/stdin") {
        return "standard input".into();
    }
    p.display().to_string()
}

/// Reads a whole file of at most `cap` bytes; `flag` names the option that raises the cap.
pub fn read_capped(path: &Path, cap: u64, flag: &str) -> Result<Vec<u8>, Diagnostic> {
    let name = label(path);
    let f = File::open(path)
        .map_err(|e| Diagnostic::new(Code::Read, format!("cannot read: {e}")).in_file(&name))?;
    let mut buf = Vec::new();
    f.take(cap.saturating_add(1))
        .read_to_end(&mut buf)
        .map_err(|e| Diagnostic::new(Code::Read, format!("cannot read: {e}")).in_file(&name))?;
    if buf.len() as u64 > cap {
        return Err(Diagnostic::new(
            Code::TooLarge,
            format!("the file is larger than the cap of {cap} bytes (raise it with {flag})"),
        )
        .in_file(&name));
    }
    // A leading UTF-8 byte order mark (Windows editors) is no part of the input.
    if buf.starts_with(gesturec_fsio::BOM) {
        buf.drain(..gesturec_fsio::BOM.len());
    }
    Ok(buf)
}

/// What [`read_line`] found.
#[derive(Debug, PartialEq, Eq)]
pub enum Line {
    /// A line is in the buffer (without its `\n`).
    Line,
    /// The line is longer than the cap; reading stopped in its middle.
    TooLong,
    /// End of input.
    Eof,
}

/// Reads one line into `buf` (cleared first), at most `cap` bytes.
pub fn read_line(r: &mut impl BufRead, buf: &mut Vec<u8>, cap: usize) -> io::Result<Line> {
    buf.clear();
    let mut any = false;
    loop {
        let chunk = match r.fill_buf() {
            Ok(c) => c,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if chunk.is_empty() {
            return Ok(if any { Line::Line } else { Line::Eof });
        }
        any = true;
        let (take, done) = match chunk.iter().position(|&b| b == b'\n') {
            Some(i) => (i, true),
            None => (chunk.len(), false),
        };
        if buf.len() + take > cap {
            return Ok(Line::TooLong);
        }
        buf.extend_from_slice(&chunk[..take]);
        r.consume(if done { take + 1 } else { take });
        if done {
            return Ok(Line::Line);
        }
    }
}

/// True when both paths exist and are the same file (device and inode; a link or
/// another spelling of the path counts as the same file): `gesturec_fsio::same_file`.
pub fn same_file(a: &Path, b: &Path) -> bool {
    gesturec_fsio::same_file(a, b)
}

/// Refuses an output that is the same file as one of the inputs.
pub fn check_distinct(output: &Path, inputs: &[&Path]) -> Result<(), Diagnostic> {
    for i in inputs {
        if same_file(output, i) {
            return Err(Diagnostic::new(
                Code::SameFile,
                format!(
                    "the output is the same file as the input {}; refusing to overwrite it",
                    label(i)
                ),
            )
            .in_file(&label(output)));
        }
    }
    Ok(())
}

enum Sink {
    Stdout(BufWriter<io::Stdout>),
    /// A file: replaced atomically at commit, or an existing device or pipe written
    /// directly (`gesturec_fsio::AtomicFile`).
    File(gesturec_fsio::AtomicFile),
}

/// Where the results go: standard output or a file written atomically.
pub struct Output {
    sink: Sink,
    name: String,
}

impl Output {
    /// Opens standard output (`None`) or a temporary file for `path`.
    pub fn open(path: Option<&Path>) -> Result<Output, Diagnostic> {
        let Some(dest) = path else {
            return Ok(Output {
                sink: Sink::Stdout(BufWriter::new(io::stdout())),
                name: "standard output".into(),
            });
        };
        let name = label(dest);
        let f = gesturec_fsio::AtomicFile::create(dest).map_err(|e| {
            let problem = gesturec_fsio::create_problem(dest, &e);
            Diagnostic::new(Code::Write, format!("cannot write: {problem}")).in_file(&name)
        })?;
        Ok(Output {
            sink: Sink::File(f),
            name,
        })
    }

    fn writer(&mut self) -> &mut dyn Write {
        match &mut self.sink {
            Sink::Stdout(w) => w,
            Sink::File(f) => f,
        }
    }

    fn err(&self, e: io::Error) -> Diagnostic {
        Diagnostic::new(Code::Write, format!("cannot write: {e}")).in_file(&self.name)
    }

    /// Writes `text` as is.
    pub fn write(&mut self, text: &str) -> Result<(), Diagnostic> {
        self.writer()
            .write_all(text.as_bytes())
            .map_err(|e| self.err(e))
    }

    /// Pushes what was written so far to standard output (files are only
    /// complete when committed, so for them this is a no-op).
    pub fn flush_stdout(&mut self) -> Result<(), Diagnostic> {
        if let Sink::Stdout(w) = &mut self.sink {
            w.flush().map_err(|e| {
                Diagnostic::new(Code::Write, format!("cannot write: {e}"))
                    .in_file("standard output")
            })?;
        }
        Ok(())
    }

    /// Finishes a successful run: flushes, and renames the temporary file
    /// over the destination. Dropped without commit, a file output leaves nothing
    /// behind (standard output keeps what was flushed).
    pub fn commit(self) -> Result<(), Diagnostic> {
        let name = self.name;
        match self.sink {
            Sink::Stdout(mut w) => w.flush(),
            Sink::File(f) => f.commit(),
        }
        .map_err(|e| Diagnostic::new(Code::Write, format!("cannot write: {e}")).in_file(&name))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn dir() -> PathBuf {
        let d = std::env::temp_dir().join(format!("gesturec-tactile-files-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn lines_are_capped() {
        let mut r = io::BufReader::with_capacity(4, &b"ab\ncdefgh\n\nxyz"[..]);
        let mut buf = Vec::new();
        assert_eq!(read_line(&mut r, &mut buf, 5).unwrap(), Line::Line);
        assert_eq!(buf, b"ab");
        assert_eq!(read_line(&mut r, &mut buf, 5).unwrap(), Line::TooLong);
        let mut r = io::BufReader::with_capacity(4, &b"ab\n\nxyz"[..]);
        read_line(&mut r, &mut buf, 5).unwrap();
        assert_eq!(read_line(&mut r, &mut buf, 5).unwrap(), Line::Line);
        assert!(buf.is_empty());
        assert_eq!(read_line(&mut r, &mut buf, 5).unwrap(), Line::Line);
        assert_eq!(buf, b"xyz");
        assert_eq!(read_line(&mut r, &mut buf, 5).unwrap(), Line::Eof);
        // an endless line stops at the cap
        let mut r = io::BufReader::new(io::repeat(0));
        assert_eq!(read_line(&mut r, &mut buf, 1000).unwrap(), Line::TooLong);
        assert!(buf.len() <= 1000);
    }

    #[test]
    fn files_are_capped_and_compared_by_identity() {
        let d = dir();
        let a = d.join("a.txt");
        std::fs::write(&a, "12345").unwrap();
        assert_eq!(read_capped(&a, 5, "--x").unwrap(), b"12345");
        let e = read_capped(&a, 4, "--max-x").unwrap_err();
        assert_eq!(e.code, Code::TooLarge);
        assert!(
            e.to_string().contains("--max-x") && e.to_string().contains("a.txt"),
            "{e}"
        );
        let other = d.join(".").join("a.txt");
        assert!(same_file(&a, &other));
        assert!(!same_file(&a, &d.join("missing")));
        assert_eq!(
            check_distinct(&other, &[&a]).unwrap_err().code,
            Code::SameFile
        );
    }

    #[test]
    fn output_appears_only_when_committed() {
        let d = dir();
        let dest = d.join("out.jsonl");
        std::fs::write(&dest, "old\n").unwrap();
        let mut o = Output::open(Some(&dest)).unwrap();
        o.write("new\n").unwrap();
        drop(o);
        assert_eq!(
            std::fs::read_to_string(&dest).unwrap(),
            "old\n",
            "a failed run keeps the old file"
        );
        let mut o = Output::open(Some(&dest)).unwrap();
        o.write("new\n").unwrap();
        o.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&dest).unwrap(), "new\n");
        let left: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(left.is_empty());
    }
}
