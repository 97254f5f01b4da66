//! The learned policies' network: the deterministic action of an SB3 actor, a multilayer
//! perceptron, evaluated in the crate's own arithmetic so that it gives the same bits on every
//! CPU and every instruction set (docs/learned.md, "How a learned policy acts").
//!
//! For an input row x ∈ ℝ^d (float32) and layers (W_i, b_i), i = 1…L:
//!
//!   h₀ = x ⊙ m (m the actor's 0/1 input mask of the asymmetric actor-critic, or 1),
//!   h_i = σ(W_i h_{i−1} + b_i) for the hidden layers (σ = tanh or relu),
//!   y = W_L h_{L−1} + b_L,
//!
//! and the action is the head of the algorithm: `Clip` (PPO: the Gaussian's mean clipped to
//! [−1, 1], what SB3's `predict` does for a Box action space) or `TanhSquash` (SAC: tanh y,
//! rounded to float32, then mapped back from [−1, 1] by SB3's `unscale_action`,
//! −1 + (0.5 (a + 1)) · 2 in float32).
//!
//! Arithmetic: the float32 weights and inputs are widened to `f64` (exactly) and every layer is
//! computed in `f64`: each neuron's sum starts at its bias and adds w_jk h_k for k = 0, 1, … in
//! order, one fused multiply-add per term ([`crate::num::Real::mul_add`], fused on every path);
//! tanh is [`crate::num::math::tanh`]. The action is rounded to float32 once, at the end. So the
//! action is a fixed sequence of IEEE operations, the same on every CPU, with no libm call whose
//! implementation could depend on the CPU. `f64` rather than `f32`: the result is then within an
//! ulp of float32 of the exact network (an f32 sum of 128 terms carries ~1e-6 of relative error,
//! about what separates torch's kernels on two CPUs), so the tolerance against torch measures
//! torch's rounding, not ours.
//!
//! Vectorisation: the lanes of a vector hold W consecutive output neurons of one layer (the
//! weights are stored transposed, neurons padded with zeros to a whole number of blocks), and a
//! block of rows is evaluated together; every neuron of every row still runs the scalar order
//! above, so every path ([`SimdPath`]) and every row blocking gives the same bits
//! (`every_path_gives_the_scalar_bits`); [`net_path`] says which one runs.

use crate::error::SimError;
use crate::num::{math, simd_request, SimdPath, V};

/// Largest input width (features per row).
pub const MAX_INPUT_DIM: usize = 1 << 16;
/// Largest layer width.
pub const MAX_WIDTH: usize = 4096;
/// Largest number of hidden layers.
pub const MAX_HIDDEN_LAYERS: usize = 8;

/// The instruction set of [`PolicyNet::forward`], fixed at its first call: the one
/// `HSV_ENV_SIMD` names (the best available at or below it), else the widest available. Unlike
/// the lane kernel's (`crate::simulator::lane_path`, timed), this is a rule: the network is a
/// chain of fused multiply-adds and loads, whose throughput grows with the vector width
/// (`cargo run --release --example policy_net_cpu`: on a 2-core AMD EPYC, 256 rows of the
/// shipped PPO's shape take 364 µs with AVX-512 and 547 µs with AVX2, while the lane kernel is
/// faster with AVX2 there). Every path gives the same bits.
pub fn net_path() -> SimdPath {
    static PATH: std::sync::OnceLock<SimdPath> = std::sync::OnceLock::new();
    *PATH.get_or_init(|| match simd_request() {
        Ok(Some(p)) => p.at_most(),
        _ => SimdPath::Avx512.at_most(),
    })
}

/// The activation of the hidden layers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Activation {
    /// tanh ([`math::tanh`]).
    Tanh,
    /// max(x, 0) (−0 and 0 give +0).
    Relu,
}

impl Activation {
    /// Every activation.
    pub const ALL: [Activation; 2] = [Activation::Tanh, Activation::Relu];
    /// Every name, in the order of [`Activation::ALL`].
    pub const NAMES: [&'static str; 2] = ["tanh", "relu"];

    /// Its name (`"tanh"`, `"relu"`).
    pub fn name(self) -> &'static str {
        match self {
            Activation::Tanh => "tanh",
            Activation::Relu => "relu",
        }
    }

    /// The activation named `name`.
    pub fn parse(name: &str) -> Result<Self, SimError> {
        crate::error::parse_named("activation", "activation", name, &Self::ALL, Self::name)
    }

    #[inline(always)]
    fn apply<const W: usize>(self, x: V<W>) -> V<W> {
        match self {
            Activation::Tanh => math::tanh(x),
            Activation::Relu => x.gt(V::splat(0.0)).select(x, V::splat(0.0)),
        }
    }
}

/// How the last layer's output becomes the action.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Head {
    /// PPO: the output rounded to float32 and clipped to [−1, 1].
    Clip,
    /// SAC: tanh of the output, rounded to float32, then −1 + (0.5 (a + 1)) · 2 in float32.
    TanhSquash,
}

impl Head {
    /// Every head.
    pub const ALL: [Head; 2] = [Head::Clip, Head::TanhSquash];
    /// Every name, in the order of [`Head::ALL`].
    pub const NAMES: [&'static str; 2] = ["clip", "tanh_squash"];

    /// Its name (`"clip"`, `"tanh_squash"`).
    pub fn name(self) -> &'static str {
        match self {
            Head::Clip => "clip",
            Head::TanhSquash => "tanh_squash",
        }
    }

    /// The head named `name`.
    pub fn parse(name: &str) -> Result<Self, SimError> {
        crate::error::parse_named("head", "head", name, &Self::ALL, Self::name)
    }
}

/// One dense layer as torch stores it: `weight` (n_out × n_in, row-major) and `bias` (n_out).
#[derive(Clone, Debug, PartialEq)]
pub struct LayerWeights {
    /// Inputs.
    pub n_in: usize,
    /// Outputs.
    pub n_out: usize,
    /// W_jk at j · n_in + k.
    pub weight: Vec<f32>,
    /// b_j.
    pub bias: Vec<f32>,
}

/// Output neurons per block: a multiple of every path's lane count times its accumulators.
const BLOCK: usize = 32;

/// A layer ready for the kernel: Wᵀ in `f64`, n_in rows of `pad` neurons (zeros past n_out).
#[derive(Clone, Debug)]
struct Dense {
    n_in: usize,
    n_out: usize,
    pad: usize,
    wt: Vec<f64>,
    bias: Vec<f64>,
}

/// A checked network ([`PolicyNet::new`]), immutable; [`PolicyNet::forward`] acts on rows.
#[derive(Clone, Debug)]
pub struct PolicyNet {
    obs_dim: usize,
    mask: Option<Vec<f64>>,
    layers: Vec<Dense>,
    activation: Activation,
    head: Head,
    width: usize,
}

fn finite(what: &str, i: usize, v: &[f32]) -> Result<(), SimError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(k) => Err(SimError::invalid(
            format!("layers[{i}].{what}"),
            format!("must be finite, got {} at index {k}", v[k]),
        )),
    }
}

/// `Ok` if layer `i` takes the `n_prev` outputs of the layer before, is 1 to [`MAX_WIDTH`]
/// wide, has the buffers of its shape and finite weights and biases.
fn check_layer(i: usize, l: &LayerWeights, n_prev: usize) -> Result<(), SimError> {
    if l.n_in != n_prev {
        return Err(SimError::invalid(
            format!("layers[{i}]"),
            format!("takes {} inputs, the layer before gives {n_prev}", l.n_in),
        ));
    }
    if !(1..=MAX_WIDTH).contains(&l.n_out) {
        return Err(SimError::invalid(
            format!("layers[{i}]"),
            format!("expected 1 to {MAX_WIDTH} outputs, got {}", l.n_out),
        ));
    }
    if l.weight.len() != l.n_out * l.n_in || l.bias.len() != l.n_out {
        return Err(SimError::invalid(
            format!("layers[{i}]"),
            format!(
                "a {}×{} layer needs {} weights and {} biases, got {} and {}",
                l.n_out,
                l.n_in,
                l.n_out * l.n_in,
                l.n_out,
                l.weight.len(),
                l.bias.len()
            ),
        ));
    }
    finite("weight", i, &l.weight)?;
    finite("bias", i, &l.bias)?;
    Ok(())
}

/// `Ok` if the input mask has one 0/1 entry per input.
fn check_mask(m: &[f32], obs_dim: usize) -> Result<(), SimError> {
    if m.len() != obs_dim {
        return Err(SimError::invalid(
            "mask",
            format!("expected {obs_dim} entries, got {}", m.len()),
        ));
    }
    if let Some(k) = m.iter().position(|&x| x != 0.0 && x != 1.0) {
        return Err(SimError::invalid(
            "mask",
            format!("entries must be 0 or 1, got {} at index {k}", m[k]),
        ));
    }
    Ok(())
}

impl Dense {
    /// The layer `l` in the kernel's form: Wᵀ column-padded to a multiple of the block, in f64.
    fn of(l: &LayerWeights) -> Self {
        let pad = l.n_out.div_ceil(BLOCK) * BLOCK;
        let mut wt = vec![0.0; l.n_in * pad];
        for j in 0..l.n_out {
            for k in 0..l.n_in {
                wt[k * pad + j] = f64::from(l.weight[j * l.n_in + k]);
            }
        }
        let mut bias = vec![0.0; pad];
        for (b, &x) in bias.iter_mut().zip(&l.bias) {
            *b = f64::from(x);
        }
        Dense {
            n_in: l.n_in,
            n_out: l.n_out,
            pad,
            wt,
            bias,
        }
    }
}

impl PolicyNet {
    /// The network of `layers` (hidden layers then the output layer) on inputs of `obs_dim`
    /// entries, with the actor's input `mask` (0/1 per input) if any. Refused, before anything
    /// is built, unless 1 ≤ `obs_dim` ≤ [`MAX_INPUT_DIM`], there are 1 to
    /// [`MAX_HIDDEN_LAYERS`] + 1 layers, each 1 to [`MAX_WIDTH`] wide, whose shapes chain
    /// (`layers[0].n_in == obs_dim`, `layers[i].n_in == layers[i − 1].n_out`) and match their
    /// buffers, with every weight and bias finite.
    pub fn new(
        obs_dim: usize,
        layers: Vec<LayerWeights>,
        mask: Option<Vec<f32>>,
        activation: Activation,
        head: Head,
    ) -> Result<Self, SimError> {
        if !(1..=MAX_INPUT_DIM).contains(&obs_dim) {
            return Err(SimError::invalid(
                "obs_dim",
                format!("expected 1 to {MAX_INPUT_DIM}, got {obs_dim}"),
            ));
        }
        if layers.is_empty() || layers.len() > MAX_HIDDEN_LAYERS + 1 {
            return Err(SimError::invalid(
                "layers",
                format!(
                    "expected 1 to {} layers (hidden and output), got {}",
                    MAX_HIDDEN_LAYERS + 1,
                    layers.len()
                ),
            ));
        }
        let mut n_prev = obs_dim;
        for (i, l) in layers.iter().enumerate() {
            check_layer(i, l, n_prev)?;
            n_prev = l.n_out;
        }
        if let Some(m) = &mask {
            check_mask(m, obs_dim)?;
        }
        let dense: Vec<Dense> = layers.iter().map(Dense::of).collect();
        let width = dense
            .iter()
            .map(|d| d.pad)
            .max()
            .unwrap_or(BLOCK)
            .max(obs_dim);
        Ok(PolicyNet {
            obs_dim,
            mask: mask.map(|m| m.into_iter().map(f64::from).collect()),
            layers: dense,
            activation,
            head,
            width,
        })
    }

    /// Inputs per row.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action entries per row.
    pub fn action_dim(&self) -> usize {
        self.layers.last().map_or(0, |l| l.n_out)
    }

    /// The hidden layers' widths.
    pub fn hidden(&self) -> Vec<usize> {
        self.layers[..self.layers.len() - 1]
            .iter()
            .map(|l| l.n_out)
            .collect()
    }

    /// The hidden layers' activation.
    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// The head.
    pub fn head(&self) -> Head {
        self.head
    }

    /// Whether the input is masked (the asymmetric actor-critic's actor).
    pub fn masked(&self) -> bool {
        self.mask.is_some()
    }

    /// The actions of the rows of `obs` (row-major, `obs_dim` entries per row) into `out`
    /// ([`PolicyNet::action_dim`] per row), on [`net_path`]. Refused (nothing written) unless
    /// the lengths fit and every input is finite.
    pub fn forward(&self, obs: &[f32], out: &mut [f32]) -> Result<(), SimError> {
        self.forward_with(net_path(), obs, out)
    }

    /// [`PolicyNet::forward`] on a given path (the best available one at or below it).
    pub fn forward_with(
        &self,
        path: SimdPath,
        obs: &[f32],
        out: &mut [f32],
    ) -> Result<(), SimError> {
        self.run(path, obs, Out::Actions(out))
    }

    /// The last layer's outputs y before the head, in `f64` (what the action is rounded from):
    /// the check that every path computes the same sums, bit for bit, before a rounding to
    /// float32 could hide a difference.
    pub fn forward_raw_with(
        &self,
        path: SimdPath,
        obs: &[f32],
        out: &mut [f64],
    ) -> Result<(), SimError> {
        self.run(path, obs, Out::Raw(out))
    }

    fn run(&self, path: SimdPath, obs: &[f32], out: Out<'_>) -> Result<(), SimError> {
        let (d, a) = (self.obs_dim, self.action_dim());
        if obs.len() % d != 0 || out.len() != obs.len() / d * a {
            return Err(SimError::invalid(
                "obs",
                format!(
                    "expected rows of {d} inputs and {a} actions per row, got {} inputs and \
                     room for {} actions",
                    obs.len(),
                    out.len()
                ),
            ));
        }
        if let Some(k) = obs.iter().position(|x| !x.is_finite()) {
            return Err(SimError::invalid(
                "obs",
                format!(
                    "must be finite, got {} at row {}, column {}",
                    obs[k],
                    k / d,
                    k % d
                ),
            ));
        }
        match path.at_most() {
            // SAFETY (both arms): `at_most` returns only a path whose features pulp found on this CPU.
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => unsafe { isa::forward_v4(self, obs, out) },
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => unsafe { isa::forward_v3(self, obs, out) },
            _ => forward(
                self,
                obs,
                out,
                4,
                |l, a, x, y| dense::<Lanes<1>, 4, 4>(Lanes, l, a, x, y),
                |l, a, x, y| dense::<Lanes<1>, 1, 8>(Lanes, l, a, x, y),
            ),
        }
        Ok(())
    }
}

/// The vector operations a layer needs: `W` lanes of `f64`, a fused multiply-add.
trait Fma: Copy {
    /// One vector.
    type Vec: Copy;
    /// Lanes.
    const W: usize;
    /// The `W` values at `p`.
    ///
    /// # Safety
    /// `p .. p + W` must be inside one allocation of initialised `f64`.
    unsafe fn load(self, p: *const f64) -> Self::Vec;
    /// Every lane `x`.
    fn splat(self, x: f64) -> Self::Vec;
    /// a · b + c with one rounding per lane.
    fn mul_add(self, a: Self::Vec, b: Self::Vec, c: Self::Vec) -> Self::Vec;
    /// The lanes of `v`, written to `out[lane · stride]`.
    fn store(self, v: Self::Vec, out: &mut [f64], stride: usize);
}

/// The crate's lane vectors [`V`] (the scalar path: `W` = 1).
#[derive(Clone, Copy)]
struct Lanes<const W: usize>;

#[inline(always)]
fn store_lanes<const W: usize>(o: V<W>, out: &mut [f64], stride: usize) {
    for (lane, &x) in o.0.iter().enumerate() {
        out[lane * stride] = x;
    }
}

impl<const W: usize> Fma for Lanes<W> {
    type Vec = V<W>;
    const W: usize = W;
    #[inline(always)]
    unsafe fn load(self, p: *const f64) -> V<W> {
        // SAFETY: the caller's contract.
        V(unsafe { std::ptr::read_unaligned(p.cast::<[f64; W]>()) })
    }
    #[inline(always)]
    fn splat(self, x: f64) -> V<W> {
        V::splat(x)
    }
    #[inline(always)]
    fn mul_add(self, a: V<W>, b: V<W>, c: V<W>) -> V<W> {
        a.mul_add(b, c)
    }
    #[inline(always)]
    fn store(self, v: V<W>, out: &mut [f64], stride: usize) {
        store_lanes(v, out, stride)
    }
}

/// The kernels compiled for x86-64-v3 and x86-64-v4 (pulp's `V3` and `V4` feature sets), with
/// pulp's explicit vectors (the fused multiply-add of `f64::mul_add`, lane by lane).
#[cfg(target_arch = "x86_64")]
mod isa {
    use super::{dense, forward, store_lanes, Fma, Lanes, Out, PolicyNet, V};
    use pulp::x86::{V3, V4};
    use pulp::{f64x4, f64x8};

    impl Fma for V3 {
        type Vec = f64x4;
        const W: usize = 4;
        #[inline(always)]
        unsafe fn load(self, p: *const f64) -> f64x4 {
            // SAFETY: the caller's contract.
            pulp::cast(unsafe { std::ptr::read_unaligned(p.cast::<[f64; 4]>()) })
        }
        #[inline(always)]
        fn splat(self, x: f64) -> f64x4 {
            self.splat_f64x4(x)
        }
        #[inline(always)]
        fn mul_add(self, a: f64x4, b: f64x4, c: f64x4) -> f64x4 {
            self.mul_add_f64x4(a, b, c)
        }
        #[inline(always)]
        fn store(self, v: f64x4, out: &mut [f64], stride: usize) {
            store_lanes(V::<4>(pulp::cast(v)), out, stride)
        }
    }

    impl Fma for V4 {
        type Vec = f64x8;
        const W: usize = 8;
        #[inline(always)]
        unsafe fn load(self, p: *const f64) -> f64x8 {
            // SAFETY: the caller's contract.
            pulp::cast(unsafe { std::ptr::read_unaligned(p.cast::<[f64; 8]>()) })
        }
        #[inline(always)]
        fn splat(self, x: f64) -> f64x8 {
            self.splat_f64x8(x)
        }
        #[inline(always)]
        fn mul_add(self, a: f64x8, b: f64x8, c: f64x8) -> f64x8 {
            self.mul_add_f64x8(a, b, c)
        }
        #[inline(always)]
        fn store(self, v: f64x8, out: &mut [f64], stride: usize) {
            store_lanes(V::<8>(pulp::cast(v)), out, stride)
        }
    }

    #[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c")]
    pub(super) fn forward_v3(net: &PolicyNet, obs: &[f32], out: Out<'_>) {
        match V3::try_new() {
            Some(s) => forward(
                net,
                obs,
                out,
                4,
                |l, a, x, y| dense::<V3, 4, 2>(s, l, a, x, y),
                |l, a, x, y| dense::<V3, 1, 4>(s, l, a, x, y),
            ),
            None => forward(
                net,
                obs,
                out,
                4,
                |l, a, x, y| dense::<Lanes<1>, 4, 4>(Lanes, l, a, x, y),
                |l, a, x, y| dense::<Lanes<1>, 1, 8>(Lanes, l, a, x, y),
            ),
        }
    }

    #[target_feature(
        enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c,avx512f,avx512dq,avx512bw,avx512cd,avx512vl"
    )]
    pub(super) fn forward_v4(net: &PolicyNet, obs: &[f32], out: Out<'_>) {
        match V4::try_new() {
            Some(s) => forward(
                net,
                obs,
                out,
                8,
                |l, a, x, y| dense::<V4, 8, 2>(s, l, a, x, y),
                |l, a, x, y| dense::<V4, 1, 4>(s, l, a, x, y),
            ),
            None => forward(
                net,
                obs,
                out,
                4,
                |l, a, x, y| dense::<Lanes<1>, 4, 4>(Lanes, l, a, x, y),
                |l, a, x, y| dense::<Lanes<1>, 1, 8>(Lanes, l, a, x, y),
            ),
        }
    }
}

/// One layer on a block of rows: (layer, activation, input, output).
type LayerFn<'a> = dyn Fn(&Dense, Option<Activation>, &[f64], &mut [f64]) + 'a;

/// Every row of `obs` through the network: blocks of `r` rows through `block`, the last rows one
/// by one through `one`.
#[inline(always)]
fn forward<B, O>(net: &PolicyNet, obs: &[f32], mut out: Out<'_>, r: usize, block: B, one: O)
where
    B: Fn(&Dense, Option<Activation>, &[f64], &mut [f64]),
    O: Fn(&Dense, Option<Activation>, &[f64], &mut [f64]),
{
    let (d, a) = (net.obs_dim, net.action_dim());
    let rows = obs.len() / d;
    let mut h = vec![0.0f64; r * net.width];
    let mut g = vec![0.0f64; r * net.width];
    let mut r0 = 0;
    while r0 < rows {
        let (n, f): (usize, &LayerFn<'_>) = if rows - r0 >= r {
            (r, &block)
        } else {
            (1, &one)
        };
        rows_through(net, &obs[r0 * d..(r0 + n) * d], n, &mut h, &mut g, f);
        match &mut out {
            Out::Actions(o) => write_actions(net, &h, n, &mut o[r0 * a..(r0 + n) * a]),
            Out::Raw(o) => {
                for (r, row) in o[r0 * a..(r0 + n) * a].chunks_exact_mut(a).enumerate() {
                    for (j, v) in row.iter_mut().enumerate() {
                        *v = h[j * n + r];
                    }
                }
            }
        }
        r0 += n;
    }
}

/// `n` rows through every layer. The activations are stored input-major (entry k of row r at
/// k · n + r), so that a layer reads the `n` entries of input k together; the outputs end in
/// `h` in the same layout.
fn rows_through(
    net: &PolicyNet,
    obs: &[f32],
    n: usize,
    h: &mut Vec<f64>,
    g: &mut Vec<f64>,
    layer_fn: &LayerFn<'_>,
) {
    let d = net.obs_dim;
    for (r, row) in obs.chunks_exact(d).enumerate() {
        match &net.mask {
            Some(m) => {
                for (k, (&x, &mk)) in row.iter().zip(m).enumerate() {
                    h[k * n + r] = f64::from(x) * mk;
                }
            }
            None => {
                for (k, &x) in row.iter().enumerate() {
                    h[k * n + r] = f64::from(x);
                }
            }
        }
    }
    let last = net.layers.len() - 1;
    for (i, layer) in net.layers.iter().enumerate() {
        let act = if i < last { Some(net.activation) } else { None };
        layer_fn(layer, act, h, g);
        std::mem::swap(h, g);
    }
}

/// y = σ(W x + b) for `R` rows (input-major: x[k · R + r], y[j · R + r]), by blocks of
/// `NB · W` neurons; each neuron's sum runs k = 0, 1, … from its bias, one fused multiply-add
/// per term.
#[inline(always)]
fn dense<S: Fma, const R: usize, const NB: usize>(
    s: S,
    l: &Dense,
    act: Option<Activation>,
    x: &[f64],
    y: &mut [f64],
) {
    let step = NB * S::W;
    // What the unchecked reads below rely on (no bounds check, hence no panic path, inside the
    // loop: the accumulators then stay in registers).
    assert!(
        l.pad % step == 0
            && l.wt.len() == l.n_in * l.pad
            && l.bias.len() == l.pad
            && x.len() >= l.n_in * R
            && y.len() >= l.pad * R,
        "layer buffers"
    );
    let mut j0 = 0;
    while j0 < l.pad {
        // SAFETY: the assertion above.
        let acc = unsafe { block::<S, R, NB>(s, l, x, j0) };
        for (r, row) in acc.iter().enumerate() {
            for (v, a) in row.iter().enumerate() {
                s.store(*a, &mut y[(j0 + v * S::W) * R + r..], R);
            }
        }
        j0 += step;
    }
    if let Some(f) = act {
        activate(f, &mut y[..l.pad * R]);
    }
}

/// σ on every entry of `y` (a whole number of 8-lane vectors: pad is a multiple of 32), lane
/// vectors of the crate ([`V`]), so that the same bits come out at every width.
#[inline(always)]
fn activate(f: Activation, y: &mut [f64]) {
    for c in y.chunks_exact_mut(8) {
        let mut v = [0.0; 8];
        v.copy_from_slice(c);
        c.copy_from_slice(&f.apply(V(v)).0);
    }
}

/// The sums of neurons j0 .. j0 + NB · W of `R` rows (input-major x), returned by value so that
/// the accumulators live in registers.
///
/// # Safety
/// `j0 + NB · W ≤ pad`, `wt` and `bias` of the layer's size, `x.len() ≥ n_in · R`.
// Indexed loops of constant bounds: fully unrolled, the accumulators stay in registers.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
unsafe fn block<S: Fma, const R: usize, const NB: usize>(
    s: S,
    l: &Dense,
    x: &[f64],
    j0: usize,
) -> [[S::Vec; NB]; R] {
    let mut acc = [[s.splat(0.0); NB]; R];
    for row in acc.iter_mut() {
        for (v, a) in row.iter_mut().enumerate() {
            // SAFETY: j0 + (v + 1) W ≤ j0 + NB W ≤ pad = bias.len().
            *a = unsafe { s.load(l.bias.as_ptr().add(j0 + v * S::W)) };
        }
    }
    for k in 0..l.n_in {
        // SAFETY: k < n_in and j0 + NB W ≤ pad: the lanes read are inside wt (n_in · pad) and x
        // (≥ n_in · R).
        let wp = unsafe { l.wt.as_ptr().add(k * l.pad + j0) };
        let xp = unsafe { x.as_ptr().add(k * R) };
        let mut w = [s.splat(0.0); NB];
        for (v, wv) in w.iter_mut().enumerate() {
            // SAFETY: see above.
            *wv = unsafe { s.load(wp.add(v * S::W)) };
        }
        for r in 0..R {
            // SAFETY: see above.
            let xs = s.splat(unsafe { *xp.add(r) });
            for v in 0..NB {
                acc[r][v] = s.mul_add(xs, w[v], acc[r][v]);
            }
        }
    }
    acc
}

/// Where the rows' results go: the actions, or the last layer's outputs before the head.
enum Out<'a> {
    Actions(&'a mut [f32]),
    Raw(&'a mut [f64]),
}

impl Out<'_> {
    fn len(&self) -> usize {
        match self {
            Out::Actions(o) => o.len(),
            Out::Raw(o) => o.len(),
        }
    }
}

/// The head on the last layer's outputs (input-major: y[j · n + r]) of `n` rows.
fn write_actions(net: &PolicyNet, y: &[f64], n: usize, out: &mut [f32]) {
    let a = net.action_dim();
    for (r, o) in out.chunks_exact_mut(a).enumerate() {
        for (j, oj) in o.iter_mut().enumerate() {
            let v = y[j * n + r];
            *oj = match net.head {
                Head::Clip => (v as f32).clamp(-1.0, 1.0),
                Head::TanhSquash => {
                    let t = math::tanh(V([v])).0[0] as f32;
                    -1.0f32 + (0.5f32 * (t + 1.0f32)) * 2.0f32
                }
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layer(n_out: usize, n_in: usize, weight: Vec<f32>, bias: Vec<f32>) -> LayerWeights {
        LayerWeights {
            n_in,
            n_out,
            weight,
            bias,
        }
    }

    /// A 2 → 2 → 1 network worked by hand: h = tanh(W₁ x + b₁), y = W₂ h + b₂.
    #[test]
    fn a_tiny_network_computed_by_hand() {
        let l1 = layer(2, 2, vec![0.5, -1.0, 2.0, 0.25], vec![0.0, -0.5]);
        let l2 = layer(1, 2, vec![1.0, -2.0], vec![0.25]);
        let x = [1.0f32, 2.0];
        // W₁ x + b₁ = (0.5 − 2, 2 + 0.5 − 0.5) = (−1.5, 2)
        let h = [(-1.5f64).tanh(), 2.0f64.tanh()];
        let want = h[0] - 2.0 * h[1] + 0.25; // −2.5834… : clipped to −1 by the PPO head
        let net = PolicyNet::new(
            2,
            vec![l1.clone(), l2.clone()],
            None,
            Activation::Tanh,
            Head::Clip,
        )
        .unwrap();
        let mut out = [0.0f32];
        net.forward(&x, &mut out).unwrap();
        assert_eq!(out[0], -1.0);
        // without the clip (a bias that brings it into range): the value itself
        let l2b = layer(1, 2, vec![1.0, -2.0], vec![2.25]);
        let net =
            PolicyNet::new(2, vec![l1.clone(), l2b], None, Activation::Tanh, Head::Clip).unwrap();
        net.forward(&x, &mut out).unwrap();
        assert!(((out[0] as f64) - (want + 2.0)).abs() < 1e-7, "{}", out[0]);
        // relu: h = (0, 2), y = −4 + 0.25; the SAC head: tanh, then SB3's unscale
        let net = PolicyNet::new(
            2,
            vec![l1.clone(), l2],
            None,
            Activation::Relu,
            Head::TanhSquash,
        )
        .unwrap();
        net.forward(&x, &mut out).unwrap();
        let t = (-3.75f64).tanh() as f32;
        assert_eq!(out[0], -1.0 + 0.5 * (t + 1.0) * 2.0);
        // a mask that drops the second input: W₁ x + b₁ = (0.5, 2 − 0.5)
        let l2c = layer(1, 2, vec![1.0, 1.0], vec![0.0]);
        let net = PolicyNet::new(
            2,
            vec![l1, l2c],
            Some(vec![1.0, 0.0]),
            Activation::Tanh,
            Head::Clip,
        )
        .unwrap();
        net.forward(&x, &mut out).unwrap();
        let want = 0.5f64.tanh() + 1.5f64.tanh();
        assert_eq!(out[0], (want as f32).clamp(-1.0, 1.0));
    }

    /// A deterministic pseudo-random float in [−s, s].
    fn noise(i: usize, s: f32) -> f32 {
        let x = ((i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as f32 / (1u64 << 24) as f32;
        (2.0 * x - 1.0) * s
    }

    fn random_net(d: usize, hidden: &[usize], a: usize, act: Activation, head: Head) -> PolicyNet {
        let mut dims = vec![d];
        dims.extend_from_slice(hidden);
        dims.push(a);
        let mut seed = 0;
        let layers = dims
            .windows(2)
            .map(|w| {
                let (n_in, n_out) = (w[0], w[1]);
                let s = 1.5 / (n_in as f32).sqrt();
                let weight = (0..n_in * n_out).map(|i| noise(seed + i, s)).collect();
                seed += n_in * n_out;
                let bias = (0..n_out).map(|i| noise(seed + i, 0.3)).collect();
                seed += n_out;
                layer(n_out, n_in, weight, bias)
            })
            .collect();
        let mask = (d > 3).then(|| (0..d).map(|i| if i % 5 == 3 { 0.0 } else { 1.0 }).collect());
        PolicyNet::new(d, layers, mask, act, head).unwrap()
    }

    /// Every instruction set and every row blocking (1 row, blocks of 4 and the tail) gives the
    /// bits of the scalar path.
    #[test]
    fn every_path_gives_the_scalar_bits() {
        let cases = [
            (7, vec![5], 3, Activation::Tanh, Head::Clip),
            (124, vec![128, 128], 3, Activation::Tanh, Head::Clip),
            (37, vec![33, 65, 1], 3, Activation::Relu, Head::TanhSquash),
            (1, vec![1], 2, Activation::Tanh, Head::TanhSquash),
        ];
        for (d, hidden, a, act, head) in cases {
            let net = random_net(d, &hidden, a, act, head);
            for n in [1, 2, 3, 4, 5, 9, 33] {
                let obs: Vec<f32> = (0..n * d).map(|i| noise(7_000_003 + i, 3.0)).collect();
                let mut want = vec![0.0f32; n * a];
                net.forward_with(SimdPath::Scalar, &obs, &mut want).unwrap();
                // row by row: the same bits as in a batch
                for r in 0..n {
                    let mut one = vec![0.0f32; a];
                    net.forward_with(SimdPath::Scalar, &obs[r * d..(r + 1) * d], &mut one)
                        .unwrap();
                    assert_eq!(
                        bits(&one),
                        bits(&want[r * a..(r + 1) * a]),
                        "row {r} of {n}"
                    );
                }
                let mut raw = vec![0.0f64; n * a];
                net.forward_raw_with(SimdPath::Scalar, &obs, &mut raw)
                    .unwrap();
                for path in SimdPath::ALL.into_iter().filter(|p| p.available()) {
                    let mut got = vec![0.0f32; n * a];
                    net.forward_with(path, &obs, &mut got).unwrap();
                    assert_eq!(bits(&got), bits(&want), "{} d={d} n={n}", path.name());
                    // the f64 sums themselves, before the rounding to float32
                    let mut got = vec![0.0f64; n * a];
                    net.forward_raw_with(path, &obs, &mut got).unwrap();
                    let b64 = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                    assert_eq!(b64(&got), b64(&raw), "{} raw d={d} n={n}", path.name());
                }
                assert!(want.iter().all(|x| x.abs() <= 1.0));
            }
        }
    }

    fn bits(x: &[f32]) -> Vec<u32> {
        x.iter().map(|v| v.to_bits()).collect()
    }

    /// The f64 forward agrees with a plain f64 evaluation with std's tanh (the check of the
    /// kernel's indexing: any misplaced weight shows far above this bound).
    #[test]
    fn the_kernel_is_the_plain_forward() {
        let (d, hidden, a) = (19, vec![40, 23], 3);
        let net = random_net(d, &hidden, a, Activation::Tanh, Head::Clip);
        let n = 6;
        let obs: Vec<f32> = (0..n * d).map(|i| noise(99 + i, 2.0)).collect();
        let mut got = vec![0.0f32; n * a];
        net.forward(&obs, &mut got).unwrap();
        let mut raw = vec![0.0f64; n * a];
        net.forward_raw_with(net_path(), &obs, &mut raw).unwrap();
        for r in 0..n {
            let x = obs[r * d..(r + 1) * d]
                .iter()
                .zip(net.mask.as_ref().unwrap());
            let x: Vec<f64> = x.map(|(&x, &m)| f64::from(x) * m).collect();
            // the documented order: from the bias, k = 0, 1, …, one fused multiply-add each
            let (mut h, mut p) = (x.clone(), x);
            for (i, l) in net.layers.iter().enumerate() {
                let last = i + 1 == net.layers.len();
                let (mut y, mut q) = (vec![0.0; l.n_out], vec![0.0; l.n_out]);
                for j in 0..l.n_out {
                    let w = |k: usize| l.wt[k * l.pad + j];
                    y[j] = (0..l.n_in).fold(l.bias[j], |acc, k| h[k].mul_add(w(k), acc));
                    q[j] = l.bias[j] + (0..l.n_in).map(|k| w(k) * p[k]).sum::<f64>();
                    if !last {
                        y[j] = math::tanh(V([y[j]])).0[0];
                        q[j] = q[j].tanh();
                    }
                }
                (h, p) = (y, q);
            }
            for j in 0..a {
                // bit for bit the sums of the documented order …
                assert_eq!(
                    raw[r * a + j].to_bits(),
                    h[j].to_bits(),
                    "row {r}, action {j}"
                );
                // … and within rounding of a plain f64 evaluation with std's tanh
                let want = (p[j] as f32).clamp(-1.0, 1.0);
                let g = got[r * a + j];
                assert!((g - want).abs() <= 2e-7, "row {r}: {g} vs {want}");
            }
        }
    }

    #[test]
    fn bad_networks_are_refused() {
        let ok = || {
            vec![
                layer(2, 3, vec![0.1; 6], vec![0.0; 2]),
                layer(1, 2, vec![1.0; 2], vec![0.0]),
            ]
        };
        let new = |d, l, m| PolicyNet::new(d, l, m, Activation::Tanh, Head::Clip);
        assert!(new(3, ok(), None).is_ok());
        type Case = (usize, Vec<LayerWeights>, Option<Vec<f32>>, &'static str);
        let cases: Vec<Case> = vec![
            (4, ok(), None, "takes 3 inputs"),
            (0, ok(), None, "obs_dim"),
            (3, vec![], None, "layers"),
            (
                3,
                {
                    let mut l = ok();
                    l[0].weight[4] = f32::NAN;
                    l
                },
                None,
                "layers[0].weight",
            ),
            (
                3,
                {
                    let mut l = ok();
                    l[1].bias[0] = f32::INFINITY;
                    l
                },
                None,
                "layers[1].bias",
            ),
            (
                3,
                {
                    let mut l = ok();
                    l[1].n_in = 3;
                    l
                },
                None,
                "layers[1]",
            ),
            (
                3,
                {
                    let mut l = ok();
                    l[0].weight.pop();
                    l
                },
                None,
                "needs 6 weights",
            ),
            (3, ok(), Some(vec![1.0, 0.0]), "mask"),
            (3, ok(), Some(vec![1.0, 0.5, 0.0]), "0 or 1"),
        ];
        for (d, l, m, what) in cases {
            let e = new(d, l, m).unwrap_err().to_string();
            assert!(e.contains(what), "{e} lacks {what}");
        }
        let net = new(3, ok(), None).unwrap();
        let mut out = [0.0f32; 2];
        assert!(net.forward(&[0.0; 5], &mut out).is_err());
        let e = net
            .forward(&[0.0, 1.0, f32::NAN, 0.0, 0.0, 0.0], &mut out)
            .unwrap_err();
        assert!(e.to_string().contains("row 0, column 2"), "{e}");
        assert_eq!(out, [0.0, 0.0]);
    }
}
