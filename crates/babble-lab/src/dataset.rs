//! Sequence datasets in physical units and their fixed scaling to the networks' range
//! (thesis §2.3.2: "every channel mapped to [0.1, 0.9]").
//!
//! A channel `c` with physical range `[lo_c, hi_c]` is mapped affinely
//!
//! ```text
//! s = 0.1 + 0.8 (x - lo_c) / (hi_c - lo_c)
//! ```
//!
//! The ranges are *fixed physical bounds of the robot* (joint limits, velocity and torque
//! bounds, a workspace box), never the minimum and maximum of one dataset, so that babbling data
//! and task data share one scale and what babbling taught transfers to the task. The scaling is
//! stored with every dataset and every trained model.
//!
//! # The npz schema (`babble babble` writes it, `babble train --data` reads it)
//!
//! | array | shape | meaning |
//! | --- | --- | --- |
//! | `data` | `N x T x D` float64 | physical values; steps past a sequence's length are NaN |
//! | `lengths` | `N` int64 | steps of each sequence (`<= T`) |
//! | `channels` | `D` unicode | channel names, e.g. `q1`, `qd1`, `tau1`, `ee_x` |
//! | `channel_min`, `channel_max` | `D` float64 | the physical range mapped to `[0.1, 0.9]` |
//!
//! Data recorded on a real robot can be trained on by writing these five arrays
//! (`numpy.savez(path, data=..., lengths=..., channels=..., channel_min=..., channel_max=...)`).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::output::{Npz, NpzArray, write_npz};

/// Lower end of the scaled range (thesis: 0.1).
pub(crate) const SCALED_MIN: f64 = 0.1;
/// Upper end of the scaled range (thesis: 0.9).
pub(crate) const SCALED_MAX: f64 = 0.9;

/// One channel: its name and the physical range mapped to `[0.1, 0.9]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Channel {
    /// Name (`q1`, `tau3`, `ee_z`, ...).
    pub name: String,
    /// Physical value mapped to 0.1.
    pub min: f64,
    /// Physical value mapped to 0.9.
    pub max: f64,
}

/// The fixed per-channel affine scaling of a dataset or model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scaling {
    /// The channels, in column order.
    pub channels: Vec<Channel>,
}

impl Scaling {
    /// Checks that every range is finite and non-empty; `origin` names the source in errors.
    pub fn new(channels: Vec<Channel>, origin: &Path) -> Result<Self> {
        for c in &channels {
            if !(c.min.is_finite() && c.max.is_finite() && c.max > c.min) {
                return Err(Error::data(
                    origin,
                    format!("channel `{}`: range [{}, {}] is empty or not finite", c.name, c.min, c.max),
                ));
            }
        }
        Ok(Self { channels })
    }

    /// Number of channels.
    pub fn dims(&self) -> usize {
        self.channels.len()
    }

    /// Physical `x` of channel `c` to the network range.
    pub fn scale_value(&self, c: usize, x: f64) -> f64 {
        let ch = &self.channels[c];
        SCALED_MIN + (SCALED_MAX - SCALED_MIN) * (x - ch.min) / (ch.max - ch.min)
    }

    /// Network value `s` of channel `c` back to physical units.
    pub fn unscale_value(&self, c: usize, s: f64) -> f64 {
        let ch = &self.channels[c];
        ch.min + (s - SCALED_MIN) / (SCALED_MAX - SCALED_MIN) * (ch.max - ch.min)
    }

    /// Scales a row-major `steps x dims` block in place.
    pub fn scale_rows(&self, rows: &mut [f64]) {
        let d = self.dims();
        for (i, x) in rows.iter_mut().enumerate() {
            *x = self.scale_value(i % d, *x);
        }
    }

    /// Unscales a row-major `steps x dims` block in place.
    pub fn unscale_rows(&self, rows: &mut [f64]) {
        let d = self.dims();
        for (i, x) in rows.iter_mut().enumerate() {
            *x = self.unscale_value(i % d, *x);
        }
    }

    /// Index of the channel called `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.channels.iter().position(|c| c.name == name)
    }
}

/// One sequence: `steps x dims` values, row-major, in physical units.
#[derive(Debug, Clone, PartialEq)]
pub struct Sequence {
    /// Row-major values.
    pub values: Vec<f64>,
    /// Number of steps (rows).
    pub steps: usize,
}

impl Sequence {
    /// Row `t`.
    pub fn row(&self, t: usize) -> &[f64] {
        let d = self.values.len() / self.steps.max(1);
        &self.values[t * d..(t + 1) * d]
    }
}

/// Sequences in physical units with their scaling.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceSet {
    /// The channels and their ranges.
    pub scaling: Scaling,
    /// The sequences, each `steps x scaling.dims()`.
    pub sequences: Vec<Sequence>,
}

impl SequenceSet {
    /// The longest sequence's length.
    pub fn max_steps(&self) -> usize {
        self.sequences.iter().map(|s| s.steps).max().unwrap_or(0)
    }

    /// Each sequence scaled to `[0.1, 0.9]` (row-major `steps x dims`).
    pub fn scaled(&self) -> Vec<Vec<f64>> {
        self.sequences
            .iter()
            .map(|s| {
                let mut v = s.values.clone();
                self.scaling.scale_rows(&mut v);
                v
            })
            .collect()
    }

    /// Writes the set in the npz schema of this module.
    pub fn write_npz(&self, path: &Path) -> Result<()> {
        let (n, t, d) = (self.sequences.len(), self.max_steps(), self.scaling.dims());
        let mut data = vec![f64::NAN; n * t * d];
        for (i, s) in self.sequences.iter().enumerate() {
            data[i * t * d..i * t * d + s.values.len()].copy_from_slice(&s.values);
        }
        let lengths: Vec<i64> = self.sequences.iter().map(|s| s.steps as i64).collect();
        let names: Vec<String> = self.scaling.channels.iter().map(|c| c.name.clone()).collect();
        let min: Vec<f64> = self.scaling.channels.iter().map(|c| c.min).collect();
        let max: Vec<f64> = self.scaling.channels.iter().map(|c| c.max).collect();
        write_npz(
            path,
            &[
                NpzArray::f64("data", &[n, t, d], &data),
                NpzArray::i64("lengths", &[n], &lengths),
                NpzArray::strings("channels", &names),
                NpzArray::f64("channel_min", &[d], &min),
                NpzArray::f64("channel_max", &[d], &max),
            ],
        )
    }

    /// Reads a set in the npz schema, checking shapes, lengths and values.
    pub fn read_npz(path: &Path) -> Result<Self> {
        let npz = Npz::read(path)?;
        let data = npz.get_rank("data", 3)?;
        let &[n, t, d] = data.shape.as_slice() else {
            return Err(Error::data(path, format!("`data` should be N x T x D, has shape {:?}", data.shape)));
        };
        if n == 0 || t == 0 || d == 0 {
            return Err(Error::data(
                path,
                format!("`data` has shape {:?}: it holds no sequences, steps or channels", data.shape),
            ));
        }
        let names = npz.get_strings("channels")?;
        let min = &npz.get_rank("channel_min", 1)?.data;
        let max = &npz.get_rank("channel_max", 1)?.data;
        for (what, len) in [("channels", names.len()), ("channel_min", min.len()), ("channel_max", max.len())]
        {
            if len != d {
                return Err(Error::data(
                    path,
                    format!("`{what}` has {len} entries but `data` has {d} channels"),
                ));
            }
        }
        let channels = names
            .iter()
            .zip(min.iter().zip(max))
            .map(|(name, (&min, &max))| Channel { name: name.clone(), min, max })
            .collect();
        let scaling = Scaling::new(channels, path)?;
        let lengths = &npz.get_rank("lengths", 1)?.data;
        Self::from_array(path, &data.data, [n, t, d], lengths, scaling)
    }

    /// A set from an `N x T x D` row-major array (`data`, padded past each length) and the
    /// `N` sequence lengths, with the checks of [`SequenceSet::read_npz`]; `origin` names the
    /// source in errors (the npz file, or `data` from Python).
    pub fn from_array(
        origin: &Path,
        data: &[f64],
        shape: [usize; 3],
        lengths: &[f64],
        scaling: Scaling,
    ) -> Result<Self> {
        let [n, t, d] = shape;
        if n == 0 || t == 0 || d == 0 {
            return Err(Error::data(
                origin,
                format!("`data` has shape {shape:?}: it holds no sequences, steps or channels"),
            ));
        }
        if data.len() != n * t * d {
            return Err(Error::data(
                origin,
                format!("`data` holds {} values, not {n} x {t} x {d}", data.len()),
            ));
        }
        if scaling.dims() != d {
            return Err(Error::data(
                origin,
                format!("the scaling has {} channels but `data` has {d}", scaling.dims()),
            ));
        }
        if lengths.len() != n {
            return Err(Error::data(
                origin,
                format!("`lengths` has {} entries but `data` holds {n} sequences", lengths.len()),
            ));
        }
        let sequences = data
            .chunks_exact(t * d)
            .zip(lengths)
            .enumerate()
            .map(|(i, (block, &length))| read_sequence(origin, block, length, t, d, i))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self { scaling, sequences })
    }
}

fn read_sequence(path: &Path, block: &[f64], length: f64, t: usize, d: usize, i: usize) -> Result<Sequence> {
    if !(length >= 1.0 && length <= t as f64 && length.fract() == 0.0) {
        return Err(Error::data(path, format!("sequence {i}: length {length} is not in 1..={t}")));
    }
    let steps = length as usize;
    let values = block.get(..steps * d).unwrap_or(block).to_vec();
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(Error::data(
            path,
            format!("sequence {i}: step {} channel {} is not finite", k / d, k % d),
        ));
    }
    Ok(Sequence { values, steps })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set() -> SequenceSet {
        let channels = vec![
            Channel { name: "q1".into(), min: -1.0, max: 1.0 },
            Channel { name: "ee_x".into(), min: 0.0, max: 0.5 },
        ];
        let scaling = Scaling::new(channels, Path::new("test")).unwrap();
        let sequences = vec![
            Sequence { values: vec![0.0, 0.25, 1.0, 0.5, -1.0, 0.0], steps: 3 },
            Sequence { values: vec![0.5, 0.1], steps: 1 },
        ];
        SequenceSet { scaling, sequences }
    }

    #[test]
    fn scaling_maps_physical_range_onto_point_one_to_point_nine() {
        let s = set();
        assert!((s.scaling.scale_value(0, -1.0) - 0.1).abs() < 1e-15);
        assert!((s.scaling.scale_value(0, 1.0) - 0.9).abs() < 1e-15);
        assert!((s.scaling.scale_value(1, 0.25) - 0.5).abs() < 1e-15);
        let x = 0.3137;
        assert!((s.scaling.unscale_value(1, s.scaling.scale_value(1, x)) - x).abs() < 1e-15);
    }

    #[test]
    fn npz_schema_round_trips_ragged_sequences() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("babbling.npz");
        let s = set();
        s.write_npz(&path).unwrap();
        assert_eq!(SequenceSet::read_npz(&path).unwrap(), s);
    }

    #[test]
    fn empty_channel_range_is_refused_naming_the_channel() {
        let err = Scaling::new(vec![Channel { name: "tau2".into(), min: 1.0, max: 1.0 }], Path::new("f.npz"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("f.npz") && err.contains("tau2"), "{err}");
    }

    #[test]
    fn non_finite_value_inside_a_sequence_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.npz");
        let mut s = set();
        s.sequences[0].values[3] = f64::NAN;
        s.write_npz(&path).unwrap();
        let err = SequenceSet::read_npz(&path).unwrap_err().to_string();
        assert!(err.contains("sequence 0: step 1 channel 1"), "{err}");
    }
}
