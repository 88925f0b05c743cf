//! `babble.Arm`: a serial arm from a URDF (the chain to an end-effector link, other joints held
//! and merged, as `babble dynamics --urdf FILE --ee LINK`) or the shipped ACTOROID arm.

use std::path::PathBuf;

use babble_lab::babbling::{BabblingConfig, BabblingMode, generate};
use babble_sim::urdf::UrdfOptions;
use babble_sim::{ArmData, ArmModel, Control, SimParams, Simulator, dynamics};
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{lab_error, value_error};

/// A serial arm: its rigid-body dynamics, a simulator and motor babbling.
#[pyclass(module = "babble")]
#[derive(Debug, Clone)]
pub struct Arm {
    /// The full model (passive joint terms included), for `step` and `babble`.
    model: ArmModel,
    /// The rigid-body model of `dynamics` (as `babble dynamics`: no passive terms).
    rigid: ArmModel,
    /// The URDF and end-effector link it came from; `None` for the shipped arm.
    urdf: Option<(PathBuf, Option<String>)>,
}

impl Arm {
    fn new(model: ArmModel, urdf: Option<(PathBuf, Option<String>)>) -> Self {
        Self { rigid: model.clone().without_passive(), model, urdf }
    }
}

#[pymethods]
impl Arm {
    /// Loads the arm of URDF file `path`: the chain from the root to link `ee` (default:
    /// `ee_link`, else the single leaf of the link tree); joints off it are held at 0 clamped
    /// into their limits. Raises `ValueError` naming the link or joint for what babble does not
    /// support (a floating base, a closed loop, an ambiguous end effector).
    #[staticmethod]
    #[pyo3(signature = (path, ee=None))]
    fn from_urdf(path: PathBuf, ee: Option<String>) -> PyResult<Self> {
        let model = ArmModel::from_urdf_file_with(&path, &UrdfOptions::with_ee(ee.as_deref()))
            .map_err(|e| value_error(format!("{}: {e}", path.display())))?;
        Ok(Self::new(model, Some((path, ee))))
    }

    /// The shipped 7-DOF ACTOROID right arm (thesis §2.3.1, `assets/actoroid_right_arm.urdf`).
    #[staticmethod]
    fn actoroid() -> PyResult<Self> {
        Ok(Self::new(ArmModel::actoroid().map_err(value_error)?, None))
    }

    /// The robot's name (the URDF's `<robot name>`).
    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }

    /// Number of moving joints.
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Names of the moving joints, base first.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joints().iter().map(|j| j.name.clone()).collect()
    }

    /// Joint limits `(lower, upper)` (rad or m; ±inf for a continuous joint or one without a
    /// range).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let (lo, hi) = self.model.limits();
        (PyArray1::from_vec(py, lo), PyArray1::from_vec(py, hi))
    }

    /// The end-effector link.
    #[getter]
    fn ee_link(&self) -> String {
        self.model.ee_frame().name.clone()
    }

    /// Rigid-body dynamics at state (q, qd, tau), as `babble dynamics` answers: a dict of
    /// numpy arrays `qdd` (n; M⁻¹(τ − b)), `ee` (3; end-effector origin in the root frame, m),
    /// `mass` (n, n; M(q)) and `bias` (n; RNEA(q, q̇, 0)). No passive joint terms; gravity
    /// −9.81 m/s² along the root z.
    fn dynamics<'py>(
        &self,
        py: Python<'py>,
        q: Vec<f64>,
        qd: Vec<f64>,
        tau: Vec<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut data = ArmData::new(&self.rigid);
        let s = dynamics::summary(&self.rigid, &mut data, &q, &qd, &tau).map_err(value_error)?;
        let n = self.rigid.dof();
        let out = PyDict::new(py);
        out.set_item("qdd", PyArray1::from_vec(py, s.qdd))?;
        out.set_item("ee", PyArray1::from_slice(py, &s.ee))?;
        let mass: Vec<f64> = s.mass.into_iter().flatten().collect();
        out.set_item("mass", Array2::from_shape_vec((n, n), mass).map_err(value_error)?.into_pyarray(py))?;
        out.set_item("bias", PyArray1::from_vec(py, s.bias))?;
        Ok(out)
    }

    /// Simulates `duration` seconds (default 0.01) from state (q, qd) under joint torques `tau`
    /// (clamped to the URDF efforts), with the joints' passive terms, limits and the
    /// simulator's default step (babble_sim's `SimParams`). Returns a dict of `q`, `qd`, `tau`
    /// (applied) and `ee` arrays.
    #[pyo3(signature = (q, qd, tau, duration=0.01))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        q: Vec<f64>,
        qd: Vec<f64>,
        tau: Vec<f64>,
        duration: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(value_error(format!(
                "duration: must be a positive number of seconds, got {duration}"
            )));
        }
        let (lo, hi) = self.model.limits();
        if let Some(i) = (0..q.len().min(lo.len())).find(|&i| !(lo[i]..=hi[i]).contains(&q[i])) {
            let joint = &self.model.joints()[i].name;
            return Err(value_error(format!(
                "q[{i}] = {} is outside joint `{joint}`'s limits [{}, {}]",
                q[i], lo[i], hi[i]
            )));
        }
        let sensors = py.detach(|| -> babble_sim::Result<_> {
            let mut sim = Simulator::new(self.model.clone(), None, SimParams::default())?;
            sim.set_state(&q, &qd)?;
            sim.set_control(Control::Torque { tau })?;
            sim.step_for(duration)?;
            Ok(sim.sensors())
        });
        let s = sensors.map_err(value_error)?;
        let out = PyDict::new(py);
        out.set_item("q", PyArray1::from_vec(py, s.q))?;
        out.set_item("qd", PyArray1::from_vec(py, s.qd))?;
        out.set_item("tau", PyArray1::from_vec(py, s.tau))?;
        out.set_item("ee", PyArray1::from_slice(py, &s.ee))?;
        Ok(out)
    }

    /// Motor babbling (§2.3.2) with this arm, as `babble babble [--urdf FILE --ee LINK]`:
    /// `count` motions (default 150), `mode` `"active-passive"` (default) or `"active"`,
    /// `seed` (default 0; motion i draws from stream i), `switch_step` (default 5, the
    /// babbling config's). Returns the arrays of the CLI's `babbling.npz`: `data` (N, T, D) physical values,
    /// `lengths` (N), `channels` (D names), `channel_min` and `channel_max` (D).
    #[pyo3(signature = (count=150, mode="active-passive", seed=0, switch_step=None))]
    fn babble<'py>(
        &self,
        py: Python<'py>,
        count: usize,
        mode: &str,
        seed: u64,
        switch_step: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut c = BabblingConfig { count, seed, ..BabblingConfig::default() };
        c.mode = match mode {
            "active-passive" => BabblingMode::ActivePassive,
            "active" => BabblingMode::Active,
            other => {
                return Err(value_error(format!(
                    "mode: unknown babbling mode `{other}` (active-passive, active)"
                )));
            }
        };
        if let Some(n) = switch_step {
            c.switch_step = n;
        }
        if let Some((path, ee)) = &self.urdf {
            (c.urdf, c.ee) = (Some(path.clone()), ee.clone());
        }
        let set = py.detach(|| generate(&c)).map_err(lab_error)?;
        let (n, d) = (set.sequences.len(), set.scaling.dims());
        let t = set.sequences.iter().map(|s| s.steps).max().unwrap_or(0);
        let mut data = vec![f64::NAN; n * t * d];
        for (i, s) in set.sequences.iter().enumerate() {
            data[i * t * d..i * t * d + s.values.len()].copy_from_slice(&s.values);
        }
        let out = PyDict::new(py);
        out.set_item("data", Array3::from_shape_vec((n, t, d), data).map_err(value_error)?.into_pyarray(py))?;
        out.set_item("lengths", PyArray1::from_iter(py, set.sequences.iter().map(|s| s.steps as i64)))?;
        out.set_item("channels", set.scaling.channels.iter().map(|c| c.name.clone()).collect::<Vec<_>>())?;
        out.set_item("channel_min", PyArray1::from_iter(py, set.scaling.channels.iter().map(|c| c.min)))?;
        out.set_item("channel_max", PyArray1::from_iter(py, set.scaling.channels.iter().map(|c| c.max)))?;
        Ok(out)
    }

    fn __repr__(&self) -> String {
        format!("Arm({:?}: {} joints to `{}`)", self.model.name, self.model.dof(), self.model.ee_frame().name)
    }
}
