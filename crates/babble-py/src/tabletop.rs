//! `babble.tabletop`: the tabletop world of chapter 3 (§3.3), as `babble table dataset`.

use std::path::PathBuf;

use babble_table::ArrayValues;
use numpy::IntoPyArray;
use numpy::ndarray::ArrayD;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{lab_error, value_error};

/// The babbling dataset of §3.3.3 as `babble table dataset --tools TOOLS --seed SEED [--config
/// CONFIG]` writes it: the protocol's 128 motions per tool (`tools`, comma-separated: hand, I,
/// T, L, RL, J, |-, C; default the training set "I,T"), the world of the TOML file `config`
/// (omitted fields keep the thesis values), every random draw from `seed`. Returns a dict of
/// the npz's arrays: `joints` (N, T, 3) scaled to [0.1, 0.9], `images` (N, T, H, W) in [0, 1],
/// `grasp` (N, T), `object_pose` and `tool_pose` (N, T, 3), and the int64 labels
/// `label_tool`, `label_grasp_position`, `label_key_poses` (N, 3), `label_grasp`,
/// `label_object_location`. Bad input raises `ValueError` before any motion runs.
#[pyfunction]
#[pyo3(signature = (tools="I,T", seed=0, config=None))]
fn dataset<'py>(
    py: Python<'py>,
    tools: &str,
    seed: u64,
    config: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let (_, _, data) =
        py.detach(|| babble_lab::tabletop::dataset(tools, config.as_deref(), seed)).map_err(lab_error)?;
    let out = PyDict::new(py);
    for a in data.arrays() {
        let shape = numpy::ndarray::IxDyn(&a.shape);
        match a.values {
            ArrayValues::F64(v) => {
                out.set_item(a.name, ArrayD::from_shape_vec(shape, v).map_err(value_error)?.into_pyarray(py))?
            }
            ArrayValues::I64(v) => {
                out.set_item(a.name, ArrayD::from_shape_vec(shape, v).map_err(value_error)?.into_pyarray(py))?
            }
        }
    }
    Ok(out)
}

/// The `babble.tabletop` submodule, registered in `sys.modules` so that `import
/// babble.tabletop` works as well as `babble.tabletop.dataset`.
pub(crate) fn module(parent: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = parent.py();
    let m = PyModule::new(py, "tabletop")?;
    m.add("__doc__", "The tabletop world of chapter 3 (thesis §3.3): the babbling dataset.")?;
    m.add_function(wrap_pyfunction!(dataset, &m)?)?;
    parent.add_submodule(&m)?;
    py.import("sys")?.getattr("modules")?.set_item("babble.tabletop", &m)?;
    Ok(())
}
