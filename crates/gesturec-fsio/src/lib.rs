//! Output files for every gesturec command (the compiler, tactile, circle, the lab).
//!
//! Takes: a destination path, and the input paths of a run.
//! Gives: [`AtomicFile`], a writer whose bytes reach the destination only at
//! [`AtomicFile::commit`] (through a temporary file beside it, renamed over it), and
//! [`same_file`], which compares two paths as files (device and inode), so an output
//! that is an input under another name is caught. Special files are written straight
//! to: an existing device (`/dev/null`, `/dev/stdout`), pipe or socket is opened for
//! writing, never replaced. A symbolic link is followed: its target is replaced and the
//! link stays. A replaced file keeps its permissions.
//! Must never: replace a device, pipe or link with a regular file, touch the destination
//! before `commit`, or leave its temporary file behind when dropped without `commit`.
//! Errors are plain `std::io::Error`s; each caller words them with its own codes.
//! An interrupted run (Ctrl-C, `kill`) leaves no temporary file either: every open
//! temporary file is listed, and [`remove_temporaries`] (which the command line calls
//! from its signal handler) deletes them and refuses new ones.
//! Also [`strip_bom`]: the one rule for the UTF-8 byte order mark on inputs.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// The temporary files of the [`AtomicFile`]s open now (not yet committed or dropped).
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Set by [`remove_temporaries`]: the process is ending, no new temporary file.
static STOPPING: AtomicBool = AtomicBool::new(false);

fn pending() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner())
}

fn forget(tmp: &Path) {
    let mut p = pending();
    if let Some(i) = p.iter().position(|t| t == tmp) {
        p.swap_remove(i);
    }
}

/// Deletes the temporary file of every [`AtomicFile`] still open and makes every later
/// [`AtomicFile::create`] fail (`ErrorKind::Interrupted`): for a signal handler, just
/// before the process exits, so an interrupted run leaves its destinations as they were
/// and no hidden `.NAME.PID.K.tmp` file beside them. Returns how many were deleted.
pub fn remove_temporaries() -> usize {
    STOPPING.store(true, Ordering::SeqCst);
    let mut p = pending();
    let mut n = 0;
    for t in p.drain(..) {
        if std::fs::remove_file(&t).is_ok() {
            n += 1;
        }
    }
    n
}

/// The UTF-8 byte order mark some editors (Windows Notepad) write at the start of a
/// text file. It is no part of any gesturec input format: readers drop it.
pub const BOM: &[u8] = b"\xEF\xBB\xBF";

/// `bytes` without a leading [`BOM`] (a mark anywhere else is left alone).
pub fn strip_bom(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(BOM).unwrap_or(bytes)
}

/// The encoding a UTF-16 byte order mark at the start of `bytes` announces
/// (`"UTF-16LE"` or `"UTF-16BE"`), if there is one. Windows PowerShell's `>` writes
/// such files; readers say so instead of a bare "invalid UTF-8".
pub fn utf16_bom(bytes: &[u8]) -> Option<&'static str> {
    match bytes {
        [0xFF, 0xFE, ..] => Some("UTF-16LE"),
        [0xFE, 0xFF, ..] => Some("UTF-16BE"),
        _ => None,
    }
}

/// What is wrong with a UTF-16 file, for the readers' messages ("UTF-16LE text (it
/// starts with a UTF-16 byte order mark), not UTF-8"), or `None` for other bytes.
pub fn utf16_problem(bytes: &[u8]) -> Option<String> {
    utf16_bom(bytes)
        .map(|enc| format!("{enc} text (it starts with a UTF-16 byte order mark), not UTF-8"))
}

/// How to convert a UTF-16 file, for the help line of the readers' messages.
pub const UTF16_HELP: &str = "save it as UTF-8: `iconv -f UTF-16 -t UTF-8 FILE > NEW`, or in PowerShell `Get-Content FILE | Out-File -Encoding utf8 NEW`";

/// True when both paths exist and are the same file (same device and inode; a link
/// or another spelling of the path counts as the same file).
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => same_meta(&x, &y, a, b),
        _ => false,
    }
}

#[cfg(unix)]
fn same_meta(x: &std::fs::Metadata, y: &std::fs::Metadata, _: &Path, _: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    x.dev() == y.dev() && x.ino() == y.ino()
}

#[cfg(not(unix))]
fn same_meta(_: &std::fs::Metadata, _: &std::fs::Metadata, a: &Path, b: &Path) -> bool {
    matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
}

/// An output file. Bytes go to a temporary file beside the destination and are renamed
/// over it by [`AtomicFile::commit`]; dropped without commit, the temporary file is
/// removed and the destination is untouched. An existing special file (device, pipe,
/// socket) is written directly instead (it cannot be half-written in a way a rename
/// would prevent, and replacing it would destroy it).
pub struct AtomicFile {
    /// The file replaced at commit (a link's target), or `None` when written directly.
    dest: Option<PathBuf>,
    tmp: PathBuf,
    file: Option<BufWriter<File>>,
}

/// Temporary files tried per destination before giving up.
const MAX_TMP_TRIES: u32 = 100;

impl AtomicFile {
    /// Opens `dest` for writing: a temporary file in its folder, or the special file
    /// itself. A directory is refused (`ErrorKind::IsADirectory`).
    pub fn create(dest: &Path) -> io::Result<AtomicFile> {
        if STOPPING.load(Ordering::SeqCst) {
            return Err(io::Error::new(
                io::ErrorKind::Interrupted,
                "the run was interrupted",
            ));
        }
        // A link (also a chain of them) is followed: the target is what gets replaced.
        let real = match std::fs::symlink_metadata(dest) {
            Ok(m) if m.file_type().is_symlink() => {
                std::fs::canonicalize(dest).unwrap_or_else(|_| dest.to_path_buf())
            }
            _ => dest.to_path_buf(),
        };
        let existing = std::fs::metadata(&real).ok();
        if let Some(m) = &existing {
            if m.is_dir() {
                return Err(io::Error::new(
                    io::ErrorKind::IsADirectory,
                    "it is a directory, not a file",
                ));
            }
            if !m.is_file() {
                let f = std::fs::OpenOptions::new().write(true).open(&real)?;
                return Ok(AtomicFile {
                    dest: None,
                    tmp: PathBuf::new(),
                    file: Some(BufWriter::with_capacity(1 << 16, f)),
                });
            }
        }
        let dir = real
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let base = real
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "output".into());
        let mut k = 0u32;
        loop {
            let tmp = dir.join(format!(".{base}.{}.{k}.tmp", std::process::id()));
            // Listed before it exists, under the lock, so a signal between the two
            // still finds it; a handler that ran first has set STOPPING.
            let mut p = pending();
            if STOPPING.load(Ordering::SeqCst) {
                return Err(io::Error::new(
                    io::ErrorKind::Interrupted,
                    "the run was interrupted",
                ));
            }
            let opened = std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&tmp);
            if opened.is_ok() {
                p.push(tmp.clone());
            }
            drop(p);
            match opened {
                Ok(f) => {
                    if let Some(m) = &existing {
                        // The replaced file keeps its mode (an executable, a private file).
                        let _ = f.set_permissions(m.permissions());
                    }
                    return Ok(AtomicFile {
                        dest: Some(real),
                        tmp,
                        file: Some(BufWriter::with_capacity(1 << 16, f)),
                    });
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists && k < MAX_TMP_TRIES => k += 1,
                Err(e) => return Err(e),
            }
        }
    }

    /// True when the output goes straight to an existing special file (a device, a pipe)
    /// rather than through a temporary file.
    pub fn is_direct(&self) -> bool {
        self.dest.is_none()
    }

    /// Flushes, syncs and renames the temporary file over the destination (a special
    /// file is only flushed).
    pub fn commit(mut self) -> io::Result<()> {
        let Some(w) = self.file.take() else {
            return Ok(());
        };
        let f = match w.into_inner() {
            Ok(f) => f,
            Err(e) => {
                // The last bytes could not be written (a full disk): no output, and
                // no temporary file left behind.
                let err = io::Error::new(e.error().kind(), e.error().to_string());
                drop(e);
                if self.dest.take().is_some() {
                    let _ = std::fs::remove_file(&self.tmp);
                    forget(&self.tmp);
                }
                return Err(err);
            }
        };
        let Some(dest) = self.dest.take() else {
            return Ok(());
        };
        let done = f.sync_all().and_then(|()| {
            drop(f);
            std::fs::rename(&self.tmp, &dest)
        });
        if done.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        forget(&self.tmp);
        done
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match &mut self.file {
            Some(f) => f.write(buf),
            None => Err(io::Error::other("the output was already committed")),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match &mut self.file {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() && self.dest.is_some() {
            let _ = std::fs::remove_file(&self.tmp);
            forget(&self.tmp);
        }
    }
}

/// The folder of `dest` when `e` failed because that folder does not exist.
fn missing_folder<'a>(dest: &'a Path, e: &io::Error) -> Option<&'a Path> {
    dest.parent()
        .filter(|d| !d.as_os_str().is_empty())
        .filter(|d| e.kind() == io::ErrorKind::NotFound && !d.is_dir())
}

/// Why `dest` could not be opened for writing, in words for a message: a missing folder
/// is named as such ("the folder out/ does not exist"; the bare "No such file or
/// directory" reads as if the output itself had to exist), else the error as it is.
pub fn create_problem(dest: &Path, e: &io::Error) -> String {
    match missing_folder(dest, e) {
        Some(dir) => format!("the folder {} does not exist", dir.display()),
        None => e.to_string(),
    }
}

/// How to fix a missing output folder, for the help line of the callers' messages.
pub fn create_help(dest: &Path, e: &io::Error) -> Option<String> {
    missing_folder(dest, e).map(|dir| {
        format!(
            "create it first (`mkdir -p {}`) or write to an existing folder",
            dir.display()
        )
    })
}

/// Writes `bytes` to `dest` as one [`AtomicFile`].
pub fn write_file(dest: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = AtomicFile::create(dest)?;
    f.write_all(bytes)?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("gesturec-fsio-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn leftovers(d: &Path) -> Vec<String> {
        std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect()
    }

    #[test]
    fn only_a_leading_mark_is_stripped() {
        assert_eq!(strip_bom(b"\xEF\xBB\xBF{}"), b"{}");
        assert_eq!(strip_bom(b"{}\xEF\xBB\xBF"), b"{}\xEF\xBB\xBF");
        assert_eq!(strip_bom(b"\xEF\xBB"), b"\xEF\xBB");
        assert_eq!(utf16_bom(b"\xFF\xFE{\x00"), Some("UTF-16LE"));
        assert_eq!(utf16_bom(b"\xFE\xFF\x00{"), Some("UTF-16BE"));
        assert_eq!(utf16_bom(b"{}"), None);
        assert!(utf16_problem(b"\xFF\xFE").is_some_and(|m| m.starts_with("UTF-16LE text")));
    }

    #[test]
    fn the_destination_changes_only_at_commit() {
        let d = dir("commit");
        let p = d.join("out.txt");
        std::fs::write(&p, "old").unwrap();
        let mut f = AtomicFile::create(&p).unwrap();
        f.write_all(b"new").unwrap();
        f.flush().unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old");
        f.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        assert!(leftovers(&d).is_empty());
    }

    #[test]
    fn dropped_without_commit_leaves_nothing() {
        let d = dir("drop");
        let p = d.join("out.txt");
        std::fs::write(&p, "old").unwrap();
        let mut f = AtomicFile::create(&p).unwrap();
        f.write_all(b"half").unwrap();
        drop(f);
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old");
        assert!(leftovers(&d).is_empty());
    }

    #[test]
    fn a_missing_output_folder_is_named() {
        let d = dir("nofolder");
        let dest = d.join("missing").join("out.json");
        let e = AtomicFile::create(&dest)
            .err()
            .expect("no folder, no output");
        let problem = create_problem(&dest, &e);
        assert!(
            problem.contains("the folder")
                && problem.contains("missing")
                && problem.ends_with("does not exist"),
            "{problem}"
        );
        assert!(create_help(&dest, &e).is_some_and(|h| h.contains("mkdir -p")));
        // Another failure keeps its own words.
        let e = AtomicFile::create(&d).err().expect("a directory");
        assert_eq!(create_problem(&d, &e), "it is a directory, not a file");
        assert!(create_help(&d, &e).is_none());
    }

    #[test]
    fn a_directory_is_refused() {
        let d = dir("isdir");
        let e = AtomicFile::create(&d)
            .err()
            .expect("a directory must be refused");
        assert_eq!(e.kind(), io::ErrorKind::IsADirectory);
        assert!(leftovers(&d).is_empty());
    }

    #[cfg(unix)]
    #[test]
    fn a_device_is_written_not_replaced() {
        use std::os::unix::fs::FileTypeExt;
        // Each device is committed to only once the writer is known to go straight to
        // it, so a regression fails here without replacing the machine's /dev/null.
        let mut f = AtomicFile::create(Path::new("/dev/null")).unwrap();
        assert!(
            f.is_direct(),
            "/dev/null would be replaced by a regular file"
        );
        f.write_all(b"gone").unwrap();
        f.commit().unwrap();
        let m = std::fs::metadata("/dev/null").unwrap();
        assert!(m.file_type().is_char_device());
        // A device that refuses the bytes is an error, not a silent success.
        if Path::new("/dev/full").exists() {
            let mut f = AtomicFile::create(Path::new("/dev/full")).unwrap();
            assert!(
                f.is_direct(),
                "/dev/full would be replaced by a regular file"
            );
            f.write_all(b"x").unwrap();
            assert!(f.commit().is_err(), "writing to /dev/full must fail");
        }
    }

    #[cfg(unix)]
    #[test]
    fn a_link_stays_and_its_target_is_replaced_with_its_mode() {
        use std::os::unix::fs::PermissionsExt;
        let d = dir("link");
        let target = d.join("target.txt");
        std::fs::write(&target, "old").unwrap();
        std::fs::set_permissions(&target, std::fs::Permissions::from_mode(0o640)).unwrap();
        let link = d.join("link.txt");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        write_file(&link, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        let mode = std::fs::metadata(&target).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o640);
        assert!(same_file(&link, &target));
        assert!(!same_file(&link, &d.join("missing")));
    }

    #[cfg(unix)]
    #[test]
    fn a_pipe_is_written_directly() {
        let d = dir("fifo");
        let p = d.join("fifo");
        let ok = std::process::Command::new("mkfifo").arg(&p).status();
        if !ok.is_ok_and(|s| s.success()) {
            eprintln!("mkfifo is not available: skipping the pipe case");
            return;
        }
        let reader = {
            let p = p.clone();
            std::thread::spawn(move || std::fs::read_to_string(p).unwrap())
        };
        // `is_direct` is checked before anything is written: a regression fails here
        // (the blocked reader thread ends with the test process), it cannot hang.
        let mut f = AtomicFile::create(&p).unwrap();
        assert!(
            f.is_direct(),
            "the pipe would be replaced by a regular file"
        );
        f.write_all(b"through the pipe").unwrap();
        f.commit().unwrap();
        assert_eq!(reader.join().unwrap(), "through the pipe");
        use std::os::unix::fs::FileTypeExt;
        assert!(std::fs::metadata(&p).unwrap().file_type().is_fifo());
    }
}
