//! The built-in inference engine for the pose MLP: a chain of dense f32 layers.
//!
//! Takes: the bytes of an ONNX model. Only the graph shape the training exports
//! is recognised — `Gemm → [Relu] → Gemm → [Relu] → … → Gemm → Softmax` over one
//! 2-D float input, with the weights as float initializers (any layer sizes,
//! `transB` 0 or 1, any `alpha`/`beta`) — and read from the file at load.
//! Gives: [`Mlp`], which classifies many rows per call with a register-blocked
//! kernel (AVX-512F, or AVX2+FMA, chosen at run time with CPU feature detection;
//! a portable scalar kernel otherwise), weights packed in 32-column panels so a
//! panel stays in L1 while all rows of a batch stream past it. Scratch buffers
//! are kept between calls: no allocation per call once the largest batch was seen.
//! Must never: accept a graph it does not fully understand (anything else gives
//! `None`, and `classify` falls back to `ort`/tract), read out of bounds on a
//! malformed file, or give other results than the ONNX semantics of that graph
//! beyond f32 rounding (tested against tract in `tests/it` and `classify`).

/// Output columns per weight panel (two AVX-512 vectors; the AVX2 kernel takes half a panel).
const NR: usize = 32;

/// One dense layer, weights packed for the kernels.
#[derive(Clone, Debug)]
struct Layer {
    /// Inputs.
    k: usize,
    /// Outputs.
    n: usize,
    /// Outputs rounded up to a multiple of [`NR`] (the padding columns are 0).
    np: usize,
    /// `np / NR` panels, each `k` rows of `NR` weights: `w[p][kk][j] = W[kk][p*NR+j]`.
    w: Vec<f32>,
    /// `np` biases (0 in the padding).
    b: Vec<f32>,
    relu: bool,
}

/// Which kernel runs the layers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// Portable Rust (auto-vectorised for the build's baseline target).
    Scalar,
    /// x86-64 AVX2 and FMA, 6 rows × 16 columns per tile.
    Avx2,
    /// x86-64 AVX-512F, 8 rows × 32 columns per tile.
    Avx512,
}

impl Kernel {
    /// The best kernel this CPU supports.
    pub fn detect() -> Kernel {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Kernel::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Kernel::Avx2;
            }
        }
        Kernel::Scalar
    }

    /// Whether this CPU can run the kernel.
    pub fn supported(self) -> bool {
        match self {
            Kernel::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Kernel::Scalar => "scalar",
            Kernel::Avx2 => "avx2",
            Kernel::Avx512 => "avx512",
        }
    }
}

/// A dense ReLU chain ending in a softmax, read from an ONNX file.
#[derive(Clone, Debug)]
pub struct Mlp {
    layers: Vec<Layer>,
    kernel: Kernel,
    /// Ping-pong activations, `rows * np` each.
    a: Vec<f32>,
    b: Vec<f32>,
}

impl Mlp {
    /// Recognises the graph and reads its weights; `None` for any other graph.
    pub fn from_onnx(bytes: &[u8]) -> Option<Mlp> {
        let g = onnx::read_graph(bytes)?;
        let layers = onnx::chain(&g)?;
        Some(Mlp {
            layers,
            kernel: Kernel::detect(),
            a: Vec::new(),
            b: Vec::new(),
        })
    }

    /// Inputs per row.
    pub fn input_len(&self) -> usize {
        self.layers[0].k
    }

    /// Outputs (probabilities) per row.
    pub fn output_len(&self) -> usize {
        self.layers[self.layers.len() - 1].n
    }

    /// The layer sizes, input first (e.g. `[93, 192, 96, 12]`).
    pub fn sizes(&self) -> Vec<usize> {
        let mut v = vec![self.input_len()];
        v.extend(self.layers.iter().map(|l| l.n));
        v
    }

    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// Uses another kernel (tests and benches); false (and unchanged) if this CPU lacks it.
    pub fn set_kernel(&mut self, k: Kernel) -> bool {
        if k.supported() {
            self.kernel = k;
            true
        } else {
            false
        }
    }

    /// Classifies `n` rows of [`Mlp::input_len`] values; appends `n` rows of
    /// [`Mlp::output_len`] probabilities to `out` (cleared first).
    /// The caller checks `x.len() == n * input_len`.
    pub fn run(&mut self, x: &[f32], n: usize, out: &mut Vec<f32>) {
        out.clear();
        if n == 0 {
            return;
        }
        debug_assert_eq!(x.len(), n * self.input_len());
        let mut src_is_x = true;
        let mut stride = self.input_len();
        let mut sparse_input = false;
        let (mut a, mut b) = (std::mem::take(&mut self.a), std::mem::take(&mut self.b));
        for l in &self.layers {
            if b.len() < n * l.np {
                b.resize(n * l.np, 0.0);
            }
            let src: &[f32] = if src_is_x { x } else { &a };
            layer(
                self.kernel,
                l,
                src,
                stride,
                n,
                sparse_input,
                &mut b[..n * l.np],
            );
            std::mem::swap(&mut a, &mut b);
            src_is_x = false;
            stride = l.np;
            // After a ReLU about half the activations are exactly 0.
            sparse_input = l.relu;
        }
        let last = &self.layers[self.layers.len() - 1];
        out.reserve(n * last.n);
        for r in 0..n {
            let row = &a[r * last.np..r * last.np + last.n];
            let max = row.iter().fold(f32::NEG_INFINITY, |m, &v| m.max(v));
            let start = out.len();
            let mut sum = 0.0f32;
            for &v in row {
                let e = (v - max).exp();
                sum += e;
                out.push(e);
            }
            let inv = 1.0 / sum;
            for v in &mut out[start..] {
                *v *= inv;
            }
        }
        self.a = a;
        self.b = b;
    }
}

/// One layer over `n` rows: `y[r][j] = act(b[j] + Σ_k x[r*stride+k] * W[k][j])`.
/// `sparse`: the inputs are a ReLU's outputs (the AVX2 kernel then skips their zeros).
fn layer(
    kernel: Kernel,
    l: &Layer,
    x: &[f32],
    stride: usize,
    n: usize,
    sparse: bool,
    y: &mut [f32],
) {
    assert!(x.len() >= (n - 1) * stride + l.k && y.len() >= n * l.np && stride >= l.k);
    match kernel {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the kernel was chosen by CPU feature detection; bounds are asserted above.
        Kernel::Avx512 => unsafe { x86::layer_avx512(l, x, stride, n, y) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Kernel::Avx2 => unsafe { x86::layer_avx2(l, x, stride, n, sparse, y) },
        _ => layer_scalar(l, x, stride, n, y),
    }
}

fn layer_scalar(l: &Layer, x: &[f32], stride: usize, n: usize, y: &mut [f32]) {
    for p in 0..l.np / NR {
        let w = &l.w[p * l.k * NR..(p + 1) * l.k * NR];
        let bias = &l.b[p * NR..(p + 1) * NR];
        for r in 0..n {
            let xr = &x[r * stride..r * stride + l.k];
            let mut acc = [0.0f32; NR];
            acc.copy_from_slice(bias);
            for (kk, &xv) in xr.iter().enumerate() {
                let wk = &w[kk * NR..(kk + 1) * NR];
                for j in 0..NR {
                    acc[j] += xv * wk[j];
                }
            }
            if l.relu {
                for v in &mut acc {
                    *v = v.max(0.0);
                }
            }
            y[r * l.np + p * NR..r * l.np + (p + 1) * NR].copy_from_slice(&acc);
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{Layer, NR};
    use std::arch::x86_64::*;

    /// `MR` rows × 32 columns of one panel (two zmm per row).
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn tile512<const MR: usize>(
        l: &Layer,
        w: *const f32,
        bias: *const f32,
        x: *const f32,
        stride: usize,
        y: *mut f32,
    ) {
        let b0 = _mm512_loadu_ps(bias);
        let b1 = _mm512_loadu_ps(bias.add(16));
        let mut acc = [[b0, b1]; MR];
        for kk in 0..l.k {
            let w0 = _mm512_loadu_ps(w.add(kk * NR));
            let w1 = _mm512_loadu_ps(w.add(kk * NR + 16));
            for (r, a) in acc.iter_mut().enumerate() {
                let xv = _mm512_set1_ps(*x.add(r * stride + kk));
                a[0] = _mm512_fmadd_ps(xv, w0, a[0]);
                a[1] = _mm512_fmadd_ps(xv, w1, a[1]);
            }
        }
        let z = _mm512_setzero_ps();
        for (r, a) in acc.iter().enumerate() {
            let (mut v0, mut v1) = (a[0], a[1]);
            if l.relu {
                v0 = _mm512_max_ps(v0, z);
                v1 = _mm512_max_ps(v1, z);
            }
            _mm512_storeu_ps(y.add(r * l.np), v0);
            _mm512_storeu_ps(y.add(r * l.np + 16), v1);
        }
    }

    #[target_feature(enable = "avx512f")]
    pub unsafe fn layer_avx512(l: &Layer, x: &[f32], stride: usize, n: usize, y: &mut [f32]) {
        const MR: usize = 8;
        for p in 0..l.np / NR {
            let w = l.w.as_ptr().add(p * l.k * NR);
            let bias = l.b.as_ptr().add(p * NR);
            let mut r = 0;
            while r + MR <= n {
                tile512::<MR>(
                    l,
                    w,
                    bias,
                    x.as_ptr().add(r * stride),
                    stride,
                    y.as_mut_ptr().add(r * l.np + p * NR),
                );
                r += MR;
            }
            let (xp, yp) = (
                x.as_ptr().add(r * stride),
                y.as_mut_ptr().add(r * l.np + p * NR),
            );
            match n - r {
                0 => {}
                1 => tile512::<1>(l, w, bias, xp, stride, yp),
                2 => tile512::<2>(l, w, bias, xp, stride, yp),
                3 => tile512::<3>(l, w, bias, xp, stride, yp),
                4 => tile512::<4>(l, w, bias, xp, stride, yp),
                5 => tile512::<5>(l, w, bias, xp, stride, yp),
                6 => tile512::<6>(l, w, bias, xp, stride, yp),
                _ => tile512::<7>(l, w, bias, xp, stride, yp),
            }
        }
    }

    /// `MR` rows × 16 columns, half a panel (two ymm per row): `w`, `bias` and `y` point
    /// at the half's first column. 2 × `MR` accumulators, two weight vectors and one
    /// broadcast stay in the 16 ymm registers for `MR` ≤ 6 (a 3 × 32 tile needs 17 and
    /// spills).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn tile256<const MR: usize>(
        l: &Layer,
        w: *const f32,
        bias: *const f32,
        x: *const f32,
        stride: usize,
        y: *mut f32,
    ) {
        let b0 = _mm256_loadu_ps(bias);
        let b1 = _mm256_loadu_ps(bias.add(8));
        let mut acc = [[b0, b1]; MR];
        for kk in 0..l.k {
            let w0 = _mm256_loadu_ps(w.add(kk * NR));
            let w1 = _mm256_loadu_ps(w.add(kk * NR + 8));
            for (r, a) in acc.iter_mut().enumerate() {
                let xv = _mm256_broadcast_ss(&*x.add(r * stride + kk));
                a[0] = _mm256_fmadd_ps(xv, w0, a[0]);
                a[1] = _mm256_fmadd_ps(xv, w1, a[1]);
            }
        }
        let z = _mm256_setzero_ps();
        for (r, a) in acc.iter().enumerate() {
            let (mut v0, mut v1) = (a[0], a[1]);
            if l.relu {
                v0 = _mm256_max_ps(v0, z);
                v1 = _mm256_max_ps(v1, z);
            }
            _mm256_storeu_ps(y.add(r * l.np), v0);
            _mm256_storeu_ps(y.add(r * l.np + 8), v1);
        }
    }

    /// `MR` rows × a whole 32-column panel (four ymm per row), for `MR` ≤ 2: the rows left
    /// over by the 6-row tiles. Four independent accumulators per row keep the FMA units
    /// busier than a half panel's two would for a single row (batch 1).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn tile256w<const MR: usize>(
        l: &Layer,
        w: *const f32,
        bias: *const f32,
        x: *const f32,
        stride: usize,
        y: *mut f32,
    ) {
        let b = [
            _mm256_loadu_ps(bias),
            _mm256_loadu_ps(bias.add(8)),
            _mm256_loadu_ps(bias.add(16)),
            _mm256_loadu_ps(bias.add(24)),
        ];
        let mut acc = [b; MR];
        for kk in 0..l.k {
            let wk = [
                _mm256_loadu_ps(w.add(kk * NR)),
                _mm256_loadu_ps(w.add(kk * NR + 8)),
                _mm256_loadu_ps(w.add(kk * NR + 16)),
                _mm256_loadu_ps(w.add(kk * NR + 24)),
            ];
            for (r, a) in acc.iter_mut().enumerate() {
                let xv = _mm256_broadcast_ss(&*x.add(r * stride + kk));
                for j in 0..4 {
                    a[j] = _mm256_fmadd_ps(xv, wk[j], a[j]);
                }
            }
        }
        let z = _mm256_setzero_ps();
        for (r, a) in acc.iter().enumerate() {
            for (j, v) in a.iter().enumerate() {
                let v = if l.relu { _mm256_max_ps(*v, z) } else { *v };
                _mm256_storeu_ps(y.add(r * l.np + 8 * j), v);
            }
        }
    }

    /// One row × `P` whole panels (`4 P` ymm accumulators, `P` ≤ 3), over only the inputs
    /// listed in `nz` (the row's non-zero inputs, ascending).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn row_sparse<const P: usize>(
        l: &Layer,
        first_panel: usize,
        xr: *const f32,
        nz: &[u16],
        y: *mut f32,
    ) {
        let mut acc = [[_mm256_setzero_ps(); 4]; P];
        let mut w = [std::ptr::null::<f32>(); P];
        for (p, a) in acc.iter_mut().enumerate() {
            let bias = l.b.as_ptr().add((first_panel + p) * NR);
            for (j, v) in a.iter_mut().enumerate() {
                *v = _mm256_loadu_ps(bias.add(8 * j));
            }
            w[p] = l.w.as_ptr().add((first_panel + p) * l.k * NR);
        }
        for &k in nz {
            let k = usize::from(k);
            let xv = _mm256_broadcast_ss(&*xr.add(k));
            for (a, wp) in acc.iter_mut().zip(&w) {
                let wk = wp.add(k * NR);
                for (j, v) in a.iter_mut().enumerate() {
                    *v = _mm256_fmadd_ps(xv, _mm256_loadu_ps(wk.add(8 * j)), *v);
                }
            }
        }
        let z = _mm256_setzero_ps();
        for (p, a) in acc.iter().enumerate() {
            for (j, v) in a.iter().enumerate() {
                let v = if l.relu { _mm256_max_ps(*v, z) } else { *v };
                _mm256_storeu_ps(y.add((first_panel + p) * NR + 8 * j), v);
            }
        }
    }

    /// Rows whose inputs are a ReLU's outputs, one at a time: the row's non-zero inputs are
    /// listed first (without a branch), and only they are multiplied in — about half of
    /// them. Skipping an exact 0 leaves every sum as the dense tiles compute it (the same
    /// FMAs in the same order, less those adding 0·w), so a row's result does not depend on
    /// which kernel ran it. Used for the rows the 6-row tiles leave over (batch 1 among
    /// them): one row streams all the weights, and halving them is what counts there; in
    /// 6-row tiles each weight serves six rows and the dense kernel is faster.
    #[target_feature(enable = "avx2,fma")]
    unsafe fn rows_sparse(
        l: &Layer,
        x: &[f32],
        stride: usize,
        rows: std::ops::Range<usize>,
        y: &mut [f32],
    ) {
        let panels = l.n.div_ceil(NR);
        let mut nz = [0u16; 512];
        for r in rows {
            let xr = x.as_ptr().add(r * stride);
            let mut cnt = 0usize;
            for k in 0..l.k {
                *nz.get_unchecked_mut(cnt) = k as u16;
                cnt += usize::from(*xr.add(k) != 0.0);
            }
            let nz = &nz[..cnt];
            let yr = y.as_mut_ptr().add(r * l.np);
            let mut p = 0;
            while p + 3 <= panels {
                row_sparse::<3>(l, p, xr, nz, yr);
                p += 3;
            }
            match panels - p {
                0 => {}
                1 => row_sparse::<1>(l, p, xr, nz, yr),
                _ => row_sparse::<2>(l, p, xr, nz, yr),
            }
        }
    }

    /// Rows in 6-row tiles over half panels of 16 columns (a half holding only padding
    /// columns, at or past `l.n`, is skipped: the next layer and the softmax never read
    /// them); the last `n % 6` rows one by one over their non-zero inputs when the inputs
    /// are a ReLU's (`sparse`, [`rows_sparse`]), else in 2- and 1-row tiles over whole
    /// panels. Every row is computed by the same sequence of FMAs whatever its tile (less
    /// the exact zeros skipped), so results do not depend on the batch.
    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn layer_avx2(
        l: &Layer,
        x: &[f32],
        stride: usize,
        n: usize,
        sparse: bool,
        y: &mut [f32],
    ) {
        const MR: usize = 6;
        const HALF: usize = NR / 2;
        let full = n / MR * MR;
        for c in (0..l.np).step_by(HALF) {
            if c >= l.n {
                break;
            }
            let (p, off) = (c / NR, c % NR);
            let w = l.w.as_ptr().add(p * l.k * NR + off);
            let bias = l.b.as_ptr().add(c);
            for r in (0..full).step_by(MR) {
                tile256::<MR>(
                    l,
                    w,
                    bias,
                    x.as_ptr().add(r * stride),
                    stride,
                    y.as_mut_ptr().add(r * l.np + c),
                );
            }
        }
        if full == n {
            return;
        }
        if sparse && l.k <= 512 {
            return rows_sparse(l, x, stride, full..n, y);
        }
        for p in 0..l.np / NR {
            if p * NR >= l.n {
                break;
            }
            let w = l.w.as_ptr().add(p * l.k * NR);
            let bias = l.b.as_ptr().add(p * NR);
            let mut r = full;
            while r < n {
                let (xp, yp) = (
                    x.as_ptr().add(r * stride),
                    y.as_mut_ptr().add(r * l.np + p * NR),
                );
                if n - r >= 2 {
                    tile256w::<2>(l, w, bias, xp, stride, yp);
                    r += 2;
                } else {
                    tile256w::<1>(l, w, bias, xp, stride, yp);
                    r += 1;
                }
            }
        }
    }
}

/// Just enough of ONNX's protobuf to read a small graph (no dependency on a protobuf crate).
mod onnx {
    use super::{Layer, NR};
    use std::collections::HashMap;

    pub struct Node {
        pub inputs: Vec<String>,
        pub outputs: Vec<String>,
        pub op: String,
        /// name → (int value, float value)
        pub attrs: HashMap<String, (Option<i64>, Option<f32>)>,
    }

    pub struct Tensor {
        pub dims: Vec<usize>,
        pub data: Vec<f32>,
    }

    pub struct Graph {
        pub nodes: Vec<Node>,
        pub inits: HashMap<String, Tensor>,
        pub inputs: Vec<String>,
        pub outputs: Vec<String>,
    }

    fn varint(b: &[u8], i: &mut usize) -> Option<u64> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let byte = *b.get(*i)?;
            *i += 1;
            v |= ((byte & 0x7f) as u64) << shift;
            if byte & 0x80 == 0 {
                return Some(v);
            }
        }
        None
    }

    enum Val<'a> {
        Int(u64),
        Fixed32(u32),
        Bytes(&'a [u8]),
    }

    fn fields<'a>(b: &'a [u8], mut f: impl FnMut(u64, Val<'a>) -> Option<()>) -> Option<()> {
        let mut i = 0;
        while i < b.len() {
            let key = varint(b, &mut i)?;
            let (field, wire) = (key >> 3, key & 7);
            match wire {
                0 => f(field, Val::Int(varint(b, &mut i)?))?,
                1 => {
                    b.get(i..i + 8)?;
                    i += 8;
                }
                5 => {
                    let s = b.get(i..i + 4)?;
                    i += 4;
                    f(
                        field,
                        Val::Fixed32(u32::from_le_bytes([s[0], s[1], s[2], s[3]])),
                    )?;
                }
                2 => {
                    let len = usize::try_from(varint(b, &mut i)?).ok()?;
                    let end = i.checked_add(len).filter(|&e| e <= b.len())?;
                    f(field, Val::Bytes(&b[i..end]))?;
                    i = end;
                }
                _ => return None,
            }
        }
        Some(())
    }

    fn string(v: Val<'_>) -> Option<String> {
        match v {
            Val::Bytes(s) => Some(String::from_utf8_lossy(s).into_owned()),
            _ => None,
        }
    }

    fn node(b: &[u8]) -> Option<Node> {
        let mut n = Node {
            inputs: Vec::new(),
            outputs: Vec::new(),
            op: String::new(),
            attrs: HashMap::new(),
        };
        fields(b, |f, v| {
            match f {
                1 => n.inputs.push(string(v)?),
                2 => n.outputs.push(string(v)?),
                4 => n.op = string(v)?,
                5 => {
                    let Val::Bytes(a) = v else { return None };
                    let (mut name, mut i, mut fl) = (String::new(), None, None);
                    fields(a, |g, w| {
                        match (g, w) {
                            (1, w) => name = string(w)?,
                            (2, Val::Fixed32(x)) => fl = Some(f32::from_bits(x)),
                            (3, Val::Int(x)) => i = Some(x as i64),
                            _ => {}
                        }
                        Some(())
                    })?;
                    n.attrs.insert(name, (i, fl));
                }
                _ => {}
            }
            Some(())
        })?;
        Some(n)
    }

    fn tensor(b: &[u8]) -> Option<(String, Tensor)> {
        let (mut name, mut dims, mut dtype, mut raw, mut floats) =
            (String::new(), Vec::new(), 0u64, None, Vec::new());
        fields(b, |f, v| {
            match (f, v) {
                (1, Val::Int(d)) => dims.push(usize::try_from(d).ok()?),
                (1, Val::Bytes(p)) => {
                    let mut i = 0;
                    while i < p.len() {
                        dims.push(usize::try_from(varint(p, &mut i)?).ok()?);
                    }
                }
                (2, Val::Int(t)) => dtype = t,
                (4, Val::Fixed32(x)) => floats.push(f32::from_bits(x)),
                (4, Val::Bytes(p)) => {
                    if p.len() % 4 != 0 {
                        return None;
                    }
                    floats.extend(
                        p.chunks_exact(4)
                            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])),
                    );
                }
                (8, v) => name = string(v)?,
                (9, Val::Bytes(p)) => raw = Some(p),
                // external data (field 13) or segments (3): not supported
                (3 | 13, _) => return None,
                _ => {}
            }
            Some(())
        })?;
        if dtype != 1 {
            return None;
        }
        let data = match raw {
            Some(p) => {
                if p.len() % 4 != 0 {
                    return None;
                }
                p.chunks_exact(4)
                    .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                    .collect()
            }
            None => floats,
        };
        let count = dims.iter().try_fold(1usize, |a, &d| a.checked_mul(d))?;
        if count != data.len() {
            return None;
        }
        Some((name, Tensor { dims, data }))
    }

    fn value_info_name(b: &[u8]) -> Option<String> {
        let mut name = None;
        fields(b, |f, v| {
            if f == 1 {
                name = Some(string(v)?);
            }
            Some(())
        })?;
        name
    }

    pub fn read_graph(bytes: &[u8]) -> Option<Graph> {
        let mut graph = None;
        fields(bytes, |f, v| {
            if let (7, Val::Bytes(g)) = (f, v) {
                graph = Some(g);
            }
            Some(())
        })?;
        let gb = graph?;
        let mut g = Graph {
            nodes: Vec::new(),
            inits: HashMap::new(),
            inputs: Vec::new(),
            outputs: Vec::new(),
        };
        fields(gb, |f, v| {
            match (f, v) {
                (1, Val::Bytes(b)) => g.nodes.push(node(b)?),
                (5, Val::Bytes(b)) => {
                    let (name, t) = tensor(b)?;
                    g.inits.insert(name, t);
                }
                (11, Val::Bytes(b)) => g.inputs.push(value_info_name(b)?),
                (12, Val::Bytes(b)) => g.outputs.push(value_info_name(b)?),
                // sparse initializers: not supported
                (15, _) => return None,
                _ => {}
            }
            Some(())
        })?;
        Some(g)
    }

    fn attr_i(n: &Node, name: &str, default: i64) -> Option<i64> {
        match n.attrs.get(name) {
            None => Some(default),
            Some((Some(i), _)) => Some(*i),
            Some(_) => None,
        }
    }

    fn attr_f(n: &Node, name: &str, default: f32) -> Option<f32> {
        match n.attrs.get(name) {
            None => Some(default),
            Some((_, Some(f))) => Some(*f),
            Some(_) => None,
        }
    }

    /// Subnormal weights (below 1.2e-38; trained models have hundreds) are read as 0: each
    /// product they contribute is below 1e-37, and x86 FMA units take a microcode assist of
    /// about a hundred cycles for every subnormal operand (measured: 10× slower).
    fn flush(v: f32) -> f32 {
        if v.is_subnormal() {
            0.0
        } else {
            v
        }
    }

    /// The chain `Gemm [Relu] … Gemm Softmax`, packed; None for anything else.
    pub fn chain(g: &Graph) -> Option<Vec<Layer>> {
        let real_inputs: Vec<&String> = g
            .inputs
            .iter()
            .filter(|n| !g.inits.contains_key(*n))
            .collect();
        if real_inputs.len() != 1 || g.outputs.len() != 1 {
            return None;
        }
        let mut cur = real_inputs[0].clone();
        let mut layers: Vec<Layer> = Vec::new();
        let mut done = false;
        for n in &g.nodes {
            if done || n.outputs.len() != 1 {
                return None;
            }
            match n.op.as_str() {
                "Gemm" => {
                    if n.inputs.len() < 2 || n.inputs.len() > 3 || n.inputs[0] != cur {
                        return None;
                    }
                    if attr_i(n, "transA", 0)? != 0 {
                        return None;
                    }
                    let trans_b = attr_i(n, "transB", 0)?;
                    let alpha = attr_f(n, "alpha", 1.0)?;
                    let beta = attr_f(n, "beta", 1.0)?;
                    let w = g.inits.get(&n.inputs[1])?;
                    if w.dims.len() != 2 || !alpha.is_finite() || !beta.is_finite() {
                        return None;
                    }
                    let (k, nn) = match trans_b {
                        0 => (w.dims[0], w.dims[1]),
                        1 => (w.dims[1], w.dims[0]),
                        _ => return None,
                    };
                    if k == 0 || nn == 0 {
                        return None;
                    }
                    if let Some(prev) = layers.last() {
                        if prev.n != k {
                            return None;
                        }
                    }
                    let mut bias = vec![0.0f32; nn];
                    if let Some(bname) = n.inputs.get(2).filter(|s| !s.is_empty()) {
                        let b = g.inits.get(bname)?;
                        let ok = match b.dims.as_slice() {
                            [d] | [1, d] => *d == nn,
                            _ => false,
                        };
                        if !ok {
                            return None;
                        }
                        for (o, v) in bias.iter_mut().zip(&b.data) {
                            *o = flush(beta * v);
                        }
                    }
                    let np = nn.div_ceil(NR) * NR;
                    let mut packed = vec![0.0f32; np * k];
                    for kk in 0..k {
                        for j in 0..nn {
                            let v = if trans_b == 0 {
                                w.data[kk * nn + j]
                            } else {
                                w.data[j * k + kk]
                            };
                            let (p, jj) = (j / NR, j % NR);
                            packed[p * k * NR + kk * NR + jj] =
                                flush(if alpha == 1.0 { v } else { alpha * v });
                        }
                    }
                    let mut b = vec![0.0f32; np];
                    b[..nn].copy_from_slice(&bias);
                    layers.push(Layer {
                        k,
                        n: nn,
                        np,
                        w: packed,
                        b,
                        relu: false,
                    });
                    cur = n.outputs[0].clone();
                }
                "Relu" => {
                    let l = layers.last_mut()?;
                    if n.inputs.len() != 1 || n.inputs[0] != cur || l.relu {
                        return None;
                    }
                    l.relu = true;
                    cur = n.outputs[0].clone();
                }
                "Softmax" => {
                    let axis = attr_i(n, "axis", -1)?;
                    if layers.is_empty()
                        || n.inputs.len() != 1
                        || n.inputs[0] != cur
                        || !(axis == 1 || axis == -1)
                    {
                        return None;
                    }
                    cur = n.outputs[0].clone();
                    done = true;
                }
                _ => return None,
            }
        }
        if !done || cur != g.outputs[0] {
            return None;
        }
        Some(layers)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_embedded_model() {
        let m = Mlp::from_onnx(crate::hands::classify::EMBEDDED_MODEL).expect("recognised");
        assert_eq!(m.input_len(), crate::hands::normalise::FEATURE_LEN);
        assert_eq!(m.output_len(), crate::hands::pose::PoseLabel::COUNT);
        assert_eq!(m.sizes().len(), 4);
    }

    #[test]
    fn kernels_agree() {
        let mut m = Mlp::from_onnx(crate::hands::classify::EMBEDDED_MODEL).unwrap();
        let k = m.input_len();
        let mut s = 12345u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % 20000) as f32 / 10000.0 - 1.0
        };
        for n in [1usize, 2, 3, 7, 8, 9, 17, 64, 257] {
            let x: Vec<f32> = (0..n * k).map(|_| rnd()).collect();
            let mut want = Vec::new();
            m.set_kernel(Kernel::Scalar);
            m.run(&x, n, &mut want);
            for kern in [Kernel::Avx2, Kernel::Avx512] {
                if !m.set_kernel(kern) {
                    continue;
                }
                let mut got = Vec::new();
                m.run(&x, n, &mut got);
                assert_eq!(got.len(), want.len());
                for (a, b) in got.iter().zip(&want) {
                    assert!((a - b).abs() < 1e-5, "{kern:?} n {n}: {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn other_graphs_are_not_recognised() {
        assert!(Mlp::from_onnx(b"").is_none());
        assert!(Mlp::from_onnx(b"\xff\xff").is_none());
    }
}
