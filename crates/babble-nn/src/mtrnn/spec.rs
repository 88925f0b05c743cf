//! The description of a multiple-timescale network (node groups, time constants, activations,
//! block connectivity) and its validation into the immutable [`MtrnnModel`].
//!
//! Two architectures share one description:
//!
//! * [`Architecture::Mtrnn`] (eq. 2.1-2.3): every group except PB integrates leakily,
//!   `u(t) = (1 - 1/tau) u(t-1) + (1/tau) (W [x(t-1), C(t-1)] + b)`, the IO output is
//!   `y(t) = act(u_IO(t))` (sigmoid, eq. 2.2) and context activations are `C(t) = act(u(t))`.
//! * [`Architecture::Smtrnn`] (eq. 2.9-2.12): only the context groups integrate; IO and variance
//!   nodes are read out from the *current* contexts, `o(t) = W_out C(t) + b_out`,
//!   `y = tanh(o_IO)` (eq. 2.11) and `v = v_min + exp(o_V)` (eq. 2.12 plus a floor, see
//!   [`MtrnnSpec::variance_floor`]).
//!
//! Parametric-bias (PB) nodes (§3.5.2) have an infinite time constant: `u(t) = u(0)` for the
//! whole sequence and nothing feeds them.
//!
//! Connectivity is a list of block edges `to <- from` between groups ([`Connection`]); a block
//! absent from the list is held at zero weight.
//!
//! ```
//! use babble_nn::mtrnn::MtrnnSpec;
//! let model = MtrnnSpec::ch2().validate().unwrap();
//! assert_eq!(model.n_io(), 24);
//! assert_eq!(model.n_nodes(), 94);
//! ```

use std::ops::Range;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::math;
use crate::matrix::Matrix;

/// An activation function of a node group.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// `1 / (1 + exp(-u))`, range (0, 1) (eq. 2.2).
    Sigmoid,
    /// `tanh(u)`, range (-1, 1) (eq. 2.10, 2.11).
    Tanh,
    /// `exp(u)` (variance nodes, eq. 2.12), range (0, inf).
    Exp,
}

impl Activation {
    /// `act(u)`.
    #[inline(always)]
    pub fn apply(self, u: f64) -> f64 {
        match self {
            Activation::Sigmoid => 1.0 / (1.0 + math::exp(-u)),
            Activation::Tanh => math::tanh(u),
            Activation::Exp => math::exp(u),
        }
    }

    /// `out = act(u)` element-wise (the match is outside the loop so that it vectorises), in
    /// blocks of 8 (`map_blocks`).
    #[inline(always)]
    pub fn apply_slice(self, u: &[f64], out: &mut [f64]) {
        match self {
            Activation::Sigmoid => map_blocks(u, out, |u| 1.0 / (1.0 + math::exp(-u))),
            Activation::Tanh => map_blocks(u, out, math::tanh),
            Activation::Exp => map_blocks(u, out, math::exp),
        }
    }

    /// [`Activation::apply_slice`] with the fused-multiply-add [`math::exp_fma`] and
    /// [`math::tanh_fma`], for the forward passes, which run in a SIMD context (outside one,
    /// `mul_add` is a library call); within an ulp or two of [`Activation::apply`].
    #[inline(always)]
    pub(crate) fn apply_slice_fma(self, u: &[f64], out: &mut [f64]) {
        match self {
            Activation::Sigmoid => map_blocks(u, out, |u| 1.0 / (1.0 + math::exp_fma(-u))),
            Activation::Tanh => map_blocks(u, out, math::tanh_fma),
            Activation::Exp => map_blocks(u, out, math::exp_fma),
        }
    }

    /// `act'(u)` written in terms of the output `a = act(u)`.
    #[inline(always)]
    pub fn derivative_from_output(self, a: f64) -> f64 {
        match self {
            Activation::Sigmoid => a * (1.0 - a),
            Activation::Tanh => 1.0 - a * a,
            Activation::Exp => a,
        }
    }

    /// `act^-1(a)`; only defined strictly inside [`Activation::range`].
    pub fn inverse(self, a: f64) -> f64 {
        match self {
            Activation::Sigmoid => math::ln(a / (1.0 - a)),
            Activation::Tanh => 0.5 * math::ln((1.0 + a) / (1.0 - a)),
            Activation::Exp => math::ln(a),
        }
    }

    /// The open output interval `(lo, hi)`.
    pub fn range(self) -> (f64, f64) {
        match self {
            Activation::Sigmoid => (0.0, 1.0),
            Activation::Tanh => (-1.0, 1.0),
            Activation::Exp => (0.0, f64::INFINITY),
        }
    }

    /// Whether `a` lies strictly inside the output range.
    pub fn contains(self, a: f64) -> bool {
        let (lo, hi) = self.range();
        a > lo && a < hi
    }
}

/// The role of a node group.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GroupKind {
    /// Input-output nodes: the sensorimotor state (eq. 2.1-2.3).
    Io,
    /// Variance nodes of the S-MTRNN, one per IO node (eq. 2.12).
    Variance,
    /// Fast context `Cf`; its initial internal state is `u(0) = 0`.
    FastContext,
    /// Slow context `Cs`; its initial state is learned per sequence (eq. 2.6).
    SlowContext,
    /// Extra context `Ce` (§3.2.2): feeds itself, IO, Cf and Cs; learned per-sequence `Ce(0)`.
    ExtraContext,
    /// Parametric bias (§3.5.2): constant over a sequence, learned per sequence.
    ParametricBias,
}

impl GroupKind {
    /// Whether the group is a context group (part of `C` in eq. 2.1).
    pub fn is_context(self) -> bool {
        !matches!(self, GroupKind::Io | GroupKind::Variance)
    }

    /// Whether the group has a per-sequence learned initial state.
    pub fn has_learned_init(self) -> bool {
        matches!(self, GroupKind::SlowContext | GroupKind::ExtraContext | GroupKind::ParametricBias)
    }
}

/// Which of the two network families a spec describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Architecture {
    /// MTRNN with squared error (eq. 2.1-2.4).
    Mtrnn,
    /// Stochastic MTRNN with variance nodes and Gaussian likelihood (eq. 2.9-2.16).
    Smtrnn,
}

/// One node group.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroupSpec {
    /// Name used by [`Connection`]s and parameter groups (e.g. `"cs"`).
    pub name: String,
    /// Role of the group.
    pub kind: GroupKind,
    /// Number of nodes (> 0).
    pub size: usize,
    /// Time constant `tau` in steps (>= 1), for groups that integrate (eq. 2.1). `None` for
    /// PB nodes (infinite time constant) and for the S-MTRNN's IO/variance read-outs, which
    /// eq. 2.9 computes without integration (Table 2.4 lists tau = 2 for IO, but eq. 2.9 does
    /// not use it; we follow the equation).
    pub tau: Option<f64>,
    /// Activation function.
    pub activation: Activation,
}

/// A block of weights `to <- from` (from group `from` into group `to`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Connection {
    /// Receiving group name.
    pub to: String,
    /// Sending group name.
    pub from: String,
}

impl Connection {
    fn new(to: &str, from: &str) -> Self {
        Self { to: to.into(), from: from.into() }
    }
}

/// The full description of a network; [`MtrnnSpec::validate`] turns it into an [`MtrnnModel`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MtrnnSpec {
    /// Network family.
    pub architecture: Architecture,
    /// Node groups; the IO group comes first (and the variance group second in an S-MTRNN).
    pub groups: Vec<GroupSpec>,
    /// Weight blocks `to <- from`; absent blocks are zero.
    pub connections: Vec<Connection>,
    /// Whether every integrating/read-out node has a learned bias. Eq. 2.1 prints none; the
    /// MTRNN of Yamashita and Tani \[61\] and eq. 2.9's source \[95\] have one. Default `true`.
    pub bias: bool,
    /// S-MTRNN variance floor `v_min` added to `exp(u)`: `v = v_min + exp(u_V)`. Keeps the
    /// likelihood (eq. 2.16) bounded when a dimension is fitted exactly, while leaving the
    /// gradient non-zero (a `max` would not). Unit: squared output units. Default `1e-4`
    /// (standard deviation 0.01, i.e. 0.5 % of the tanh range); the thesis gives no floor.
    /// Ignored by the MTRNN.
    pub variance_floor: f64,
}

fn group(name: &str, kind: GroupKind, size: usize, tau: Option<f64>, act: Activation) -> GroupSpec {
    GroupSpec { name: name.into(), kind, size, tau, activation: act }
}

/// The MTRNN connectivity of Tables 2.3/3.2: IO <- IO, Cf; Cf <- all; Cs <- Cs, Cf.
fn mtrnn_body_connections() -> Vec<Connection> {
    [("io", "io"), ("io", "cf"), ("cf", "io"), ("cf", "cf"), ("cf", "cs"), ("cs", "cf"), ("cs", "cs")]
        .iter()
        .map(|(t, f)| Connection::new(t, f))
        .collect()
}

impl MtrnnSpec {
    /// Table 2.3: IO 24 (7 angles, 7 velocities, 7 torques, 3 EE position) tau 2, Cf 50 tau 5,
    /// Cs 20 tau 70, all sigmoid.
    pub fn ch2() -> Self {
        use Activation::Sigmoid as S;
        Self {
            architecture: Architecture::Mtrnn,
            groups: vec![
                group("io", GroupKind::Io, 24, Some(2.0), S),
                group("cf", GroupKind::FastContext, 50, Some(5.0), S),
                group("cs", GroupKind::SlowContext, 20, Some(70.0), S),
            ],
            connections: mtrnn_body_connections(),
            bias: true,
            variance_floor: 1e-4,
        }
    }

    /// Table 2.4: S-MTRNN with IO 11 (3 + 3 + 3 + 2 EE), V 11, Cf 20 tau 5, Cs 2 tau 70, tanh
    /// contexts and outputs. IO feeds Cf only; Cf feeds all; Cs <- Cs, Cf (§2.5.2.2).
    pub fn ch2_smtrnn() -> Self {
        use Activation::Tanh as T;
        let connections =
            [("io", "cf"), ("v", "cf"), ("cf", "io"), ("cf", "cf"), ("cf", "cs"), ("cs", "cf"), ("cs", "cs")]
                .iter()
                .map(|(t, f)| Connection::new(t, f))
                .collect();
        Self {
            architecture: Architecture::Smtrnn,
            groups: vec![
                group("io", GroupKind::Io, 11, None, T),
                group("v", GroupKind::Variance, 11, None, Activation::Exp),
                group("cf", GroupKind::FastContext, 20, Some(5.0), T),
                group("cs", GroupKind::SlowContext, 2, Some(70.0), T),
            ],
            connections,
            bias: true,
            variance_floor: 1e-4,
        }
    }

    /// Table 3.2 without the extra context: IO 19 (3 joints, 15 image features, 1 grasp)
    /// tau 2, Cf 50 tau 5, Cs 5 tau 20 (the body model of §3.2.1).
    pub fn ch3_body() -> Self {
        let mut s = Self::ch2();
        s.groups[0].size = 19;
        s.groups[2].size = 5;
        s.groups[2].tau = Some(20.0);
        s
    }

    /// Table 3.2: the body model plus Ce 5, tau 20, connected one way (Ce feeds Ce, IO, Cf, Cs).
    pub fn ch3() -> Self {
        Self::ch3_body().with_extra_context(5, 20.0)
    }

    /// The §3.5.2 baseline: the body model plus 5 PB nodes (size taken equal to Ce, the thesis
    /// does not give it) feeding IO, Cf and Cs.
    pub fn ch3_pb() -> Self {
        Self::ch3_body().with_parametric_bias(5)
    }

    /// A preset by name: `ch2`, `ch2-smtrnn`, `ch3`, `ch3-body`, `ch3-pb`.
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "ch2" => Ok(Self::ch2()),
            "ch2-smtrnn" => Ok(Self::ch2_smtrnn()),
            "ch3" => Ok(Self::ch3()),
            "ch3-body" => Ok(Self::ch3_body()),
            "ch3-pb" => Ok(Self::ch3_pb()),
            other => Err(Error::InvalidParameter {
                field: "preset".into(),
                reason: format!("unknown preset `{other}` (ch2, ch2-smtrnn, ch3, ch3-body, ch3-pb)"),
            }),
        }
    }

    /// The same network with `n` IO nodes (and, in an S-MTRNN, `n` variance nodes): one per
    /// data channel of an arm other than the thesis's (e.g. 3n + 3 for an n-joint URDF arm).
    pub fn with_io(mut self, n: usize) -> Self {
        for g in &mut self.groups {
            if matches!(g.kind, GroupKind::Io | GroupKind::Variance) {
                g.size = n;
            }
        }
        self
    }

    /// Adds an extra-context group `ce` (§3.2.2) feeding itself and every body group.
    pub fn with_extra_context(mut self, size: usize, tau: f64) -> Self {
        let act = self.context_activation();
        self.groups.push(group("ce", GroupKind::ExtraContext, size, Some(tau), act));
        self.connect_from_all_body("ce");
        self.connections.push(Connection::new("ce", "ce"));
        self
    }

    /// Adds a PB group `pb` (§3.5.2) feeding every body group; nothing feeds it.
    pub fn with_parametric_bias(mut self, size: usize) -> Self {
        let act = self.context_activation();
        self.groups.push(group("pb", GroupKind::ParametricBias, size, None, act));
        self.connect_from_all_body("pb");
        self
    }

    fn context_activation(&self) -> Activation {
        match self.architecture {
            Architecture::Mtrnn => Activation::Sigmoid,
            Architecture::Smtrnn => Activation::Tanh,
        }
    }

    /// Adds `to <- from` for every integrating body group (IO in an MTRNN, Cf, Cs).
    fn connect_from_all_body(&mut self, from: &str) {
        let targets: Vec<String> = self
            .groups
            .iter()
            .filter(|g| matches!(g.kind, GroupKind::FastContext | GroupKind::SlowContext))
            .map(|g| g.name.clone())
            .chain((self.architecture == Architecture::Mtrnn).then(|| self.groups[0].name.clone()))
            .collect();
        for t in targets {
            self.connections.push(Connection::new(&t, from));
        }
    }

    /// Checks the spec and builds the immutable model.
    pub fn validate(&self) -> Result<MtrnnModel> {
        check_groups(self)?;
        if !(self.variance_floor >= 0.0 && self.variance_floor.is_finite()) {
            return Err(invalid(
                "variance_floor",
                format!("must be finite and >= 0, got {}", self.variance_floor),
            ));
        }
        MtrnnModel::build(self.clone())
    }
}

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::InvalidParameter { field: field.into(), reason: reason.into() }
}

fn check_groups(spec: &MtrnnSpec) -> Result<()> {
    if spec.groups.is_empty() {
        return Err(invalid("groups", "no groups"));
    }
    for (i, g) in spec.groups.iter().enumerate() {
        check_group(spec.architecture, i, g)?;
        if spec.groups[..i].iter().any(|h| h.name == g.name) {
            return Err(invalid(format!("groups[{i}].name"), format!("duplicate name `{}`", g.name)));
        }
    }
    if spec.groups[0].kind != GroupKind::Io {
        return Err(invalid("groups[0].kind", "the first group must be the IO group"));
    }
    let count = |k| spec.groups.iter().filter(|g| g.kind == k).count();
    if count(GroupKind::Io) != 1 {
        return Err(invalid("groups", format!("expected 1 IO group, got {}", count(GroupKind::Io))));
    }
    check_variance_group(spec, count(GroupKind::Variance))
}

fn check_variance_group(spec: &MtrnnSpec, n_var: usize) -> Result<()> {
    match spec.architecture {
        Architecture::Mtrnn if n_var > 0 => {
            Err(invalid("groups", format!("an MTRNN has no variance group, got {n_var}")))
        }
        Architecture::Smtrnn => {
            let ok = n_var == 1 && spec.groups.get(1).is_some_and(|g| g.kind == GroupKind::Variance);
            if !ok {
                return Err(invalid("groups[1]", "an S-MTRNN needs exactly one variance group, second"));
            }
            let (io, v) = (spec.groups[0].size, spec.groups[1].size);
            if io != v {
                return Err(invalid("groups[1].size", format!("expected {io} (the IO size), got {v}")));
            }
            Ok(())
        }
        Architecture::Mtrnn => Ok(()),
    }
}

fn check_group(arch: Architecture, i: usize, g: &GroupSpec) -> Result<()> {
    let field = |f: &str| format!("groups[{i}].{f} ({})", g.name);
    if g.size == 0 {
        return Err(invalid(field("size"), "a group of size 0"));
    }
    let integrates = match g.kind {
        GroupKind::ParametricBias => false,
        GroupKind::Io | GroupKind::Variance => arch == Architecture::Mtrnn,
        _ => true,
    };
    match (integrates, g.tau) {
        (true, None) => return Err(invalid(field("tau"), "this group needs a time constant")),
        (true, Some(t)) if !(t >= 1.0 && t.is_finite()) => {
            return Err(invalid(field("tau"), format!("must be finite and >= 1 step, got {t}")));
        }
        (false, Some(t)) => {
            return Err(invalid(field("tau"), format!("must be absent for this group, got {t}")));
        }
        _ => {}
    }
    let act_ok = match g.kind {
        GroupKind::Variance => g.activation == Activation::Exp,
        _ => g.activation != Activation::Exp,
    };
    if !act_ok {
        return Err(invalid(field("activation"), format!("{:?} not allowed here", g.activation)));
    }
    Ok(())
}

/// A context group's place in the validated model.
#[derive(Clone, Debug)]
pub struct ContextGroup {
    /// Index into [`MtrnnSpec::groups`].
    pub group: usize,
    /// Group kind.
    pub kind: GroupKind,
    /// Activation.
    pub activation: Activation,
    /// Columns of this group inside the context vector `C` (0-based, without IO).
    pub ctx: Range<usize>,
    /// Rows of this group in the integrating layer (`None` for PB).
    pub rec: Option<Range<usize>>,
    /// Columns in a row of [`crate::mtrnn::MtrnnParams::init`] (`None` for Cf).
    pub init: Option<Range<usize>>,
}

/// A validated, immutable network description with every index precomputed.
#[derive(Clone, Debug)]
pub struct MtrnnModel {
    spec: MtrnnSpec,
    n_io: usize,
    n_ctx: usize,
    n_rec: usize,
    n_init: usize,
    contexts: Vec<ContextGroup>,
    /// Per integrating row: `1 / tau`.
    pub(crate) inv_tau: Vec<f64>,
    /// Per integrating row: `1 - 1 / tau`.
    pub(crate) leak: Vec<f64>,
    /// Group index of each integrating row.
    pub(crate) rec_group: Vec<usize>,
    /// Group index of each input column (`[x, C]`).
    pub(crate) in_group: Vec<usize>,
    /// Group index of each read-out row (S-MTRNN: IO then V).
    pub(crate) out_group: Vec<usize>,
    /// 0/1 connectivity of `W_rec` (`n_rec x n_in`).
    pub(crate) mask_rec: Matrix,
    /// 0/1 connectivity of `W_out` (`n_out x n_ctx`).
    pub(crate) mask_out: Matrix,
}

impl MtrnnModel {
    fn build(spec: MtrnnSpec) -> Result<Self> {
        let n_io = spec.groups[0].size;
        let mut m = Self {
            n_io,
            n_ctx: 0,
            n_rec: 0,
            n_init: 0,
            contexts: Vec::new(),
            inv_tau: Vec::new(),
            leak: Vec::new(),
            rec_group: Vec::new(),
            in_group: vec![0; n_io],
            out_group: Vec::new(),
            mask_rec: Matrix::default(),
            mask_out: Matrix::default(),
            spec,
        };
        m.lay_out_rows();
        m.build_masks()?;
        m.check_reaches_outputs()?;
        Ok(m)
    }

    fn push_rec_rows(&mut self, gi: usize) -> Range<usize> {
        let g = &self.spec.groups[gi];
        let tau = g.tau.unwrap_or(1.0);
        let start = self.n_rec;
        for _ in 0..g.size {
            self.inv_tau.push(1.0 / tau);
            self.leak.push(1.0 - 1.0 / tau);
            self.rec_group.push(gi);
        }
        self.n_rec += g.size;
        start..self.n_rec
    }

    fn lay_out_rows(&mut self) {
        if self.is_mtrnn() {
            self.push_rec_rows(0);
        } else {
            self.out_group = [0, 1].iter().flat_map(|&g| vec![g; self.spec.groups[g].size]).collect();
        }
        for gi in 0..self.spec.groups.len() {
            let g = self.spec.groups[gi].clone();
            if !g.kind.is_context() {
                continue;
            }
            let rec = (g.kind != GroupKind::ParametricBias).then(|| self.push_rec_rows(gi));
            let ctx = self.n_ctx..self.n_ctx + g.size;
            self.n_ctx += g.size;
            self.in_group.extend(std::iter::repeat_n(gi, g.size));
            let init = g.kind.has_learned_init().then(|| {
                self.n_init += g.size;
                self.n_init - g.size..self.n_init
            });
            self.contexts.push(ContextGroup {
                group: gi,
                kind: g.kind,
                activation: g.activation,
                ctx,
                rec,
                init,
            });
        }
    }

    fn group_index(&self, name: &str, field: &str) -> Result<usize> {
        self.spec
            .groups
            .iter()
            .position(|g| g.name == name)
            .ok_or_else(|| invalid(field, format!("no group named `{name}`")))
    }

    fn build_masks(&mut self) -> Result<()> {
        let n_in = self.n_in();
        self.mask_rec = Matrix::zeros(self.n_rec, n_in);
        self.mask_out = Matrix::zeros(self.out_group.len(), self.n_ctx);
        for (k, c) in self.spec.connections.clone().iter().enumerate() {
            let to = self.group_index(&c.to, &format!("connections[{k}].to"))?;
            let from = self.group_index(&c.from, &format!("connections[{k}].from"))?;
            self.set_block(k, to, from)?;
        }
        Ok(())
    }

    fn set_block(&mut self, k: usize, to: usize, from: usize) -> Result<()> {
        let (tk, fk) = (self.spec.groups[to].kind, self.spec.groups[from].kind);
        let field =
            format!("connections[{k}] ({} <- {})", self.spec.groups[to].name, self.spec.groups[from].name);
        let readout = !self.is_mtrnn() && !tk.is_context();
        if tk == GroupKind::ParametricBias {
            return Err(invalid(field, "nothing may feed PB nodes (infinite time constant)"));
        }
        if fk == GroupKind::Variance || (readout && !fk.is_context()) {
            return Err(invalid(field, "variance nodes feed nothing; read-outs take contexts only"));
        }
        let (mask, rows, cols) = if readout {
            (&mut self.mask_out, &self.out_group, &self.in_group[self.n_io..])
        } else {
            (&mut self.mask_rec, &self.rec_group, &self.in_group[..])
        };
        for (r, _) in rows.iter().enumerate().filter(|(_, g)| **g == to) {
            for (c, _) in cols.iter().enumerate().filter(|(_, g)| **g == from) {
                mask[(r, c)] = 1.0;
            }
        }
        Ok(())
    }

    /// Every output group must receive weights and every context group must reach the outputs.
    fn check_reaches_outputs(&self) -> Result<()> {
        let n = self.spec.groups.len();
        let mut feeds = vec![vec![false; n]; n]; // feeds[from][to]
        for c in &self.spec.connections {
            let (t, f) = (self.group_index(&c.to, "connections")?, self.group_index(&c.from, "connections")?);
            feeds[f][t] = true;
        }
        let outputs: Vec<usize> = (0..n).filter(|&g| !self.spec.groups[g].kind.is_context()).collect();
        for &o in &outputs {
            let fed = (0..n).any(|f| feeds[f][o] && self.spec.groups[f].kind.is_context());
            let fed = fed || (self.is_mtrnn() && feeds[o][o]);
            if !fed {
                let name = &self.spec.groups[o].name;
                return Err(invalid("connections", format!("output group `{name}` receives no connection")));
            }
        }
        for c in &self.contexts {
            if !reaches(&feeds, c.group, &outputs) {
                let name = &self.spec.groups[c.group].name;
                return Err(invalid("connections", format!("group `{name}` does not reach the outputs")));
            }
        }
        Ok(())
    }

    /// The spec this model was built from.
    pub fn spec(&self) -> &MtrnnSpec {
        &self.spec
    }
    /// Whether this is an [`Architecture::Mtrnn`].
    pub fn is_mtrnn(&self) -> bool {
        self.spec.architecture == Architecture::Mtrnn
    }
    /// Number of IO nodes (data width).
    pub fn n_io(&self) -> usize {
        self.n_io
    }
    /// Number of context nodes (all context groups, PB included).
    pub fn n_ctx(&self) -> usize {
        self.n_ctx
    }
    /// Width of the layer input `[x, C]`.
    pub fn n_in(&self) -> usize {
        self.n_io + self.n_ctx
    }
    /// Number of integrating nodes (rows of `W_rec`).
    pub fn n_rec(&self) -> usize {
        self.n_rec
    }
    /// Number of read-out nodes (rows of `W_out`; 0 for an MTRNN).
    pub fn n_out(&self) -> usize {
        self.out_group.len()
    }
    /// Width of a per-sequence initial-state row (learned groups Cs, Ce, PB).
    pub fn n_init(&self) -> usize {
        self.n_init
    }
    /// Total number of nodes, variance nodes included.
    pub fn n_nodes(&self) -> usize {
        self.spec.groups.iter().map(|g| g.size).sum()
    }
    /// The context groups in `C` order.
    pub fn contexts(&self) -> &[ContextGroup] {
        &self.contexts
    }
    /// Output activation of the IO group.
    pub fn io_activation(&self) -> Activation {
        self.spec.groups[0].activation
    }
    /// Index of the group named `name`.
    pub fn group_by_name(&self, name: &str) -> Result<usize> {
        self.group_index(name, "group")
    }
    /// The 0/1 connectivity masks of `W_rec` (`n_rec x n_in`) and `W_out` (`n_out x n_ctx`).
    pub fn connectivity(&self) -> (&Matrix, &Matrix) {
        (&self.mask_rec, &self.mask_out)
    }
    /// Number of trainable weights and biases actually connected (excluding initial states).
    pub fn n_weights(&self) -> usize {
        let count = |m: &Matrix| m.as_slice().iter().filter(|&&v| v != 0.0).count();
        let biases = if self.spec.bias { self.n_rec + self.n_out() } else { 0 };
        count(&self.mask_rec) + count(&self.mask_out) + biases
    }
}

fn reaches(feeds: &[Vec<bool>], start: usize, targets: &[usize]) -> bool {
    let mut seen = vec![false; feeds.len()];
    let mut stack = vec![start];
    while let Some(g) = stack.pop() {
        if targets.contains(&g) {
            return true;
        }
        if std::mem::replace(&mut seen[g], true) {
            continue;
        }
        stack.extend((0..feeds.len()).filter(|&t| feeds[g][t] && !seen[t]));
    }
    false
}

/// `out[i] = f(u[i])` over `min(u.len(), out.len())` values in blocks of 8, the last one
/// zero-padded: in a SIMD context each block is one vector evaluation of `f`, where a plain
/// loop leaves the tail of a short row (S-MTRNN groups of 20, 11 or 2 nodes) to scalar code
/// that costs as much as the vectors. Each value is `f` of its input, whatever the blocking.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops inline into the SIMD context; zip folds do not
#[allow(clippy::manual_memcpy)] // a slice copy of variable length is a library call
fn map_blocks(u: &[f64], out: &mut [f64], f: impl Fn(f64) -> f64) {
    let n = out.len().min(u.len());
    let (u, out) = (&u[..n], &mut out[..n]);
    let mut s = 0;
    while s + 8 <= n {
        let mut block = [0.0; 8];
        block.copy_from_slice(&u[s..s + 8]);
        for l in 0..8 {
            block[l] = f(block[l]);
        }
        out[s..s + 8].copy_from_slice(&block);
        s += 8;
    }
    if s < n {
        // Element copies: at most 7, where a slice copy would call memcpy.
        let mut block = [0.0; 8];
        for l in 0..n - s {
            block[l] = u[s + l];
        }
        for l in 0..8 {
            block[l] = f(block[l]);
        }
        for l in 0..n - s {
            out[s + l] = block[l];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_have_the_table_sizes() {
        // Table 2.3: 24 + 50 + 20; Table 2.4: 11 + 11 + 20 + 2; Table 3.2: 19 + 50 + 5 + 5.
        assert_eq!(MtrnnSpec::ch2().validate().unwrap().n_nodes(), 94);
        assert_eq!(MtrnnSpec::ch2_smtrnn().validate().unwrap().n_nodes(), 44);
        let ch3 = MtrnnSpec::ch3().validate().unwrap();
        assert_eq!((ch3.n_nodes(), ch3.n_init()), (79, 10));
    }

    #[test]
    fn extra_context_is_fed_only_by_itself() {
        let m = MtrnnSpec::ch3().validate().unwrap();
        let ce = m.contexts().iter().find(|c| c.kind == GroupKind::ExtraContext).unwrap();
        let rows = ce.rec.clone().unwrap();
        for r in rows {
            for c in 0..m.n_in() {
                let from_ce = (m.n_io() + ce.ctx.start..m.n_io() + ce.ctx.end).contains(&c);
                assert_eq!(m.mask_rec[(r, c)] == 1.0, from_ce, "row {r} col {c}");
            }
        }
    }

    #[test]
    fn non_positive_tau_is_refused_with_the_number() {
        let mut s = MtrnnSpec::ch2();
        s.groups[2].tau = Some(0.0);
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("groups[2].tau") && e.contains("got 0"), "{e}");
    }

    #[test]
    fn empty_group_is_refused() {
        let mut s = MtrnnSpec::ch2();
        s.groups[1].size = 0;
        assert!(s.validate().unwrap_err().to_string().contains("groups[1].size"));
    }

    #[test]
    fn disconnected_outputs_are_refused() {
        let mut s = MtrnnSpec::ch2();
        s.connections.retain(|c| c.to != "io");
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("output group `io`"), "{e}");
        let mut s = MtrnnSpec::ch2();
        s.connections.retain(|c| !(c.from == "cs" && c.to == "cf"));
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("`cs` does not reach"), "{e}");
    }
}
