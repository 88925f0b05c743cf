//! The `babble` Python module: babble's building blocks as classes a numpy user expects.
//!
//! - [`Mtrnn`]: a multiple-timescale RNN (Table 2.3 preset `ch2`, or any spec) trained by BPTT
//!   on an `(N, T, D)` array of physical values (`fit`), closed-loop generation (eq. 2.3,
//!   `generate`), the S-MTRNN's predicted variance, initial-state inference (eq. 3.4) and the
//!   CLI's model files (`save` / `load`: `model.safetensors`, `model.json`, `scaling.json`);
//! - [`Arm`]: a serial arm from a URDF (`from_urdf(path, ee=None)`) or the shipped ACTOROID arm,
//!   with the rigid-body answers of `babble dynamics`, a simulator `step` and motor babbling
//!   (`babble`, the arrays of `babble babble`'s npz);
//! - [`tabletop`]: `babble.tabletop.dataset`, the babbling dataset of chapter 3 (§3.3.3), as
//!   `babble table dataset`;
//! - [`Autoencoder`]: the image autoencoder of chapter 3 (Table 3.1): `fit` by Hessian-free or
//!   Adam, `encode` to 15 features in [0.1, 0.9], `decode`, `reconstruct`, `save` / `load` of
//!   `babble features train`'s model folder.
//!
//! Every call goes through the same library functions as the CLI, so the same arguments and
//! seeds give the same numbers. Bad input raises `ValueError` with the CLI's message; a file
//! that cannot be read or written raises `OSError`. Long work (training, inference, babbling)
//! runs with the GIL released.
//!
//! ```python
//! import numpy as np, babble
//! arm = babble.Arm.from_urdf("gripper_arm.urdf", ee="hand")
//! d = arm.babble(count=10, seed=0)                 # d["data"]: (10, 30, 3n + 3)
//! m = babble.Mtrnn.preset("ch2")
//! log = m.fit(d["data"], iterations=200, optimizer="adam", lr=1e-3)
//! y = m.generate(30)                               # (30, 3n + 3), physical units
//! ```

mod arm;
mod autoencoder;
mod mtrnn;
mod tabletop;

use pyo3::prelude::*;

/// `ValueError` with `e`'s message: bad input, as the CLI's exit code 2.
pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    pyo3::exceptions::PyValueError::new_err(e.to_string())
}

/// A `babble_lab` error as a Python exception: `OSError` for a file that cannot be read or
/// written (a model file included), `ValueError` otherwise.
pub(crate) fn lab_error(e: babble_lab::Error) -> PyErr {
    match e {
        babble_lab::Error::Io { .. } | babble_lab::Error::Nn(babble_nn::Error::ModelFile { .. }) => {
            pyo3::exceptions::PyOSError::new_err(e.to_string())
        }
        other => value_error(other),
    }
}

/// The `babble` module.
#[pymodule]
#[pyo3(name = "babble")]
fn babble_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<mtrnn::Mtrnn>()?;
    m.add_class::<arm::Arm>()?;
    m.add_class::<autoencoder::Autoencoder>()?;
    tabletop::module(m)?;
    Ok(())
}
