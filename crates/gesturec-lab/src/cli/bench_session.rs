//! `gesturec bench-session`: throughput, per-stage time and memory of the landmark
//! pipeline (JSONL bytes to tokens) on a long synthesized session, and the Python peer's
//! figure measured in the same run.
//!
//! Takes: the session length in hours (synthesized once to a file, or an existing
//! session with `--session`), the model and dwell options, `--threads` and `--peer`.
//! Gives, on stdout: the whole pipeline's frames/s and MB/s on 1 thread and on
//! `--threads` threads (wall time and CPU time of the process), the time per frame of each
//! stage on one thread (read + parse, features, MLP, tracking + dwell; measured per batch
//! of 256 frames in one pass), the resident memory sampled along the input (flat memory
//! shows as equal samples), the share of the machine's CPU time a hypervisor took for other
//! guests during the runs (`/proc/stat` steal; a virtual machine's slow periods show there),
//! and with `--peer` the figure of `tools/peer_tokens.py` on the same file and the ratio.
//! Must never: load the session into memory (every pass streams from the file).

use crate::eval::{eval_scene, random_script};
use crate::synth::{synth_session, SessionConfig};
use clap::Args;
use gesturec::diagnostics::Error;
use gesturec::hands::classify::OnnxClassifier;
use gesturec::hands::dwell::{DwellFilter, Emitted, HandInput};
use gesturec::hands::normalise::{features_into, FEATURE_LEN};
use gesturec::hands::pose::{ClassifyError, PoseClassifier, PoseLabel};
use gesturec::hands::session::SessionReader;
use gesturec::hands::track::Tracker;
use gesturec::options::Failure;
use gesturec::options::{DwellArgs, ModelArgs};
use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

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
    /// Threads of the multi-thread run (default: the available cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Whole-pipeline runs per thread count (the best and the median are printed).
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Also run the Python peer (`python3 tools/peer_tokens.py`; needs numpy and onnxruntime,
    /// tools/peer_requirements.txt) on the same file.
    #[arg(long)]
    pub peer: bool,
    /// Frames the peer reads (from the start of the file; 0: all). The peer is about 100×
    /// slower, so by default it reads the first 30,000 frames.
    #[arg(long, default_value_t = 30_000)]
    pub peer_frames: u64,
    /// The peer script.
    #[arg(long, default_value = "tools/peer_tokens.py")]
    pub peer_script: PathBuf,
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

/// CPU time (user + system) of this process so far (Linux; zero elsewhere).
fn cpu_time() -> Duration {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name (which is in parentheses): utime is the 14th field.
    let rest = s.rsplit_once(')').map(|x| x.1).unwrap_or("");
    let f: Vec<u64> = rest
        .split_whitespace()
        .map(|x| x.parse().unwrap_or(0))
        .collect();
    let ticks = f.get(11).copied().unwrap_or(0) + f.get(12).copied().unwrap_or(0);
    Duration::from_secs_f64(ticks as f64 / 100.0)
}

/// CPU time of the calling thread (Linux and other Unix; wall time elsewhere).
#[derive(Clone, Copy)]
struct Clock(Duration);

impl Clock {
    fn now() -> Clock {
        #[cfg(unix)]
        {
            let mut ts = libc::timespec {
                tv_sec: 0,
                tv_nsec: 0,
            };
            // SAFETY: clock_gettime writes one timespec into `ts`.
            if unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) } == 0 {
                return Clock(Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32));
            }
        }
        static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
        Clock(START.get_or_init(Instant::now).elapsed())
    }
}

impl std::ops::Sub for Clock {
    type Output = Duration;
    fn sub(self, o: Clock) -> Duration {
        self.0.saturating_sub(o.0)
    }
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

fn load(model: Option<&Path>) -> Result<OnnxClassifier, Failure> {
    match model {
        Some(p) => OnnxClassifier::load(p),
        None => OnnxClassifier::embedded(),
    }
    .map_err(|e| Failure::usage(format!("{} ({})", e, e.code())))
}

fn open(path: &Path) -> Result<std::io::BufReader<std::fs::File>, Failure> {
    let f = std::fs::File::open(path).map_err(|e| Failure::io(path, e))?;
    Ok(std::io::BufReader::with_capacity(1 << 16, f))
}

fn synthesize(path: &Path, a: &BenchSessionArgs) -> Result<(), Failure> {
    let scene = eval_scene();
    // About 2 s of landmarks per token: enough tokens for the requested length.
    let want = (a.hours * 3600.0 / 2.0).ceil() as usize;
    let mut tokens = Vec::with_capacity(want);
    let mut i = 0;
    while tokens.len() < want {
        let s = random_script(a.seed, i);
        i += 1;
        tokens
            .extend(gesturec::language::lexer::lex(&s).map_err(|d| Failure::usage(d.to_string()))?);
    }
    let f = std::fs::File::create(path).map_err(|e| Failure::io(path, e))?;
    // The bar counts frames against the requested length (30 fps).
    let bar = crate::progress::bar((a.hours * 3600.0 * 30.0) as u64, "frames");
    let mut w = crate::progress::LineProgress {
        inner: std::io::BufWriter::with_capacity(1 << 20, f),
        bar,
    };
    let t0 = Instant::now();
    let rep = synth_session(&tokens, Some(&scene), &SessionConfig::new(a.seed), &mut w);
    w.bar.finish_and_clear();
    let rep = rep.map_err(|e| Failure::usage(e.to_string()))?;
    std::io::Write::flush(&mut w).map_err(|e| Failure::io(path, e))?;
    println!(
        "synthesized {} ({:.2} h, {} frames written, {} tokens) in {:.1} s",
        path.display(),
        rep.duration / 3600.0,
        rep.written,
        tokens.len(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Per-stage CPU times of one single-thread pass (batches of 256 frames).
#[derive(Default)]
struct Stages {
    read: Duration,
    features: Duration,
    mlp: Duration,
    dwell: Duration,
    frames: u64,
    hands: u64,
    tokens: usize,
}

fn stages(
    path: &Path,
    clf: &mut dyn PoseClassifier,
    a: &BenchSessionArgs,
) -> Result<Stages, Failure> {
    let opts = a.dwell.options(&a.model)?;
    let name = path.display().to_string();
    let mut reader = SessionReader::open(open(path)?, &name, &opts.session)
        .map_err(|e| Failure::usage(format!("the session was rejected: {e:?}")))?;
    let kind = reader.kind();
    let up = kind.up();
    let mut tracker = Tracker::new(opts.track.clone());
    let mut dwell = DwellFilter::new(opts.dwell.clone(), kind);
    let mut emitted: Vec<Emitted> = Vec::new();
    let mut st = Stages::default();
    let mut frames = Vec::with_capacity(256);
    let mut feats: Vec<f32> = Vec::with_capacity(256 * 2 * FEATURE_LEN);
    let mut rows: Vec<Option<usize>> = Vec::new();
    let mut ended = Vec::new();
    let mut none_row = [0.0f32; PoseLabel::COUNT];
    none_row[PoseLabel::None.index()] = 1.0;
    loop {
        let t0 = Clock::now();
        frames.clear();
        while frames.len() < 256 {
            match reader.next_frame() {
                Some(f) => frames.push(f),
                None => break,
            }
        }
        let t1 = Clock::now();
        if frames.is_empty() {
            st.read += t1 - t0;
            break;
        }
        feats.clear();
        rows.clear();
        let mut n = 0;
        for f in &frames {
            for h in &f.hands {
                let at = feats.len();
                feats.resize(at + FEATURE_LEN, 0.0);
                if features_into(&h.landmarks, up, &mut feats[at..]) {
                    rows.push(Some(n));
                    n += 1;
                } else {
                    feats.truncate(at);
                    rows.push(None);
                }
            }
        }
        let t2 = Clock::now();
        let probs = if n > 0 {
            clf.classify_batch(&feats, n)
                .map_err(|e| Failure::usage(e.to_string()))?
        } else {
            Vec::new()
        };
        let t3 = Clock::now();
        let mut r = 0;
        // Reused as the pipeline reuses them (no allocation per frame in this stage).
        let mut tracks = Vec::new();
        let mut inputs = Vec::new();
        for f in &frames {
            ended.clear();
            tracker.assign_into(f.t, f.kind, &f.hands, &mut ended, &mut tracks);
            inputs.clear();
            for (h, a) in f.hands.iter().zip(&tracks) {
                let p: &[f32] = match rows[r] {
                    Some(i) => &probs[i * PoseLabel::COUNT..(i + 1) * PoseLabel::COUNT],
                    None => &none_row,
                };
                r += 1;
                inputs.push(HandInput {
                    uid: a.uid,
                    landmarks: &h.landmarks,
                    probs: p,
                });
            }
            dwell.push_frame(f.index, f.t, &ended, &inputs, &mut emitted);
            st.hands += f.hands.len() as u64;
        }
        let t4 = Clock::now();
        st.frames += frames.len() as u64;
        st.read += t1 - t0;
        st.features += t2 - t1;
        st.mlp += t3 - t2;
        st.dwell += t4 - t3;
    }
    let _ = dwell.finish(&mut emitted);
    let _ = reader.finish();
    st.tokens = emitted.len();
    Ok(st)
}

struct Whole {
    secs: f64,
    cpu: f64,
    frames: u64,
    hands: u64,
    tokens: usize,
    samples: Vec<(u64, u64)>,
    /// Ticks the hypervisor took from this machine's CPUs during the run, and all ticks.
    stolen: Option<(u64, u64)>,
}

fn whole(
    path: &Path,
    size: u64,
    base: &OnnxClassifier,
    threads: usize,
    a: &BenchSessionArgs,
) -> Result<Whole, Failure> {
    let opts = a.dwell.options(&a.model)?;
    let mut clf = base
        .try_clone()
        .map_err(|e| Failure::usage(e.to_string()))?;
    let make = || -> Result<Box<dyn PoseClassifier + Send>, ClassifyError> {
        Ok(Box::new(base.try_clone()?))
    };
    let f = std::fs::File::open(path).map_err(|e| Failure::io(path, e))?;
    let probe = Probe {
        inner: f,
        bytes: 0,
        next: 0,
        every: (size / 10).max(1),
        samples: Vec::new(),
    };
    let mut reader = std::io::BufReader::with_capacity(1 << 16, probe);
    let _ = reader.fill_buf();
    let (t0, c0, s0) = (Instant::now(), cpu_time(), cpu_ticks());
    let out = gesturec::hands::parallel::tokens_threaded(
        &mut reader,
        &path.display().to_string(),
        &mut clf,
        &make,
        threads,
        &opts,
    );
    let (secs, cpu) = (t0.elapsed().as_secs_f64(), (cpu_time() - c0).as_secs_f64());
    let stolen = s0
        .zip(cpu_ticks())
        .map(|((s0, t0), (s1, t1))| (s1.saturating_sub(s0), t1.saturating_sub(t0)));
    let samples = std::mem::take(&mut reader.get_mut().samples);
    let out = match out {
        Ok(o) => o,
        Err(Error::Io(d)) => return Err(Failure::Io(d)),
        Err(Error::Rejected(d)) => {
            return Err(Failure::usage(format!("the session was rejected: {d}")))
        }
    };
    Ok(Whole {
        secs,
        cpu,
        frames: out.report.frames_read,
        hands: out.report.hands_read,
        tokens: out.tokens.len(),
        samples,
        stolen,
    })
}

fn peer(a: &BenchSessionArgs, path: &Path) -> Result<f64, String> {
    let model = match &a.model.model {
        Some(m) => m.clone(),
        None => {
            let p = std::env::temp_dir().join(format!("gesturec-peer-{}.onnx", std::process::id()));
            std::fs::write(&p, gesturec::hands::classify::EMBEDDED_MODEL)
                .map_err(|e| e.to_string())?;
            p
        }
    };
    let out = std::process::Command::new("python3")
        .arg(&a.peer_script)
        .arg(path)
        .arg("--model")
        .arg(&model)
        .arg("--max-frames")
        .arg(a.peer_frames.to_string())
        .output()
        .map_err(|e| format!("cannot run python3: {e}"))?;
    if a.model.model.is_none() {
        let _ = std::fs::remove_file(&model);
    }
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).trim().to_string());
    }
    let v: serde_json::Value =
        serde_json::from_slice(&out.stdout).map_err(|e| format!("peer output: {e}"))?;
    println!(
        "python peer ({}; numpy {}, onnxruntime {}, per frame): {:.0} frames/s ({} frames, {:.1} s)",
        a.peer_script.display(),
        v["numpy"].as_str().unwrap_or("?"),
        v["onnxruntime"].as_str().unwrap_or("?"),
        v["frames_per_s"].as_f64().unwrap_or(0.0),
        v["frames"],
        v["seconds"].as_f64().unwrap_or(0.0)
    );
    v["frames_per_s"]
        .as_f64()
        .ok_or_else(|| "peer output without frames_per_s".into())
}

/// The machine's steal ticks (CPU time a hypervisor gave to other guests while this one
/// wanted it) and all ticks so far, summed over the CPUs (`/proc/stat`; None elsewhere).
fn cpu_ticks() -> Option<(u64, u64)> {
    steal_and_total(&std::fs::read_to_string("/proc/stat").ok()?)
}

/// The steal and total ticks of `/proc/stat`'s text (its aggregate `cpu` line).
fn steal_and_total(stat: &str) -> Option<(u64, u64)> {
    let line = stat.lines().find(|l| l.starts_with("cpu "))?;
    let f: Vec<u64> = line
        .split_whitespace()
        .skip(1)
        .map(|x| x.parse().unwrap_or(0))
        .collect();
    // user nice system idle iowait irq softirq steal (guest time is inside user).
    let steal = *f.get(7)?;
    Some((steal, f.iter().take(8).sum()))
}

/// "stolen by the hypervisor: …" for the runs' steal ticks, or "" where not known.
fn stolen_text(best: &Whole, runs: &[Whole]) -> String {
    let share = |(s, t): (u64, u64)| 100.0 * s as f64 / t.max(1) as f64;
    let all = runs
        .iter()
        .filter_map(|r| r.stolen)
        .fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    match best.stolen {
        Some(b) if all.1 > 0 => format!(
            "; CPU stolen by the hypervisor: {:.0} % in the best run, {:.0} % in all runs",
            share(b),
            share(all)
        ),
        _ => String::new(),
    }
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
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
        synthesize(&path, &a)?;
    }
    let result = bench(&a, &path);
    if temp {
        let _ = std::fs::remove_file(&path);
    }
    result
}

fn bench(a: &BenchSessionArgs, path: &Path) -> Result<(), Failure> {
    let size = std::fs::metadata(path)
        .map_err(|e| Failure::io(path, e))?
        .len();
    let base = load(a.model.model.as_deref())?;
    let threads = a
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    println!(
        "model: {} ({}); cores available: {}; load average at start: {}",
        base.source(),
        base.backend(),
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        load_average()
    );
    // Warm the page cache (the figures are for a cached file).
    let mut sink = open(path)?;
    let mut buf = vec![0u8; 1 << 20];
    while sink.read(&mut buf).map_err(|e| Failure::io(path, e))? > 0 {}
    let mut best = Vec::new();
    for &n in &[1, threads] {
        if n == 1 && threads == 1 && !best.is_empty() {
            break;
        }
        let mut runs = Vec::new();
        for _ in 0..a.repeat.max(1) {
            runs.push(whole(path, size, &base, n, a)?);
        }
        runs.sort_by(|x, y| x.secs.total_cmp(&y.secs));
        let (b, m) = (&runs[0], &runs[runs.len() / 2]);
        if n == 1 {
            println!(
                "session: {:.1} MB, {} frames, {} hands, {} tokens",
                size as f64 / 1e6,
                b.frames,
                b.hands,
                b.tokens
            );
        }
        println!(
            "whole pipeline (JSONL bytes -> tokens), {n} thread{}, batch {}: best {:.0} frames/s ({:.1} MB/s, {:.2} s wall, {:.2} s CPU = {:.0} frames per CPU-second), median {:.0} frames/s; load average {}{}",
            if n == 1 { "" } else { "s" },
            a.model.batch,
            b.frames as f64 / b.secs,
            size as f64 / 1e6 / b.secs,
            b.secs,
            b.cpu,
            b.frames as f64 / b.cpu.max(1e-9),
            m.frames as f64 / m.secs,
            load_average(),
            stolen_text(b, &runs)
        );
        println!(
            "  resident memory along the input (MB read: RSS MiB): {}",
            b.samples
                .iter()
                .map(|(x, r)| format!("{:.0}: {:.1}", *x as f64 / 1e6, *r as f64 / 1024.0))
                .collect::<Vec<_>>()
                .join(", ")
        );
        best.push((n, b.frames as f64 / b.secs, b.tokens));
    }
    if best.len() == 2 && best[0].2 != best[1].2 {
        return Err(Failure::usage(format!(
            "token counts differ between 1 and {threads} threads: {} vs {}",
            best[0].2, best[1].2
        )));
    }
    let mut clf = base
        .try_clone()
        .map_err(|e| Failure::usage(e.to_string()))?;
    let st = stages(path, &mut clf, a)?;
    let per = |d: Duration| d.as_secs_f64() * 1e9 / st.frames.max(1) as f64;
    let total = st.read + st.features + st.mlp + st.dwell;
    println!(
        "stages, 1 thread, batches of 256 frames, thread CPU time ({} frames, {} hands, {} tokens): ns per frame: read+parse {:.0}, features {:.0}, MLP {:.0} ({:.0} ns per hand), tracking+dwell {:.0}; total {:.0} ns = {:.0} frames/s",
        st.frames,
        st.hands,
        st.tokens,
        per(st.read),
        per(st.features),
        per(st.mlp),
        st.mlp.as_secs_f64() * 1e9 / st.hands.max(1) as f64,
        per(st.dwell),
        per(total),
        st.frames as f64 / total.as_secs_f64()
    );
    if a.peer {
        match peer(a, path) {
            Ok(p) => {
                for (n, fps, _) in &best {
                    println!(
                        "gesturec / python peer, {n} thread{}: {:.1}x",
                        if *n == 1 { "" } else { "s" },
                        fps / p.max(1e-9)
                    );
                }
            }
            Err(e) => println!("python peer not measured: {e}"),
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::steal_and_total;

    #[test]
    fn steal_is_the_eighth_figure_of_the_cpu_line() {
        let stat = "cpu  100 5 30 800 7 1 2 55 9 0\ncpu0 50 2 15 400 3 0 1 30 0 0\nintr 1 2\n";
        // user nice system idle iowait irq softirq steal; guest (already in user) not added.
        assert_eq!(steal_and_total(stat), Some((55, 1000)));
        assert_eq!(
            steal_and_total("cpu  1 2 3\n"),
            None,
            "a kernel without steal"
        );
        assert_eq!(steal_and_total("intr 1\n"), None);
    }
}
