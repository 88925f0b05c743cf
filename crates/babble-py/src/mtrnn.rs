//! `babble.Mtrnn`: an MTRNN or S-MTRNN body model trained on numpy arrays.
//!
//! Values are physical (rad, rad/s, N m, m, ...); each channel is mapped affinely from
//! `[min, max]` to the network's `[0.1, 0.9]` by the model's scaling (the `scaling.json` of
//! the CLI), given to `fit` or, by default, the data's own per-channel range.

use std::path::{Path, PathBuf};

use babble_lab::dataset::{Channel, Scaling, SequenceSet};
use babble_lab::training::{Flow, TrainedModel, TrainingConfig, TrainingLog, train};
use babble_nn::matrix::Matrix;
use babble_nn::mtrnn::{
    self, InferenceConfig, InitialState, MtrnnParams, MtrnnSpec, Products, Sequence, infer_initial_state,
};
use babble_nn::optim::Method;
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{lab_error, value_error};

/// An MTRNN (or S-MTRNN) body model: its architecture, its training settings and, once fitted
/// or loaded, its weights and scaling.
///
/// `Mtrnn.preset("ch2")` is Table 2.3 (Cf 50 nodes tau 5, Cs 20 nodes tau 70, sigmoid); its IO
/// group gets one node per data channel at `fit`, so the preset learns any arm's channels.
#[pyclass(module = "babble")]
#[derive(Debug, Clone)]
pub struct Mtrnn {
    /// The architecture (the IO size is set from the data at `fit`).
    spec: MtrnnSpec,
    /// Trained weights, scaling and architecture, once fitted or loaded.
    trained: Option<TrainedModel>,
    /// Physical first row of each fitted sequence (the default `x(0)` of `generate`).
    first_rows: Vec<Vec<f64>>,
}

/// The `(N, T, D)` float array `data` as row-major values and its shape.
fn array3(data: &PyReadonlyArrayDyn<'_, f64>) -> PyResult<(Vec<f64>, [usize; 3])> {
    let shape = data.shape();
    let &[n, t, d] = shape else {
        return Err(value_error(format!("data: `data` should be N x T x D, has shape {shape:?}")));
    };
    Ok((data.as_array().iter().copied().collect(), [n, t, d]))
}

/// A 1-D float array or sequence of length `n`, named `what` in errors.
fn vector(values: Option<Vec<f64>>, n: usize, what: &str) -> PyResult<Option<Vec<f64>>> {
    match values {
        Some(v) if v.len() != n => Err(value_error(format!("{what}: expected {n} values, got {}", v.len()))),
        other => Ok(other),
    }
}

/// The data's per-channel range over its valid steps, widened by ±0.5 where it is a single
/// value (choice: a constant channel still gets a non-empty range).
fn data_range(data: &[f64], [_, t, d]: [usize; 3], lengths: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (mut lo, mut hi) = (vec![f64::INFINITY; d], vec![f64::NEG_INFINITY; d]);
    for (block, &len) in data.chunks_exact(t * d).zip(lengths) {
        let valid = (len.max(0.0) as usize).min(t) * d;
        for (k, v) in block[..valid].iter().enumerate() {
            lo[k % d] = lo[k % d].min(*v);
            hi[k % d] = hi[k % d].max(*v);
        }
    }
    for (l, h) in lo.iter_mut().zip(hi.iter_mut()) {
        if l.is_finite() && h.is_finite() && *h - *l < 1e-12 {
            (*l, *h) = (*l - 0.5, *h + 0.5);
        }
    }
    (lo, hi)
}

/// The physical rows `rows` (`steps x d`, row-major) of a generated network output.
fn unscale(scaling: &Scaling, mut rows: Vec<f64>) -> Vec<f64> {
    scaling.unscale_rows(&mut rows);
    rows
}

fn matrix_to_py<'py>(py: Python<'py>, m: &Matrix) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (r, c) = m.shape();
    Ok(Array2::from_shape_vec((r, c), m.as_slice().to_vec()).map_err(value_error)?.into_pyarray(py))
}

impl Mtrnn {
    fn trained(&self) -> PyResult<&TrainedModel> {
        self.trained
            .as_ref()
            .ok_or_else(|| value_error("this model has no weights yet: call fit() or Mtrnn.load()"))
    }

    /// `x(0)` of a generation: `first` (physical) scaled, or the first row of fitted sequence
    /// `sequence`.
    fn first_input(&self, first: Option<Vec<f64>>, sequence: usize) -> PyResult<Vec<f64>> {
        let t = self.trained()?;
        let d = t.scaling.dims();
        let row = match vector(first, d, "first")? {
            Some(row) => row,
            None => self.first_rows.get(sequence).cloned().ok_or_else(|| {
                value_error(format!(
                    "first: give the physical state at t = 0 ({d} values): this model holds no fitted sequence {sequence}"
                ))
            })?,
        };
        Ok(row.iter().enumerate().map(|(c, x)| t.scaling.scale_value(c, *x)).collect())
    }

    /// Closed-loop generation from `first` and sequence `sequence`'s initial state (or `code`).
    fn run_generation(
        &self,
        steps: usize,
        sequence: usize,
        first: Option<Vec<f64>>,
        code: Option<Vec<f64>>,
    ) -> PyResult<mtrnn::Generated> {
        let t = self.trained()?;
        let x0 = self.first_input(first, sequence)?;
        let init = match &code {
            Some(c) => InitialState::Code(c),
            None => InitialState::Sequence(sequence),
        };
        mtrnn::generate(&t.model, &t.params, init, &x0, steps).map_err(value_error)
    }
}

#[pymethods]
impl Mtrnn {
    /// A preset architecture by name: `ch2` (Table 2.3), `ch2-smtrnn` (Table 2.4), `ch3`,
    /// `ch3-body`, `ch3-pb` (Table 3.2).
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        let spec = MtrnnSpec::preset(name).map_err(value_error)?;
        spec.validate().map_err(value_error)?;
        Ok(Self { spec, trained: None, first_rows: Vec::new() })
    }

    /// An architecture from its JSON spec (the format of the CLI's `model.json`, whose IO size
    /// `fit` replaces by the data's channel count).
    #[staticmethod]
    fn from_spec(json: &str) -> PyResult<Self> {
        let spec: MtrnnSpec = serde_json::from_str(json).map_err(|e| value_error(format!("spec: {e}")))?;
        spec.validate().map_err(value_error)?;
        Ok(Self { spec, trained: None, first_rows: Vec::new() })
    }

    /// Reads a model saved by `save` or by `babble train` (its `model/` folder).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let trained = TrainedModel::load(&path).map_err(lab_error)?;
        Ok(Self { spec: trained.model.spec().clone(), trained: Some(trained), first_rows: Vec::new() })
    }

    /// Writes `model.safetensors`, `model.json` and `scaling.json` into folder `path`, as
    /// `babble train` does.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.trained()?.save(&path).map_err(lab_error)
    }

    /// Trains fresh weights on `data`, an `(N, T, D)` float64 array of physical values, by
    /// BPTT on the closed-loop error (eq. 2.4-2.6), through the same function and defaults as
    /// `babble train`: the same data, scaling and arguments give the same weights.
    ///
    /// - `lengths`: valid steps of each sequence (default: all `T`); rows past a length are
    ///   ignored;
    /// - `iterations`: iteration cap (default 1000, choice; the CLI's is 160,000);
    /// - `optimizer`: `"gd"` (default, eq. 2.5) or `"adam"`; `lr`: learning rate of weights and
    ///   initial states (default: the CLI's, 1e-4);
    /// - `seed`: seed of the initial weights and states (default 0, as the CLI);
    /// - `target_mse`: stop below this error per value (default 1e-4);
    /// - `log_every`: record the curve (and call `progress(iteration, mse)`) every this many
    ///   iterations (default 100);
    /// - `products`: `"f32"` (default; a single sequence stays `f64`), `"f32-single"` (a single
    ///   sequence in `f32` too) or `"f64"` matrix products;
    /// - `channel_min`, `channel_max`: the physical range of each channel mapped to
    ///   [0.1, 0.9] (default: the data's own range, ±0.5 for a constant channel (choice));
    ///   `channel_names` (default `c0`, `c1`, ...).
    ///
    /// Returns `{"iterations", "mse", "reached_target", "curve"}` (`curve`: (K, 2) array of
    /// iteration and MSE). An exception raised by `progress` (or Ctrl-C) stops training and is
    /// raised here; the weights are then not replaced.
    #[pyo3(signature = (data, lengths=None, iterations=1000, optimizer="gd", lr=None, seed=None,
        target_mse=None, log_every=None, products=None, channel_min=None, channel_max=None,
        channel_names=None, progress=None))]
    #[allow(clippy::too_many_arguments)]
    fn fit<'py>(
        &mut self,
        py: Python<'py>,
        data: PyReadonlyArrayDyn<'py, f64>,
        lengths: Option<Vec<f64>>,
        iterations: usize,
        optimizer: &str,
        lr: Option<f64>,
        seed: Option<u64>,
        target_mse: Option<f64>,
        log_every: Option<usize>,
        products: Option<&str>,
        channel_min: Option<Vec<f64>>,
        channel_max: Option<Vec<f64>>,
        channel_names: Option<Vec<String>>,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (values, shape) = array3(&data)?;
        let [n, t, d] = shape;
        let lengths = vector(lengths, n, "lengths")?.unwrap_or_else(|| vec![t as f64; n]);
        let (lo, hi) = data_range(&values, shape, &lengths);
        let lo = vector(channel_min, d, "channel_min")?.unwrap_or(lo);
        let hi = vector(channel_max, d, "channel_max")?.unwrap_or(hi);
        let names = match channel_names {
            Some(v) if v.len() != d => {
                return Err(value_error(format!("channel_names: expected {d} names, got {}", v.len())));
            }
            Some(v) => v,
            None => (0..d).map(|c| format!("c{c}")).collect(),
        };
        let origin = Path::new("data");
        let channels = names.into_iter().zip(lo.into_iter().zip(hi)).map(|(name, (min, max))| Channel {
            name,
            min,
            max,
        });
        let scaling = Scaling::new(channels.collect(), origin).map_err(lab_error)?;
        let set = SequenceSet::from_array(origin, &values, shape, &lengths, scaling).map_err(lab_error)?;
        let overrides = TrainOverrides { iterations, optimizer, lr, seed, target_mse, log_every, products };
        let config = overrides.config()?;
        let model = self.spec.clone().with_io(d).validate().map_err(value_error)?;
        let params = MtrnnParams::random(&model, n, &config.init);
        let start = TrainedModel { model, params, scaling: set.scaling.clone() };
        let mut stopped_by: Option<PyErr> = None;
        let result = py.detach(|| {
            train(start, &set, &config, None, |it, mse| {
                let call = Python::attach(|py| -> PyResult<()> {
                    py.check_signals()?;
                    if let Some(cb) = &progress {
                        cb.call1(py, (it, mse))?;
                    }
                    Ok(())
                });
                match call {
                    Ok(()) => Flow::Continue,
                    Err(e) => {
                        stopped_by = Some(e);
                        Flow::Stop
                    }
                }
            })
        });
        if let Some(e) = stopped_by {
            return Err(e);
        }
        let (trained, log) = result.map_err(lab_error)?;
        self.first_rows = set.sequences.iter().map(|s| s.values[..d].to_vec()).collect();
        self.spec = trained.model.spec().clone();
        self.trained = Some(trained);
        log_dict(py, &log)
    }

    /// Closed-loop generation (eq. 2.3, `x(t+1) = y(t)`) of `steps` rows, physical units:
    /// row 0 is `first` (default: the first row of fitted sequence `sequence`), rows `t >= 1`
    /// the network's predictions, from sequence `sequence`'s learned initial state or from
    /// `code` (an initial state returned by `infer_initial_state`). `scaled=True` returns the
    /// network's own [0.1, 0.9] values instead. Returns a (steps, D) array.
    #[pyo3(signature = (steps, sequence=0, first=None, code=None, scaled=false))]
    fn generate<'py>(
        &self,
        py: Python<'py>,
        steps: usize,
        sequence: usize,
        first: Option<Vec<f64>>,
        code: Option<Vec<f64>>,
        scaled: bool,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let g = py.detach(|| self.run_generation(steps, sequence, first, code))?;
        let t = self.trained()?;
        let rows = if scaled {
            g.outputs.as_slice().to_vec()
        } else {
            unscale(&t.scaling, g.outputs.as_slice().to_vec())
        };
        Ok(Array2::from_shape_vec((steps, t.scaling.dims()), rows).map_err(value_error)?.into_pyarray(py))
    }

    /// The S-MTRNN's predicted variance `v(t)` (eq. 2.12) along the same closed-loop generation
    /// as `generate` (same arguments), in the network's scaled units; row 0 is 0. Returns a
    /// (steps, D) array; an MTRNN predicts none (`ValueError`).
    #[pyo3(signature = (steps, sequence=0, first=None, code=None))]
    fn variance<'py>(
        &self,
        py: Python<'py>,
        steps: usize,
        sequence: usize,
        first: Option<Vec<f64>>,
        code: Option<Vec<f64>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let g = py.detach(|| self.run_generation(steps, sequence, first, code))?;
        let v = g.variances.ok_or_else(|| {
            value_error("an MTRNN predicts no variance: use an S-MTRNN (preset `ch2-smtrnn`)")
        })?;
        matrix_to_py(py, &v)
    }

    /// Initial-state inference (eq. 3.4): with the weights fixed, the `u(0)` of the learned
    /// context groups whose closed-loop motion from `target[0]` best fits `target` (a (T, D)
    /// physical array) at rows `steps` (default: all) on channels `dims` (default: all), by
    /// `iterations` (default 300) Adam steps from each trained sequence's state. Returns
    /// `{"code", "loss", "start", "outputs"}` (`start`: the trained sequence whose state it
    /// started from; `outputs`: the (T, D) physical motion from `code`; pass
    /// `code` to `generate` for more).
    #[pyo3(signature = (target, steps=None, dims=None, iterations=300))]
    fn infer_initial_state<'py>(
        &self,
        py: Python<'py>,
        target: PyReadonlyArrayDyn<'py, f64>,
        steps: Option<Vec<usize>>,
        dims: Option<Vec<usize>>,
        iterations: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let t = self.trained()?;
        let d = t.scaling.dims();
        let shape = target.shape().to_vec();
        if shape.len() != 2 || shape[1] != d || shape[0] < 2 {
            return Err(value_error(format!("target: expected a (T >= 2, {d}) array, got shape {shape:?}")));
        }
        let mut rows: Vec<f64> = target.as_array().iter().copied().collect();
        if rows.iter().any(|v| !v.is_finite()) {
            return Err(value_error("target: holds a value that is not finite"));
        }
        t.scaling.scale_rows(&mut rows);
        let len = shape[0];
        let targets = Matrix::from_vec(len, d, rows).ok_or_else(|| value_error("target: bad shape"))?;
        let steps = steps.unwrap_or_else(|| (1..len).collect());
        let dims = dims.unwrap_or_else(|| (0..d).collect());
        if let Some(bad) = dims.iter().find(|&&c| c >= d) {
            return Err(value_error(format!("dims: channel {bad} but the model has {d}")));
        }
        let seq = Sequence::scored_at(targets, 0, &steps, &dims);
        let config = InferenceConfig { iterations, ..InferenceConfig::default() };
        let inferred =
            py.detach(|| infer_initial_state(&t.model, &t.params, &seq, &config)).map_err(value_error)?;
        let out = PyDict::new(py);
        out.set_item("code", Array1::from(inferred.code).into_pyarray(py))?;
        out.set_item("loss", inferred.loss)?;
        out.set_item("start", inferred.start)?;
        let outputs = unscale(&t.scaling, inferred.outputs.as_slice().to_vec());
        out.set_item(
            "outputs",
            Array2::from_shape_vec((len, d), outputs).map_err(value_error)?.into_pyarray(py),
        )?;
        Ok(out)
    }

    /// The parameters as arrays: `w_rec` (n_rec, n_in; input `[x, C]`, masked blocks 0),
    /// `b_rec` (n_rec), `w_out` (n_out, n_ctx; S-MTRNN only), `b_out`, `init` (one learned
    /// `u(0)` row per fitted sequence).
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = &self.trained()?.params;
        let out = PyDict::new(py);
        out.set_item("w_rec", matrix_to_py(py, &p.w_rec)?)?;
        out.set_item("b_rec", PyArray1::from_slice(py, &p.b_rec))?;
        out.set_item("w_out", matrix_to_py(py, &p.w_out)?)?;
        out.set_item("b_out", PyArray1::from_slice(py, &p.b_out))?;
        out.set_item("init", matrix_to_py(py, &p.init)?)?;
        Ok(out)
    }

    /// The architecture as JSON (groups with sizes, time constants and activations; the
    /// connected blocks), the `model.json` of the CLI without the weights.
    #[getter]
    fn spec(&self) -> PyResult<String> {
        serde_json::to_string(&self.spec).map_err(value_error)
    }

    /// The channels: `{"names", "min", "max"}` (physical values mapped to 0.1 and 0.9).
    #[getter]
    fn scaling<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.trained()?.scaling;
        let out = PyDict::new(py);
        out.set_item("names", s.channels.iter().map(|c| c.name.clone()).collect::<Vec<_>>())?;
        out.set_item("min", PyArray1::from_iter(py, s.channels.iter().map(|c| c.min)))?;
        out.set_item("max", PyArray1::from_iter(py, s.channels.iter().map(|c| c.max)))?;
        Ok(out)
    }

    fn __repr__(&self) -> String {
        let groups: Vec<String> = self.spec.groups.iter().map(|g| format!("{} {}", g.name, g.size)).collect();
        let state = if self.trained.is_some() { "trained" } else { "untrained" };
        format!("Mtrnn({:?}: {}; {state})", self.spec.architecture, groups.join(", "))
    }
}

/// What `Mtrnn.fit`'s keyword arguments change in the library's [`TrainingConfig`] (as `babble
/// train`'s flags do).
#[derive(Debug, Clone, Copy)]
struct TrainOverrides<'a> {
    iterations: usize,
    optimizer: &'a str,
    lr: Option<f64>,
    seed: Option<u64>,
    target_mse: Option<f64>,
    log_every: Option<usize>,
    products: Option<&'a str>,
}

impl TrainOverrides<'_> {
    /// The training config: the library's defaults with these overrides, validated.
    fn config(&self) -> PyResult<TrainingConfig> {
        let &Self { iterations, optimizer, lr, seed, target_mse, log_every, products } = self;
        let mut c = TrainingConfig { max_iterations: iterations, ..TrainingConfig::default() };
        c.optimiser.method = match optimizer {
            "gd" => Method::GradientDescent,
            "adam" => Method::ADAM,
            other => return Err(value_error(format!("optimizer: unknown optimizer `{other}` (gd, adam)"))),
        };
        if let Some(lr) = lr {
            c.optimiser.learning_rate = lr;
            c.optimiser.init_learning_rate = lr;
        }
        if let Some(s) = seed {
            c.init.seed = s;
        }
        if let Some(m) = target_mse {
            c.target_mse = m;
        }
        if let Some(e) = log_every {
            c.log_every = e;
        }
        if let Some(p) = products {
            c.products = p.parse::<Products>().map_err(value_error)?;
        }
        c.validate("fit").map_err(value_error)?;
        Ok(c)
    }
}

fn log_dict<'py>(py: Python<'py>, log: &TrainingLog) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("iterations", log.iterations)?;
    out.set_item("mse", log.mse)?;
    out.set_item("reached_target", log.reached_target)?;
    let flat: Vec<f64> = log.curve.iter().flat_map(|&(i, m)| [i as f64, m]).collect();
    out.set_item(
        "curve",
        Array2::from_shape_vec((log.curve.len(), 2), flat).map_err(value_error)?.into_pyarray(py),
    )?;
    Ok(out)
}
