//! `gesturec bench-session`: throughput and memory of the landmark pipeline
//! (JSONL bytes to tokens) on a long synthesized session, single thread.
//!
//! Takes: the session length in hours (synthesized once to a file, or an
//! existing session with `--session`), the model and dwell options.
//! Gives: frames/s, MB/s, the token count and the resident memory sampled
//! along the way (flat memory shows as equal samples), on stdout.
//! Must never: load the session into memory (it streams from the file).

use crate::eval::{eval_scene, random_script};
use crate::synth::{synth_session, SessionConfig};
use clap::Args;
use gesturec::diagnostics::Error;
use gesturec::options::Failure;
use gesturec::options::{load_classifier, DwellArgs, ModelArgs};
use std::io::{BufRead, Read};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct BenchSessionArgs {
    /// Length of the synthesized session, hours (at 30 fps).
    #[arg(long, default_value_t = 1.0)]
    pub hours: f64,
    /// Seed of the synthesized session.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Use (or, if missing, write) this session file; default: a file in the temp directory, removed afterwards.
    #[arg(long)]
    pub session: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub dwell: DwellArgs,
}

/// Resident set size of this process, KiB (Linux; 0 elsewhere).
fn rss_kib() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find(|l| l.starts_with("VmRSS:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}

/// A reader that counts bytes and samples the RSS every `every` bytes.
struct Probe<R> {
    inner: R,
    bytes: u64,
    next: u64,
    every: u64,
    samples: Vec<(u64, u64)>,
}

impl<R: Read> Read for Probe<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.bytes += n as u64;
        if self.bytes >= self.next {
            self.samples.push((self.bytes, rss_kib()));
            self.next += self.every;
        }
        Ok(n)
    }
}

pub fn run(a: BenchSessionArgs) -> Result<(), Failure> {
    if !(a.hours.is_finite() && a.hours > 0.0) {
        return Err(Failure::usage("--hours must be positive"));
    }
    let (path, temp) = match &a.session {
        Some(p) => (p.clone(), false),
        None => (
            std::env::temp_dir().join(format!(
                "gesturec-bench-{}-{}.jsonl",
                a.seed,
                std::process::id()
            )),
            true,
        ),
    };
    if !path.exists() {
        let scene = eval_scene();
        // About 2 s of landmarks per token: enough tokens for the requested length.
        let want = (a.hours * 3600.0 / 2.0).ceil() as usize;
        let mut tokens = Vec::with_capacity(want);
        let mut i = 0;
        while tokens.len() < want {
            let s = random_script(a.seed, i);
            i += 1;
            tokens.extend(
                gesturec::language::lexer::lex(&s).map_err(|d| Failure::usage(d.to_string()))?,
            );
        }
        let f = std::fs::File::create(&path).map_err(|e| Failure::io(&path, e))?;
        let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
        let t0 = std::time::Instant::now();
        let rep = synth_session(&tokens, Some(&scene), &SessionConfig::new(a.seed), &mut w)
            .map_err(|e| Failure::usage(e.to_string()))?;
        std::io::Write::flush(&mut w).map_err(|e| Failure::io(&path, e))?;
        println!(
            "synthesized {} ({:.2} h, {} frames written, {} tokens) in {:.1} s",
            path.display(),
            rep.duration / 3600.0,
            rep.written,
            tokens.len(),
            t0.elapsed().as_secs_f64()
        );
    }
    let size = std::fs::metadata(&path)
        .map_err(|e| Failure::io(&path, e))?
        .len();
    let mut clf = load_classifier(a.model.model.as_deref())?;
    let opts = a.dwell.options(&a.model)?;
    let f = std::fs::File::open(&path).map_err(|e| Failure::io(&path, e))?;
    let probe = Probe {
        inner: f,
        bytes: 0,
        next: 0,
        every: (size / 10).max(1),
        samples: Vec::new(),
    };
    let mut reader = std::io::BufReader::with_capacity(1 << 16, probe);
    let _ = reader.fill_buf();
    let t0 = std::time::Instant::now();
    let out = gesturec::hands::pipeline::tokens_from_reader(
        &mut reader,
        &path.display().to_string(),
        clf.as_mut(),
        &opts,
    );
    let secs = t0.elapsed().as_secs_f64();
    let samples = std::mem::take(&mut reader.get_mut().samples);
    if temp {
        let _ = std::fs::remove_file(&path);
    }
    let out = match out {
        Ok(o) => o,
        Err(Error::Io(d)) => return Err(Failure::Io(d)),
        Err(Error::Rejected(d)) => {
            return Err(Failure::usage(format!("the session was rejected: {d}")))
        }
    };
    let frames = out.report.frames_read;
    println!(
        "session: {:.1} MB, {} frames, {} hands, {} tokens",
        size as f64 / 1e6,
        frames,
        out.report.hands_read,
        out.tokens.len()
    );
    println!(
        "throughput (JSONL bytes -> tokens, single thread, batch {}): {:.0} frames/s, {:.1} MB/s, {:.2} s",
        opts.batch,
        frames as f64 / secs,
        size as f64 / 1e6 / secs,
        secs
    );
    println!(
        "resident memory along the input (MB read: RSS MiB): {}",
        samples
            .iter()
            .map(|(b, r)| format!("{:.0}: {:.1}", *b as f64 / 1e6, *r as f64 / 1024.0))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}
