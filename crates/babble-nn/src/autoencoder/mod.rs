//! The sand-glass autoencoder that turns 32 x 24 grey camera images into 15 image features
//! (thesis §3.2.1.1, Table 3.1).
//!
//! Every layer is fully connected and sigmoid (eq. 3.1), `h_n = f(W h_{n-1} + b)`, with widths
//! 768-500-250-100-50-25-15-25-50-100-250-500-768; the middle (15) layer is the code. For the
//! MTRNN the code is scaled per feature to `[0.1, 0.9]` (§3.3.3) with the range seen on the
//! training images, stored in the model ([`FeatureScaling`]).
//!
//! Training: [`hessian_free`] (Martens 2010, eq. 3.2-3.3, the thesis' method) or
//! [`first_order`] (Adam baseline, plain gradient descent for comparisons).
//!
//! ```
//! use babble_nn::autoencoder::{Autoencoder, AutoencoderConfig};
//! let config = AutoencoderConfig { layers: vec![12, 6, 3, 6, 12], image_width: 4, image_height: 3, ..Default::default() };
//! let net = Autoencoder::new(config).unwrap();
//! let images = babble_nn::matrix::Matrix::filled(2, 12, 0.5);
//! assert_eq!(net.encode(&images).unwrap().shape(), (2, 3));
//! assert_eq!(net.reconstruct(&images).unwrap().shape(), (2, 12));
//! ```

pub mod first_order;
pub mod hessian_free;
mod io;
pub mod network;
mod scalar;
pub mod synthetic;
pub mod training;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::matrix::{Matrix, Parallelism};
use crate::{Error, Result};
pub use io::{CONFIG_FILE, WEIGHTS_FILE};
pub use network::{Layout, Loss};
pub use training::{Control, HfDiagnostics, Outcome, Precision, Progress, TrainReport};

/// Lower end of the scaled feature range (§3.3.3: features "scaled to [0.1, 0.9]").
pub const FEATURE_LOW: f64 = 0.1;
/// Upper end of the scaled feature range (§3.3.3).
pub const FEATURE_HIGH: f64 = 0.9;

/// Inference works through the images this many at a time (bounds scratch memory).
const CHUNK: usize = 1024;

/// The fixed design of the autoencoder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AutoencoderConfig {
    /// Layer widths from input to output, nodes. Default
    /// 768-500-250-100-50-25-15-25-50-100-250-500-768 (Table 3.1). Must be odd in count, start
    /// and end at `image_width * image_height`; the middle layer is the code.
    pub layers: Vec<usize>,
    /// Image width, pixels. Default 32 (§3.3.3: 320 x 240 reduced to 32 x 24).
    pub image_width: usize,
    /// Image height, pixels. Default 24 (§3.3.3).
    pub image_height: usize,
    /// Training loss on the output layer. Default cross-entropy: the thesis does not say; it is
    /// the matching loss of sigmoid outputs Martens (2010) \[100\] used for his autoencoders.
    pub loss: Loss,
    /// Sparse initialisation: incoming non-zero weights per unit, each N(0, 1), biases 0.
    /// Default 15 (Martens 2010 §5; the thesis follows \[100\]).
    pub init_connections: usize,
    /// Seed of the initial weights. Default 1.
    pub seed: u64,
}

impl Default for AutoencoderConfig {
    fn default() -> Self {
        Self {
            layers: vec![768, 500, 250, 100, 50, 25, 15, 25, 50, 100, 250, 500, 768],
            image_width: 32,
            image_height: 24,
            loss: Loss::CrossEntropy,
            init_connections: 15,
            seed: 1,
        }
    }
}

impl AutoencoderConfig {
    /// Checks the design before any weights are made.
    pub fn check(&self) -> Result<()> {
        let pixels = self.image_width * self.image_height;
        let invalid =
            |field: &str, reason: String| Err(Error::InvalidParameter { field: field.into(), reason });
        if pixels == 0 {
            return invalid(
                "image_width",
                format!("image is {} x {} pixels", self.image_width, self.image_height),
            );
        }
        if self.layers.len() < 3 || self.layers.len().is_multiple_of(2) {
            return invalid(
                "layers",
                format!("need an odd number >= 3 of widths, got {}", self.layers.len()),
            );
        }
        if let Some(i) = self.layers.iter().position(|&n| n == 0) {
            return invalid("layers", format!("layer {i} has width 0"));
        }
        let (first, last) = (self.layers[0], self.layers[self.layers.len() - 1]);
        if first != pixels || last != pixels {
            return invalid(
                "layers",
                format!("first and last widths must be {pixels} pixels, got {first} and {last}"),
            );
        }
        if self.init_connections == 0 {
            return invalid("init_connections", "must be at least 1".into());
        }
        Ok(())
    }

    /// Number of pixels per image.
    pub fn pixels(&self) -> usize {
        self.image_width * self.image_height
    }

    /// Index of the code layer in `layers`.
    pub fn code_layer(&self) -> usize {
        self.layers.len() / 2
    }

    /// Number of image features (width of the code layer). Default 15.
    pub fn features(&self) -> usize {
        self.layers[self.code_layer()]
    }
}

/// Per-feature affine map of the raw code to `[FEATURE_LOW, FEATURE_HIGH]`, fitted on the
/// training images: `s = 0.1 + 0.8 (c - min) / (max - min)`. A feature that never varied maps to
/// the middle, 0.5.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureScaling {
    /// Smallest raw code value per feature on the fitting set.
    pub min: Vec<f64>,
    /// Largest raw code value per feature on the fitting set.
    pub max: Vec<f64>,
}

impl FeatureScaling {
    /// The range of each column of `codes`.
    pub fn fit(codes: &Matrix) -> Result<Self> {
        if codes.rows() == 0 {
            return Err(Error::EmptyData { what: "codes to fit the feature scaling".into() });
        }
        let mut min = vec![f64::INFINITY; codes.cols()];
        let mut max = vec![f64::NEG_INFINITY; codes.cols()];
        for r in 0..codes.rows() {
            for (j, &c) in codes.row(r).iter().enumerate() {
                min[j] = min[j].min(c);
                max[j] = max[j].max(c);
            }
        }
        Ok(Self { min, max })
    }

    fn span(&self, j: usize) -> f64 {
        self.max[j] - self.min[j]
    }

    /// Raw code -> scaled feature.
    pub fn scale(&self, j: usize, c: f64) -> f64 {
        let span = self.span(j);
        if span > 0.0 { FEATURE_LOW + (FEATURE_HIGH - FEATURE_LOW) * (c - self.min[j]) / span } else { 0.5 }
    }

    /// Scaled feature -> raw code (the inverse of [`FeatureScaling::scale`]).
    pub fn unscale(&self, j: usize, s: f64) -> f64 {
        let span = self.span(j);
        if span > 0.0 {
            self.min[j] + (s - FEATURE_LOW) * span / (FEATURE_HIGH - FEATURE_LOW)
        } else {
            self.min[j]
        }
    }

    fn map(&self, m: &Matrix, f: impl Fn(&Self, usize, f64) -> f64) -> Matrix {
        let mut out = m.clone();
        for r in 0..out.rows() {
            for (j, x) in out.row_mut(r).iter_mut().enumerate() {
                *x = f(self, j, *x);
            }
        }
        out
    }
}

/// Checks that `images` has `pixels` columns, at least one row, and values in `[0, 1]`.
pub fn check_images(images: &Matrix, pixels: usize, what: &str) -> Result<()> {
    if images.rows() == 0 {
        return Err(Error::EmptyData { what: what.into() });
    }
    if images.cols() != pixels {
        return Err(Error::Shape {
            what: format!("{what} (pixels per image)"),
            expected: pixels,
            actual: images.cols(),
        });
    }
    match images.as_slice().iter().position(|x| !(0.0..=1.0).contains(x)) {
        Some(index) => Err(Error::OutOfRange {
            what: what.into(),
            index,
            value: images.as_slice()[index],
            min: 0.0,
            max: 1.0,
        }),
        None => Ok(()),
    }
}

/// A trained (or freshly initialised) autoencoder: the design, the flat parameters and the
/// feature scaling.
#[derive(Clone, Debug)]
pub struct Autoencoder {
    config: AutoencoderConfig,
    layout: Layout,
    theta: Vec<f64>,
    scaling: Option<FeatureScaling>,
    par: Parallelism,
}

impl Autoencoder {
    /// A network with Martens' sparse initial weights drawn from `config.seed`.
    pub fn new(config: AutoencoderConfig) -> Result<Self> {
        config.check()?;
        let layout = Layout::new(&config.layers);
        let theta = sparse_init(&layout, config.init_connections, config.seed);
        Ok(Self { config, layout, theta, scaling: None, par: Parallelism::Sequential })
    }

    /// A network with the given flat parameters (length checked).
    pub fn from_parameters(config: AutoencoderConfig, theta: Vec<f64>) -> Result<Self> {
        config.check()?;
        let layout = Layout::new(&config.layers);
        if theta.len() != layout.len() {
            return Err(Error::Shape {
                what: "autoencoder parameters".into(),
                expected: layout.len(),
                actual: theta.len(),
            });
        }
        Ok(Self { config, layout, theta, scaling: None, par: Parallelism::Sequential })
    }

    /// The design.
    pub fn config(&self) -> &AutoencoderConfig {
        &self.config
    }

    /// Where each layer sits in the parameter vector.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The flat parameters.
    pub fn parameters(&self) -> &[f64] {
        &self.theta
    }

    /// The flat parameters, mutable (optimisers write here).
    pub fn parameters_mut(&mut self) -> &mut [f64] {
        &mut self.theta
    }

    /// The stored feature scaling, if fitted.
    pub fn scaling(&self) -> Option<&FeatureScaling> {
        self.scaling.as_ref()
    }

    /// Replaces the feature scaling (checked against the code width).
    pub fn set_scaling(&mut self, scaling: FeatureScaling) -> Result<()> {
        let n = self.config.features();
        if scaling.min.len() != n || scaling.max.len() != n {
            return Err(Error::Shape {
                what: "feature scaling".into(),
                expected: n,
                actual: scaling.min.len().min(scaling.max.len()),
            });
        }
        self.scaling = Some(scaling);
        Ok(())
    }

    /// Threads that inference products may use.
    pub fn set_parallelism(&mut self, par: Parallelism) {
        self.par = par;
    }

    /// Runs weight layers `layers` over `input` rows in chunks.
    fn run_layers(&self, input: &Matrix, layers: std::ops::Range<usize>) -> Matrix {
        let out_width = self.config.layers[layers.end];
        let mut out = Vec::with_capacity(input.rows() * out_width);
        for chunk in input.as_slice().chunks(CHUNK * input.cols().max(1)) {
            let batch = chunk.len() / input.cols().max(1);
            out.extend(network::propagate(&self.layout, &self.theta, layers.clone(), chunk, batch, self.par));
        }
        Matrix::from_vec(input.rows(), out_width, out).unwrap_or_default()
    }

    /// Raw code (sigmoid outputs of the code layer, in `(0, 1)`) of each image row.
    pub fn encode(&self, images: &Matrix) -> Result<Matrix> {
        check_images(images, self.config.pixels(), "images")?;
        Ok(self.run_layers(images, 0..self.config.code_layer()))
    }

    /// Images decoded from raw codes (one row each).
    pub fn decode(&self, codes: &Matrix) -> Result<Matrix> {
        let n = self.config.features();
        if codes.cols() != n {
            return Err(Error::Shape {
                what: "codes (features per row)".into(),
                expected: n,
                actual: codes.cols(),
            });
        }
        Ok(self.run_layers(codes, self.config.code_layer()..self.layout.layers()))
    }

    /// Encode then decode.
    pub fn reconstruct(&self, images: &Matrix) -> Result<Matrix> {
        check_images(images, self.config.pixels(), "images")?;
        Ok(self.run_layers(images, 0..self.layout.layers()))
    }

    /// Fits and stores the `[0.1, 0.9]` feature scaling on these (training) images.
    pub fn fit_scaling(&mut self, images: &Matrix) -> Result<()> {
        let codes = self.encode(images)?;
        self.scaling = Some(FeatureScaling::fit(&codes)?);
        Ok(())
    }

    fn require_scaling(&self) -> Result<&FeatureScaling> {
        self.scaling.as_ref().ok_or_else(|| Error::InvalidParameter {
            field: "scaling".into(),
            reason: "the feature scaling has not been fitted (call fit_scaling on the training images)"
                .into(),
        })
    }

    /// The image features for the MTRNN: the code scaled to `[0.1, 0.9]` (§3.3.3).
    pub fn features(&self, images: &Matrix) -> Result<Matrix> {
        let scaling = self.require_scaling()?;
        Ok(scaling.map(&self.encode(images)?, FeatureScaling::scale))
    }

    /// Images recovered from scaled features (the MTRNN's predictions), Figures 3.13/3.16.
    pub fn images_from_features(&self, features: &Matrix) -> Result<Matrix> {
        let scaling = self.require_scaling()?;
        self.decode(&scaling.map(features, FeatureScaling::unscale))
    }

    /// Mean squared reconstruction error per pixel, `mean (x - x_hat)^2`.
    pub fn reconstruction_mse(&self, images: &Matrix) -> Result<f64> {
        let recon = self.reconstruct(images)?;
        Ok(mean_squared_error(images, &recon))
    }

    /// The training loss (mean per image, summed over pixels) on `images`.
    pub fn loss(&self, images: &Matrix) -> Result<f64> {
        check_images(images, self.config.pixels(), "images")?;
        let mut acts = network::Activations::default();
        let mut total = 0.0;
        for chunk in images.as_slice().chunks(CHUNK * images.cols()) {
            let batch = chunk.len() / images.cols();
            network::forward(&self.layout, &self.theta, chunk, batch, &mut acts, self.par);
            total += network::batch_loss(self.config.loss, &acts, chunk) * batch as f64;
        }
        Ok(total / images.rows() as f64)
    }
}

/// `mean (a - b)^2` over all entries (0 for empty matrices).
pub fn mean_squared_error(a: &Matrix, b: &Matrix) -> f64 {
    let n = a.as_slice().len().max(1) as f64;
    a.as_slice().iter().zip(b.as_slice()).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / n
}

/// Martens' sparse initialisation: each unit gets `k` (at most fan-in) incoming weights drawn
/// from N(0, 1) on distinct random inputs, all others and the biases zero.
fn sparse_init(layout: &Layout, k: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut theta = vec![0.0; layout.len()];
    for l in 0..layout.layers() {
        let (n_in, n_out) = layout.dims(l);
        let (w, _) = layout.layer_mut(&mut theta, l);
        for unit in 0..n_out {
            let row = &mut w[unit * n_in..(unit + 1) * n_in];
            let inputs = rand::seq::index::sample(&mut rng, n_in, k.min(n_in));
            for i in inputs.iter() {
                row[i] = rng.sample::<f64, _>(rand_distr::StandardNormal);
            }
        }
    }
    theta
}
