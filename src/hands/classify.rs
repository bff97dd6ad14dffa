//! Pose classification: feature rows → label probabilities with the ONNX MLP.
//!
//! Takes: feature rows from [`crate::hands::normalise`] (layout [`FEATURE_VERSION`]), many rows per
//! call; a model file (`--model PATH`) or the model embedded in the binary at build time
//! (`models/gesture_mlp.onnx`, so the compiler works from any directory).
//! Gives: [`OnnxClassifier`], a [`PoseClassifier`] running the model with the built-in f32
//! engine ([`crate::hands::mlp`], default whenever the graph is the dense ReLU chain the
//! training exports), else through `ort` with the pure-Rust tract backend, or native ONNX
//! Runtime loaded at run time from `ORT_DYLIB_PATH` when built with the cargo feature
//! `onnxruntime`. [`Inference`] (or `GESTUREC_INFERENCE=builtin|runtime`) picks one.
//! Must never: run Python, accept a model whose feature layout version differs from
//! [`FEATURE_VERSION`] (E0603) or whose output columns are not the [`PoseLabel`] order
//! (E0604), or panic on a bad model file.

#[cfg(feature = "classifier")]
use crate::hands::mlp::Mlp;
#[cfg(feature = "classifier")]
use crate::hands::normalise::{FEATURE_LEN, FEATURE_VERSION};
use crate::hands::pose::PoseLabel;
#[cfg(feature = "classifier")]
use crate::hands::pose::{ClassifyError, PoseClassifier};
#[cfg(feature = "classifier")]
use ort::environment::Environment;
#[cfg(feature = "classifier")]
use ort::session::builder::GraphOptimizationLevel;
#[cfg(feature = "classifier")]
use ort::session::Session;
#[cfg(feature = "classifier")]
use ort::value::TensorRef;
#[cfg(feature = "classifier")]
use std::path::Path;
#[cfg(feature = "classifier")]
use std::sync::{Arc, OnceLock};

/// The model shipped with the crate (`models/gesture_mlp.onnx`), embedded at build time.
pub const EMBEDDED_MODEL: &[u8] = include_bytes!("../../models/gesture_mlp.onnx");
/// Its metadata (`models/gesture_mlp.json`).
pub const EMBEDDED_METADATA: &str = include_str!("../../models/gesture_mlp.json");

/// The metadata a model carries in its ONNX `metadata_props`.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct ModelMeta {
    pub feature_version: Option<u32>,
    pub labels: Option<Vec<String>>,
}

/// Reads `metadata_props` (field 14 of ONNX's ModelProto) straight from the protobuf bytes,
/// so the check does not depend on what a backend exposes.
pub fn read_onnx_metadata(bytes: &[u8]) -> Result<ModelMeta, String> {
    fn varint(b: &[u8], i: &mut usize) -> Result<u64, String> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let byte = *b.get(*i).ok_or("truncated varint")?;
            *i += 1;
            v |= ((byte & 0x7f) as u64) << shift;
            if byte & 0x80 == 0 {
                return Ok(v);
            }
        }
        Err("overlong varint".into())
    }
    fn fields(b: &[u8], mut f: impl FnMut(u64, &[u8]) -> Result<(), String>) -> Result<(), String> {
        let mut i = 0;
        while i < b.len() {
            let key = varint(b, &mut i)?;
            let (field, wire) = (key >> 3, key & 7);
            match wire {
                0 => {
                    varint(b, &mut i)?;
                }
                1 => i += 8,
                5 => i += 4,
                2 => {
                    let len = varint(b, &mut i)? as usize;
                    let end = i
                        .checked_add(len)
                        .filter(|&e| e <= b.len())
                        .ok_or("field runs past the end")?;
                    f(field, &b[i..end])?;
                    i = end;
                }
                w => return Err(format!("unsupported protobuf wire type {w}")),
            }
            if i > b.len() {
                return Err("truncated field".into());
            }
        }
        Ok(())
    }
    let mut meta = ModelMeta::default();
    let mut saw_graph = false;
    fields(bytes, |field, body| {
        if field == 7 {
            saw_graph = true;
        }
        if field == 14 {
            let (mut k, mut v) = (String::new(), String::new());
            fields(body, |f, s| {
                match f {
                    1 => k = String::from_utf8_lossy(s).into_owned(),
                    2 => v = String::from_utf8_lossy(s).into_owned(),
                    _ => {}
                }
                Ok(())
            })?;
            match k.as_str() {
                "feature_version" => meta.feature_version = v.trim().parse().ok(),
                "labels" => {
                    meta.labels = Some(v.split(',').map(|s| s.trim().to_string()).collect())
                }
                _ => {}
            }
        }
        Ok(())
    })?;
    if !saw_graph {
        return Err("no graph in the file: not an ONNX model".into());
    }
    Ok(meta)
}

/// Which runtime executes the model.
#[cfg(feature = "classifier")]
fn environment() -> Result<&'static (Environment, &'static str), ClassifyError> {
    static ENV: OnceLock<Result<(Environment, &'static str), String>> = OnceLock::new();
    ENV.get_or_init(|| {
        #[cfg(feature = "onnxruntime")]
        if let Some(p) = std::env::var_os("ORT_DYLIB_PATH") {
            native::load(Path::new(&p)).map_err(|e| {
                format!(
                    "cannot load ONNX Runtime from ORT_DYLIB_PATH={}: {e}",
                    Path::new(&p).display()
                )
            })?;
            return ort::init()
                .with_name("gesturec")
                .build()
                .map(|e| (e, "onnxruntime"))
                .map_err(|e| e.to_string());
        }
        ort::set_api(ort_tract::api());
        ort::init()
            .with_name("gesturec")
            .build()
            .map(|e| (e, "tract"))
            .map_err(|e| e.to_string())
    })
    .as_ref()
    .map_err(|e| ClassifyError::Read {
        path: "<runtime>".into(),
        reason: e.clone(),
    })
}

/// Native ONNX Runtime (cargo feature `onnxruntime`). `ort` is built with its
/// `alternative-backend` feature for tract, so its API table must be set by hand:
/// the library is opened here and its `OrtApi` handed to [`ort::set_api`].
#[cfg(feature = "onnxruntime")]
mod native {
    use std::path::Path;
    use std::sync::OnceLock;

    /// The opened library, kept for the life of the process (the API points into it).
    static LIB: OnceLock<libloading::Library> = OnceLock::new();

    pub fn load(path: &Path) -> Result<(), String> {
        // SAFETY: loading a shared library runs its initialisers; the user named it as
        // ONNX Runtime through ORT_DYLIB_PATH.
        let lib = unsafe { libloading::Library::new(path) }.map_err(|e| e.to_string())?;
        // SAFETY: OrtGetApiBase has this signature in every ONNX Runtime release.
        let base = unsafe {
            let get: libloading::Symbol<
                unsafe extern "system" fn() -> *const ort::sys::OrtApiBase,
            > = lib.get(b"OrtGetApiBase").map_err(|_| {
                "no `OrtGetApiBase` symbol: not an ONNX Runtime library".to_string()
            })?;
            get()
        };
        if base.is_null() {
            return Err("OrtGetApiBase returned null".into());
        }
        // SAFETY: base is the library's static OrtApiBase.
        let api = unsafe { ((*base).GetApi)(ort::sys::ORT_API_VERSION) };
        if api.is_null() {
            // SAFETY: GetVersionString returns a static NUL-terminated string.
            let v = unsafe { std::ffi::CStr::from_ptr(((*base).GetVersionString)()) }
                .to_string_lossy()
                .into_owned();
            return Err(format!("ONNX Runtime {v} does not offer C API version {} (ort 2.0.0-rc.14 needs ONNX Runtime 1.{} or newer)", ort::sys::ORT_API_VERSION, ort::sys::ORT_API_VERSION));
        }
        // SAFETY: api points to the library's static OrtApi table, valid while LIB is loaded.
        let table = unsafe { (*api).clone() };
        let _ = LIB.set(lib);
        ort::set_api(table);
        Ok(())
    }
}

/// Which engine runs the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg(feature = "classifier")]
pub enum Inference {
    /// The built-in engine when the graph is a dense ReLU chain, else the runtime;
    /// native ONNX Runtime when it was asked for with `ORT_DYLIB_PATH` (feature `onnxruntime`).
    /// `GESTUREC_INFERENCE=builtin|runtime` overrides this choice.
    Auto,
    /// The built-in engine; E0605 when the graph is not one it runs.
    Builtin,
    /// `ort`: tract, or native ONNX Runtime with feature `onnxruntime` and `ORT_DYLIB_PATH`.
    Runtime,
}

#[cfg(feature = "classifier")]
enum Engine {
    Builtin(Mlp),
    Runtime(Box<Session>),
}

/// The pose MLP.
#[cfg(feature = "classifier")]
pub struct OnnxClassifier {
    engine: Engine,
    /// The model's bytes (shared): [`OnnxClassifier::try_clone`] builds another session from them.
    bytes: Arc<[u8]>,
    feature_len: usize,
    backend: &'static str,
    source: String,
}

#[cfg(feature = "classifier")]
impl std::fmt::Debug for OnnxClassifier {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OnnxClassifier")
            .field("source", &self.source)
            .field("backend", &self.backend)
            .finish()
    }
}

#[cfg(feature = "classifier")]
impl OnnxClassifier {
    /// Loads a model file; its metadata must match this build's feature layout and labels.
    pub fn load(path: impl AsRef<Path>) -> Result<OnnxClassifier, ClassifyError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| ClassifyError::Read {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        OnnxClassifier::from_bytes(&bytes, &path.display().to_string())
    }

    /// The model embedded in the binary (`models/gesture_mlp.onnx` at build time).
    pub fn embedded() -> Result<OnnxClassifier, ClassifyError> {
        OnnxClassifier::from_bytes(EMBEDDED_MODEL, "<embedded models/gesture_mlp.onnx>")
    }

    /// A model from its bytes; `name` is used in messages.
    pub fn from_bytes(bytes: &[u8], name: &str) -> Result<OnnxClassifier, ClassifyError> {
        OnnxClassifier::from_bytes_with(bytes, name, Inference::Auto)
    }

    /// A model from its bytes, run by the engine `how` asks for.
    pub fn from_bytes_with(
        bytes: &[u8],
        name: &str,
        how: Inference,
    ) -> Result<OnnxClassifier, ClassifyError> {
        let fail = |code: &'static str, reason: String| ClassifyError::Model {
            code,
            path: name.to_string(),
            reason,
        };
        let meta = read_onnx_metadata(bytes)
            .map_err(|e| fail("E0605", format!("not a readable ONNX model: {e}")))?;
        match meta.feature_version {
            Some(v) if v == FEATURE_VERSION => {}
            Some(v) => {
                return Err(fail("E0603", format!("the model was trained on feature layout version {v}, this gesturec computes version {FEATURE_VERSION}; retrain it (training/README.md) or use a matching gesturec"
                )))
            }
            None => return Err(fail("E0603", "the model has no `feature_version` metadata; export it with training/train_mlp.py".into())),
        }
        if let Some(labels) = &meta.labels {
            let want: Vec<&str> = PoseLabel::ALL.iter().map(|l| l.name()).collect();
            if labels.iter().map(|s| s.as_str()).ne(want.iter().copied()) {
                return Err(fail("E0604", format!("the model's output labels {labels:?} are not gesturec's {want:?} in this order")));
            }
        }
        let how = match (how, std::env::var("GESTUREC_INFERENCE").ok().as_deref()) {
            (Inference::Auto, Some("builtin")) => Inference::Builtin,
            (Inference::Auto, Some("runtime")) => Inference::Runtime,
            (h, _) => h,
        };
        let native_asked =
            cfg!(feature = "onnxruntime") && std::env::var_os("ORT_DYLIB_PATH").is_some();
        if how == Inference::Builtin || (how == Inference::Auto && !native_asked) {
            match Mlp::from_onnx(bytes) {
                Some(m) if m.input_len() == FEATURE_LEN && m.output_len() == PoseLabel::COUNT => {
                    let backend = match m.kernel() {
                        crate::hands::mlp::Kernel::Avx512 => "builtin-avx512",
                        crate::hands::mlp::Kernel::Avx2 => "builtin-avx2",
                        crate::hands::mlp::Kernel::Scalar => "builtin-scalar",
                    };
                    return Ok(OnnxClassifier {
                        engine: Engine::Builtin(m),
                        bytes: Arc::from(bytes),
                        feature_len: FEATURE_LEN,
                        backend,
                        source: name.to_string(),
                    });
                }
                Some(m) if how == Inference::Builtin => {
                    return Err(fail("E0604", format!("the model maps {} features to {} outputs, gesturec needs {FEATURE_LEN} to {}", m.input_len(), m.output_len(), PoseLabel::COUNT)));
                }
                None if how == Inference::Builtin => {
                    return Err(fail("E0605", "the built-in engine runs only a Gemm/Relu chain ending in Softmax; use the runtime (GESTUREC_INFERENCE=runtime)".into()));
                }
                _ => {}
            }
        }
        let (env, backend) = environment()?;
        let session = Session::builder(env)
            .and_then(|b| {
                b.with_optimization_level(GraphOptimizationLevel::Level3)
                    .map_err(ort::Error::from)
            })
            .and_then(|mut b| b.commit_from_memory(bytes))
            .map_err(|e| fail("E0605", format!("the runtime rejected the model: {e}")))?;
        let ins = session.inputs();
        let outs = session.outputs();
        if ins.len() != 1 || outs.len() != 1 {
            return Err(fail(
                "E0604",
                format!(
                    "the model must have one input and one output, it has {} and {}",
                    ins.len(),
                    outs.len()
                ),
            ));
        }
        Ok(OnnxClassifier {
            engine: Engine::Runtime(Box::new(session)),
            bytes: Arc::from(bytes),
            feature_len: FEATURE_LEN,
            backend,
            source: name.to_string(),
        })
    }

    /// Another classifier for the same model (one per thread): the built-in engine is
    /// copied, a runtime session is built again from the model's bytes.
    pub fn try_clone(&self) -> Result<OnnxClassifier, ClassifyError> {
        match &self.engine {
            Engine::Builtin(m) => Ok(OnnxClassifier {
                engine: Engine::Builtin(m.clone()),
                bytes: self.bytes.clone(),
                feature_len: self.feature_len,
                backend: self.backend,
                source: self.source.clone(),
            }),
            Engine::Runtime(_) => {
                OnnxClassifier::from_bytes_with(&self.bytes, &self.source, Inference::Runtime)
            }
        }
    }

    /// `builtin-avx512`, `builtin-avx2`, `builtin-scalar`, `tract` or `onnxruntime`.
    pub fn backend(&self) -> &'static str {
        self.backend
    }

    /// Where the model came from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Classifies `n` rows and writes the probabilities into `out` (`n * PoseLabel::COUNT`).
    pub fn classify_into(
        &mut self,
        features: &[f32],
        n: usize,
        out: &mut Vec<f32>,
    ) -> Result<(), ClassifyError> {
        if features.len() != n * self.feature_len {
            return Err(ClassifyError::Shape {
                got: features.len().checked_div(n).unwrap_or(features.len()),
                expected: self.feature_len,
            });
        }
        out.clear();
        if n == 0 {
            return Ok(());
        }
        let session = match &mut self.engine {
            Engine::Builtin(m) => {
                m.run(features, n, out);
                return Ok(());
            }
            Engine::Runtime(s) => s,
        };
        let input = TensorRef::from_array_view(([n, self.feature_len], features))
            .map_err(|e| ClassifyError::Inference(e.to_string()))?;
        let outputs = session
            .run(ort::inputs![input])
            .map_err(|e| ClassifyError::Inference(e.to_string()))?;
        let (shape, probs) = outputs[0]
            .try_extract_tensor::<f32>()
            .map_err(|e| ClassifyError::Inference(e.to_string()))?;
        if probs.len() != n * PoseLabel::COUNT {
            return Err(ClassifyError::Inference(format!(
                "the model returned shape {shape:?}, expected [{n}, {}]",
                PoseLabel::COUNT
            )));
        }
        out.extend_from_slice(probs);
        Ok(())
    }
}

#[cfg(feature = "classifier")]
impl PoseClassifier for OnnxClassifier {
    fn feature_len(&self) -> usize {
        self.feature_len
    }

    fn classify_batch(&mut self, features: &[f32], n: usize) -> Result<Vec<f32>, ClassifyError> {
        let mut out = Vec::with_capacity(n * PoseLabel::COUNT);
        self.classify_into(features, n, &mut out)?;
        Ok(out)
    }
}

/// The most probable label of a probability row.
pub fn argmax(row: &[f32]) -> PoseLabel {
    let mut best = 0;
    for (i, p) in row.iter().enumerate().take(PoseLabel::COUNT) {
        if *p > row[best] {
            best = i;
        }
    }
    PoseLabel::ALL[best]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_metadata_matches_the_build() {
        let m = read_onnx_metadata(EMBEDDED_MODEL).unwrap();
        assert_eq!(m.feature_version, Some(FEATURE_VERSION));
        let want: Vec<String> = PoseLabel::ALL
            .iter()
            .map(|l| l.name().to_string())
            .collect();
        assert_eq!(m.labels, Some(want.clone()));
        let json: serde_json::Value = serde_json::from_str(EMBEDDED_METADATA).unwrap();
        let labels: Vec<String> = json["labels"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect();
        assert_eq!(labels, want);
        assert_eq!(
            json["feature_version"].as_u64(),
            Some(FEATURE_VERSION as u64)
        );
        assert_eq!(json["feature_len"].as_u64(), Some(FEATURE_LEN as u64));
    }

    /// Feature rows: random ones and the hands of the bundled sessions.
    fn rows() -> Vec<f32> {
        let mut s = 0x9e3779b97f4a7c15u64;
        let mut rnd = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut out = Vec::new();
        for _ in 0..3000 {
            let scale = [0.1, 1.0, 3.0][(rnd() * 3.0) as usize % 3];
            out.extend((0..FEATURE_LEN).map(|_| ((rnd() * 2.0 - 1.0) * scale) as f32));
        }
        for i in 1..=4 {
            let p = format!(
                "{}/examples/sessions/task{i}.jsonl",
                env!("CARGO_MANIFEST_DIR")
            );
            let f = std::io::BufReader::new(std::fs::File::open(p).unwrap());
            let mut r =
                crate::hands::session::SessionReader::open(f, "t", &Default::default()).unwrap();
            while let Some(fr) = r.next_frame() {
                for h in &fr.hands {
                    let mut row = [0.0f32; FEATURE_LEN];
                    if crate::hands::normalise::features_into(&h.landmarks, fr.kind.up(), &mut row)
                    {
                        out.extend_from_slice(&row);
                    }
                }
            }
        }
        out
    }

    #[test]
    fn the_builtin_engine_agrees_with_tract() {
        let x = rows();
        let n = x.len() / FEATURE_LEN;
        assert!(n > 4000);
        let mut tract =
            OnnxClassifier::from_bytes_with(EMBEDDED_MODEL, "m", Inference::Runtime).unwrap();
        let want = tract.classify_batch(&x, n).unwrap();
        for kernel in [
            crate::hands::mlp::Kernel::Scalar,
            crate::hands::mlp::Kernel::Avx2,
            crate::hands::mlp::Kernel::Avx512,
        ] {
            let mut b =
                OnnxClassifier::from_bytes_with(EMBEDDED_MODEL, "m", Inference::Builtin).unwrap();
            let Engine::Builtin(m) = &mut b.engine else {
                panic!("not the builtin engine")
            };
            if !m.set_kernel(kernel) {
                continue;
            }
            // in one batch, and row by row: the same probabilities
            let got = b.classify_batch(&x, n).unwrap();
            let mut one = Vec::new();
            for r in 0..n {
                one.extend(
                    b.classify_batch(&x[r * FEATURE_LEN..(r + 1) * FEATURE_LEN], 1)
                        .unwrap(),
                );
            }
            assert_eq!(got, one, "{kernel:?}: batch size changes the result");
            let mut worst = 0.0f32;
            for r in 0..n {
                let (g, w) = (&got[r * 12..(r + 1) * 12], &want[r * 12..(r + 1) * 12]);
                for (a, b) in g.iter().zip(w) {
                    worst = worst.max((a - b).abs());
                }
                assert_eq!(argmax(g), argmax(w), "{kernel:?} row {r}: {g:?} vs {w:?}");
            }
            assert!(worst <= 1e-5, "{kernel:?}: largest difference {worst}");
        }
    }

    #[test]
    fn other_graphs_fall_back_to_the_runtime() {
        // The same model with its Softmax renamed to an op the builtin engine does not run.
        let needle = b"Softmax";
        let pos = EMBEDDED_MODEL
            .windows(needle.len())
            .position(|w| w == needle)
            .unwrap();
        let mut bytes = EMBEDDED_MODEL.to_vec();
        bytes[pos..pos + needle.len()].copy_from_slice(b"LogSoft");
        assert!(crate::hands::mlp::Mlp::from_onnx(&bytes).is_none());
        assert!(OnnxClassifier::from_bytes_with(&bytes, "m", Inference::Builtin).is_err());
        assert!(
            OnnxClassifier::from_bytes_with(EMBEDDED_MODEL, "m", Inference::Builtin)
                .unwrap()
                .backend()
                .starts_with("builtin")
        );
        let c = OnnxClassifier::from_bytes_with(EMBEDDED_MODEL, "m", Inference::Runtime).unwrap();
        assert!(c.backend() == "tract" || c.backend() == "onnxruntime");
        assert_eq!(c.try_clone().unwrap().backend(), c.backend());
    }

    #[test]
    fn garbage_is_not_a_model() {
        assert!(read_onnx_metadata(b"\xff\xff\xff").is_err());
        assert!(read_onnx_metadata(b"").is_err());
        assert!(OnnxClassifier::from_bytes(b"hello world", "x").is_err());
    }
}
