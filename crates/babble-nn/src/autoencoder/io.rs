//! Saving and loading a trained autoencoder: the weights as safetensors (`layer{l}.weight`,
//! `out x in`, and `layer{l}.bias`, all `F64`) next to a JSON file with the design and the
//! feature scaling, so that a model directory is readable from Python as well.

use std::collections::HashMap;
use std::path::Path;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::{Deserialize, Serialize};

use super::{Autoencoder, AutoencoderConfig, FeatureScaling};
use crate::{Error, Result};

/// File name of the weights inside a model directory.
pub const WEIGHTS_FILE: &str = "autoencoder.safetensors";
/// File name of the design and scaling inside a model directory.
pub const CONFIG_FILE: &str = "autoencoder.json";

/// The JSON side of a saved model.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SavedModel {
    config: AutoencoderConfig,
    scaling: Option<FeatureScaling>,
}

fn file_error(path: &Path, reason: impl std::fmt::Display) -> Error {
    Error::ModelFile { path: path.display().to_string(), reason: reason.to_string() }
}

fn to_bytes(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn from_bytes(bytes: &[u8]) -> Vec<f64> {
    bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
        .collect()
}

impl Autoencoder {
    /// Writes `autoencoder.safetensors` and `autoencoder.json` into `dir` (created if missing).
    pub fn save(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).map_err(|e| file_error(dir, e))?;
        let layout = self.layout();
        let mut buffers = Vec::new();
        for l in 0..layout.layers() {
            let (w, b) = layout.layer(self.parameters(), l);
            let (n_in, n_out) = layout.dims(l);
            buffers.push((format!("layer{l}.weight"), vec![n_out, n_in], to_bytes(w)));
            buffers.push((format!("layer{l}.bias"), vec![n_out], to_bytes(b)));
        }
        let weights = dir.join(WEIGHTS_FILE);
        let views = buffers
            .iter()
            .map(|(name, shape, bytes)| {
                TensorView::new(Dtype::F64, shape.clone(), bytes).map(|v| (name.clone(), v))
            })
            .collect::<std::result::Result<Vec<_>, _>>()
            .map_err(|e| file_error(&weights, e))?;
        let meta = HashMap::from([("format".to_string(), "babble-nn autoencoder".to_string())]);
        // `serialize` + `fs::write` rather than `serialize_to_file`, which created the file 0600
        // (every other output is 0644 under the usual umask).
        let bytes = safetensors::serialize(views, Some(meta)).map_err(|e| file_error(&weights, e))?;
        std::fs::write(&weights, bytes).map_err(|e| file_error(&weights, e))?;
        let config = dir.join(CONFIG_FILE);
        let saved = SavedModel { config: self.config().clone(), scaling: self.scaling().cloned() };
        let json = serde_json::to_string_pretty(&saved).map_err(|e| file_error(&config, e))?;
        std::fs::write(&config, json).map_err(|e| file_error(&config, e))
    }

    /// Reads a model directory written by [`Autoencoder::save`], checking every tensor's shape.
    pub fn load(dir: &Path) -> Result<Self> {
        let config_path = dir.join(CONFIG_FILE);
        let json = std::fs::read_to_string(&config_path).map_err(|e| file_error(&config_path, e))?;
        let saved: SavedModel = serde_json::from_str(&json).map_err(|e| file_error(&config_path, e))?;
        let weights = dir.join(WEIGHTS_FILE);
        let bytes = std::fs::read(&weights).map_err(|e| file_error(&weights, e))?;
        let tensors = SafeTensors::deserialize(&bytes).map_err(|e| file_error(&weights, e))?;
        let mut model = Autoencoder::from_parameters(
            saved.config.clone(),
            vec![0.0; super::Layout::new(&saved.config.layers).len()],
        )?;
        let layout = model.layout().clone();
        for l in 0..layout.layers() {
            let (n_in, n_out) = layout.dims(l);
            let (w, b) = layout.layer_mut(model.parameters_mut(), l);
            read_tensor(&tensors, &format!("layer{l}.weight"), &[n_out, n_in], w, &weights)?;
            read_tensor(&tensors, &format!("layer{l}.bias"), &[n_out], b, &weights)?;
        }
        if let Some(scaling) = saved.scaling {
            model.set_scaling(scaling)?;
        }
        Ok(model)
    }
}

/// Copies tensor `name` into `out` after checking its dtype and shape.
fn read_tensor(
    tensors: &SafeTensors<'_>,
    name: &str,
    shape: &[usize],
    out: &mut [f64],
    path: &Path,
) -> Result<()> {
    let view = tensors.tensor(name).map_err(|e| file_error(path, format!("tensor {name}: {e}")))?;
    if view.dtype() != Dtype::F64 || view.shape() != shape {
        return Err(file_error(
            path,
            format!("tensor {name}: expected F64 {shape:?}, got {:?} {:?}", view.dtype(), view.shape()),
        ));
    }
    out.copy_from_slice(&from_bytes(view.data()));
    Ok(())
}
