//! `babble.Autoencoder`: the deep autoencoder of chapter 3 (Table 3.1) that turns 32 x 24 camera
//! images into 15 image features, trained by Hessian-free optimisation (§3.2.1.1) or Adam, as
//! `babble features train` / `encode`.

use std::path::PathBuf;

use babble_lab::tabletop::image_rows;
use babble_lab::toolbody::artefacts::AeTrainer;
use babble_nn::autoencoder::first_order::AdamParams;
use babble_nn::autoencoder::hessian_free::HfParams;
use babble_nn::autoencoder::{self as ae, AutoencoderConfig, Control, Loss};
use babble_nn::matrix::{Matrix, Parallelism};
use numpy::ndarray::{Array2, ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{lab_error, value_error};

/// A deep autoencoder of images: design, weights and (once fitted) the scaling of its features.
#[pyclass(module = "babble")]
#[derive(Debug, Clone)]
pub struct Autoencoder {
    net: ae::Autoencoder,
}

impl Autoencoder {
    /// `images` (..., H, W) as rows of pixels, with the leading dimensions.
    fn rows(&self, images: &PyReadonlyArrayDyn<'_, f64>) -> PyResult<(Matrix, Vec<usize>)> {
        let c = self.net.config();
        let values = images.as_array().iter().copied().collect();
        image_rows(values, images.shape(), c.image_width, c.image_height, "images")
            .map_err(|e| lab_error(e.into()))
    }

    /// Rows of `m` as an array of shape `lead + tail`.
    fn shaped<'py>(
        py: Python<'py>,
        m: Matrix,
        lead: &[usize],
        tail: &[usize],
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let shape: Vec<usize> = lead.iter().chain(tail).copied().collect();
        Ok(ArrayD::from_shape_vec(IxDyn(&shape), m.as_slice().to_vec())
            .map_err(value_error)?
            .into_pyarray(py))
    }

    fn image_shape_tail(&self) -> [usize; 2] {
        let c = self.net.config();
        [c.image_height, c.image_width]
    }
}

#[pymethods]
impl Autoencoder {
    /// A new autoencoder with sparse random weights (Martens 2010 §5). Defaults are Table 3.1:
    /// `layers` 768-500-250-100-50-25-15-25-50-100-250-500-768 (an odd count, first and last
    /// `image_width * image_height`, the middle one the features), 32 x 24 images,
    /// cross-entropy `loss` (or "squared_error"), 15 `init_connections` per unit, `seed` 1.
    #[new]
    #[pyo3(signature = (layers=None, image_width=32, image_height=24, loss="cross_entropy", init_connections=15, seed=1))]
    fn new(
        layers: Option<Vec<usize>>,
        image_width: usize,
        image_height: usize,
        loss: &str,
        init_connections: usize,
        seed: u64,
    ) -> PyResult<Self> {
        let loss = match loss {
            "cross_entropy" => Loss::CrossEntropy,
            "squared_error" => Loss::SquaredError,
            other => {
                return Err(value_error(format!(
                    "loss: unknown loss `{other}` (cross_entropy, squared_error)"
                )));
            }
        };
        let defaults = AutoencoderConfig::default();
        let config = AutoencoderConfig {
            layers: layers.unwrap_or(defaults.layers),
            image_width,
            image_height,
            loss,
            init_connections,
            seed,
        };
        let net = ae::Autoencoder::new(config).map_err(|e| lab_error(e.into()))?;
        Ok(Self { net })
    }

    /// Loads a model folder written by `save` or by `babble features train --out DIR`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Ok(Self { net: ae::Autoencoder::load(&path).map_err(|e| lab_error(e.into()))? })
    }

    /// Writes the model folder (the files `babble features encode --model DIR` reads).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.net.save(&path).map_err(|e| lab_error(e.into()))
    }

    /// Layer widths, input to output.
    #[getter]
    fn layers(&self) -> Vec<usize> {
        self.net.config().layers.clone()
    }

    /// Number of image features (the code layer's width).
    #[getter]
    fn n_features(&self) -> usize {
        self.net.config().features()
    }

    /// `(height, width)` of the images it takes.
    #[getter]
    fn image_shape(&self) -> (usize, usize) {
        let [h, w] = self.image_shape_tail();
        (h, w)
    }

    /// Trains on `images` (float64, shape (..., H, W), values in [0, 1]; e.g. the dataset's
    /// (N, T, H, W)) as `babble features train`: `optimizer` "hf" (Hessian-free, the thesis's,
    /// default) or "adam", `max_iterations` (HF outer iterations, default 200) or `epochs`
    /// (Adam, default its config's), `report_every` (Adam steps between reports, default its
    /// config's 50; HF reports every iteration), `time_limit` seconds (None: no limit), `threads`
    /// (default 1). `progress(iteration, loss)` is called at every report; an exception from it stops
    /// training and is raised. Then fits the feature scaling to [0.1, 0.9] on `images`.
    /// Returns a dict: `iterations`, `elapsed_s`, `outcome` ("completed" or "stopped"),
    /// `loss` (the curve, (reports, 2): iteration, loss) and `reconstruction_mse`.
    #[pyo3(signature = (images, optimizer="hf", max_iterations=None, epochs=None, report_every=None, time_limit=None, threads=1, progress=None))]
    #[allow(clippy::too_many_arguments)] // Python keyword arguments
    fn fit<'py>(
        &mut self,
        py: Python<'py>,
        images: PyReadonlyArrayDyn<'py, f64>,
        optimizer: &str,
        max_iterations: Option<usize>,
        epochs: Option<usize>,
        report_every: Option<usize>,
        time_limit: Option<f64>,
        threads: usize,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (images, _) = self.rows(&images)?;
        let trainer = match optimizer {
            "hf" => {
                let mut p = HfParams { threads, ..HfParams::default() };
                if let Some(n) = max_iterations {
                    p.max_iterations = n;
                }
                p.check().map_err(|e| lab_error(e.into()))?;
                AeTrainer::HessianFree(p)
            }
            "adam" => {
                let mut p = AdamParams { threads, ..AdamParams::default() };
                if let Some(n) = epochs {
                    p.epochs = n;
                }
                if let Some(n) = report_every {
                    p.report_every = n;
                }
                p.check().map_err(|e| lab_error(e.into()))?;
                AeTrainer::Adam(p)
            }
            other => return Err(value_error(format!("optimizer: unknown optimizer `{other}` (hf, adam)"))),
        };
        if let Some(t) = time_limit.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return Err(value_error(format!("time_limit: must be a positive number of seconds, got {t}")));
        }
        self.net.set_parallelism(Parallelism::Threads(threads.max(1)));
        let mut stopped_by: Option<PyErr> = None;
        let net = &mut self.net;
        let report = py.detach(|| {
            trainer.fit(net, &images, |p, _| {
                let call = Python::attach(|py| -> PyResult<()> {
                    py.check_signals()?;
                    if let Some(cb) = &progress {
                        cb.call1(py, (p.iteration, p.loss))?;
                    }
                    Ok(())
                });
                if let Err(e) = call {
                    stopped_by = Some(e);
                    return Control::Stop;
                }
                match time_limit {
                    Some(t) if p.elapsed_s >= t => Control::Stop,
                    _ => Control::Continue,
                }
            })
        });
        if let Some(e) = stopped_by {
            return Err(e);
        }
        let report = report.map_err(lab_error)?;
        let mse = py
            .detach(|| -> babble_nn::Result<f64> {
                self.net.fit_scaling(&images)?;
                self.net.reconstruction_mse(&images)
            })
            .map_err(|e| lab_error(e.into()))?;
        let out = PyDict::new(py);
        out.set_item("iterations", report.iterations)?;
        out.set_item("elapsed_s", report.elapsed_s)?;
        let outcome = match report.outcome {
            ae::Outcome::Completed => "completed",
            ae::Outcome::Stopped => "stopped",
        };
        out.set_item("outcome", outcome)?;
        let curve: Vec<f64> = report.history.iter().flat_map(|p| [p.iteration as f64, p.loss]).collect();
        let curve = Array2::from_shape_vec((report.history.len(), 2), curve).map_err(value_error)?;
        out.set_item("loss", curve.into_pyarray(py))?;
        out.set_item("reconstruction_mse", mse)?;
        Ok(out)
    }

    /// The image features of `images` (..., H, W): with `scaled` (default) scaled to
    /// [0.1, 0.9] by the scaling `fit` made (as `babble features encode`'s `features`), else
    /// the raw code-layer activations. Shape (..., n_features).
    #[pyo3(signature = (images, scaled=true))]
    fn encode<'py>(
        &self,
        py: Python<'py>,
        images: PyReadonlyArrayDyn<'py, f64>,
        scaled: bool,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (rows, lead) = self.rows(&images)?;
        let codes = py
            .detach(|| if scaled { self.net.features(&rows) } else { self.net.encode(&rows) })
            .map_err(|e| lab_error(e.into()))?;
        Self::shaped(py, codes, &lead, &[self.n_features()])
    }

    /// Images (..., H, W) decoded from `features` (..., n_features): scaled ones (default, as
    /// `encode` returns them) or raw codes.
    #[pyo3(signature = (features, scaled=true))]
    fn decode<'py>(
        &self,
        py: Python<'py>,
        features: PyReadonlyArrayDyn<'py, f64>,
        scaled: bool,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let shape = features.shape().to_vec();
        let k = self.n_features();
        if shape.last() != Some(&k) {
            return Err(value_error(format!("features: last dimension must be {k}, shape is {shape:?}")));
        }
        let lead = &shape[..shape.len() - 1];
        let n = lead.iter().product();
        let codes = Matrix::from_vec(n, k, features.as_array().iter().copied().collect())
            .ok_or_else(|| value_error(format!("features: shape {shape:?}")))?;
        let images = py
            .detach(|| if scaled { self.net.images_from_features(&codes) } else { self.net.decode(&codes) })
            .map_err(|e| lab_error(e.into()))?;
        Self::shaped(py, images, lead, &self.image_shape_tail())
    }

    /// `images` (..., H, W) passed through the network: decode(encode(images)).
    fn reconstruct<'py>(
        &self,
        py: Python<'py>,
        images: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (rows, lead) = self.rows(&images)?;
        let out = py.detach(|| self.net.reconstruct(&rows)).map_err(|e| lab_error(e.into()))?;
        Self::shaped(py, out, &lead, &self.image_shape_tail())
    }

    fn __repr__(&self) -> String {
        let layers: Vec<String> = self.net.config().layers.iter().map(|n| n.to_string()).collect();
        format!("Autoencoder({})", layers.join("-"))
    }
}
