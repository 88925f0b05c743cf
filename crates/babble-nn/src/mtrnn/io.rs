//! Saving and loading a trained network: the weights, biases and initial states as one
//! safetensors file (f64 tensors `w_rec`, `b_rec`, `w_out`, `b_out`, `init`) and the
//! [`MtrnnSpec`] as a JSON model config. Values are stored bit for bit, so a loaded network
//! reproduces the saved one's outputs exactly.

use std::path::Path;

use safetensors::{Dtype, SafeTensors, serialize, tensor::TensorView};

use super::params::MtrnnParams;
use super::spec::{MtrnnModel, MtrnnSpec};
use crate::error::{Error, Result};
use crate::matrix::Matrix;

fn file_err(path: &Path, reason: impl std::fmt::Display) -> Error {
    Error::ModelFile { path: path.display().to_string(), reason: reason.to_string() }
}

fn shape_of(name: &str, p: &MtrnnParams) -> Vec<usize> {
    match name {
        "w_rec" => vec![p.w_rec.rows(), p.w_rec.cols()],
        "w_out" => vec![p.w_out.rows(), p.w_out.cols()],
        "init" => vec![p.init.rows(), p.init.cols()],
        "b_rec" => vec![p.b_rec.len()],
        _ => vec![p.b_out.len()],
    }
}

/// Writes `params` to `weights` (safetensors) and the model's spec to `config` (JSON).
pub fn save(model: &MtrnnModel, params: &MtrnnParams, weights: &Path, config: &Path) -> Result<()> {
    params.check(model)?;
    let bytes: Vec<(String, Vec<u8>, Vec<usize>)> = params
        .tensors()
        .iter()
        .map(|(name, t)| {
            (name.to_string(), t.iter().flat_map(|v| v.to_le_bytes()).collect(), shape_of(name, params))
        })
        .collect();
    let views = bytes
        .iter()
        .map(|(n, b, s)| TensorView::new(Dtype::F64, s.clone(), b).map(|v| (n.clone(), v)))
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(|e| file_err(weights, e))?;
    let buf = serialize(views, None).map_err(|e| file_err(weights, e))?;
    std::fs::write(weights, buf).map_err(|e| file_err(weights, e))?;
    let json = serde_json::to_string_pretty(model.spec()).map_err(|e| file_err(config, e))?;
    std::fs::write(config, json).map_err(|e| file_err(config, e))
}

/// Reads a network written by [`save`]; the spec is validated and every shape checked.
pub fn load(weights: &Path, config: &Path) -> Result<(MtrnnModel, MtrnnParams)> {
    let text = std::fs::read_to_string(config).map_err(|e| file_err(config, e))?;
    let spec: MtrnnSpec = serde_json::from_str(&text).map_err(|e| file_err(config, e))?;
    let model = spec.validate()?;
    let buf = std::fs::read(weights).map_err(|e| file_err(weights, e))?;
    let st = SafeTensors::deserialize(&buf).map_err(|e| file_err(weights, e))?;
    let matrix = |name: &str| read_matrix(&st, name, weights);
    let params = MtrnnParams {
        w_rec: matrix("w_rec")?,
        b_rec: matrix("b_rec")?.into_vec(),
        w_out: matrix("w_out")?,
        b_out: matrix("b_out")?.into_vec(),
        init: matrix("init")?,
    };
    params.check(&model).map_err(|e| file_err(weights, e))?;
    Ok((model, params))
}

fn read_matrix(st: &SafeTensors<'_>, name: &str, path: &Path) -> Result<Matrix> {
    let t = st.tensor(name).map_err(|e| file_err(path, format!("tensor `{name}`: {e}")))?;
    if t.dtype() != Dtype::F64 {
        return Err(file_err(path, format!("tensor `{name}` is {:?}, expected F64", t.dtype())));
    }
    let data: Vec<f64> = t
        .data()
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
        .collect();
    let (rows, cols) = match t.shape() {
        [n] => (1, *n),
        [r, c] => (*r, *c),
        s => return Err(file_err(path, format!("tensor `{name}` has rank {}, expected 1 or 2", s.len()))),
    };
    Matrix::from_vec(rows, cols, data).ok_or_else(|| file_err(path, format!("tensor `{name}` size mismatch")))
}
