//! The tabletop babbling dataset of chapter 3 (§3.3.3) as `babble table dataset` and the Python
//! `babble.tabletop.dataset` make it: the tools, the world parameters (Table 3.2 defaults, or a
//! TOML file of `WorldParams`), checked before any motion runs, then the protocol's 128 motions
//! per tool.

use std::path::Path;

use babble_nn::matrix::Matrix;
use babble_table::{Dataset, ToolKind, WorldParams, generate_dataset};

use crate::config::Validate;
use crate::config::{self, ConfigError};
use crate::error::Result;
use crate::memory::{self, TableRun};

/// Motions of the babbling protocol per tool (§3.3.3: 256 for the two training tools).
pub(crate) const MOTIONS_PER_TOOL: usize = 128;

/// The tools of a comma-separated list (`"I,T"`), as `--tools` takes them.
pub(crate) fn parse_tools(list: &str) -> std::result::Result<Vec<ToolKind>, ConfigError> {
    ToolKind::parse_list(list).map_err(|e| ConfigError::field("tools", "tools", e.to_string()))
}

/// The world parameters of the TOML file `config` (omitted fields keep the defaults), or the
/// defaults, checked for a run of `motions` motions: the values, then the memory the run needs.
pub fn world_params(config: Option<&Path>, motions: usize) -> std::result::Result<WorldParams, ConfigError> {
    let origin = config.map_or_else(|| "world parameters".to_string(), |p| p.display().to_string());
    let params: WorldParams = match config {
        None => WorldParams::default(),
        Some(path) => config::load(path)?,
    };
    params.validate(&origin)?;
    memory::check(&TableRun { params: &params, motions }, &origin)?;
    Ok(params)
}

/// The babbling dataset of `tools` (a `--tools` list) in the world of `config` (see
/// [`world_params`]), every random draw from `seed`; also returns the tools and the parameters
/// it ran with. Bad input is refused before any motion runs.
pub fn dataset(
    tools: &str,
    config: Option<&Path>,
    seed: u64,
) -> Result<(Vec<ToolKind>, WorldParams, Dataset)> {
    let tools = parse_tools(tools)?;
    let params = world_params(config, MOTIONS_PER_TOOL * tools.len())?;
    let data = generate_dataset(&tools, &params, seed)?;
    Ok((tools, params, data))
}

/// Camera images of shape `(..., height, width)` (e.g. the dataset's `N x T x H x W`) as rows of
/// `height * width` pixels in `[0, 1]`, plus the leading dimensions: the input of the
/// autoencoder (`babble features`, the Python `babble.Autoencoder`). `origin` names the array
/// in errors.
pub fn image_rows(
    values: Vec<f64>,
    shape: &[usize],
    width: usize,
    height: usize,
    origin: &str,
) -> std::result::Result<(Matrix, Vec<usize>), ConfigError> {
    let bad = |message: String| ConfigError { origin: origin.to_string(), line: None, field: None, message };
    let rank = shape.len();
    if rank < 2 {
        return Err(bad(format!(
            "images must be ... x {height} x {width} (H x W last), have shape {shape:?}"
        )));
    }
    let (h, w) = (shape[rank - 2], shape[rank - 1]);
    if (h, w) != (height, width) {
        return Err(bad(format!(
            "images are {w} x {h} pixels (W x H), the autoencoder expects {width} x {height}"
        )));
    }
    let lead = shape[..rank - 2].to_vec();
    let n = lead.iter().try_fold(1_usize, |a, &b| a.checked_mul(b));
    let Some(n) = n.filter(|n| n.checked_mul(h * w) == Some(values.len())) else {
        return Err(bad(format!("{} values do not fill the shape {shape:?}", values.len())));
    };
    let images =
        Matrix::from_vec(n, h * w, values).ok_or_else(|| bad("images do not fit a matrix".into()))?;
    babble_nn::autoencoder::check_images(&images, h * w, origin).map_err(|e| bad(e.to_string()))?;
    Ok((images, lead))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_misspelt_tool_and_a_bad_world_field_are_config_errors_naming_them() {
        let err = dataset("I,Q", None, 0).unwrap_err();
        assert!(matches!(err, crate::Error::Config(_)), "{err}");
        assert!(err.to_string().contains('Q'), "{err}");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("world.toml");
        std::fs::write(&path, "[camera]\nwidht = 32\n").unwrap();
        let err = world_params(Some(&path), 128).unwrap_err();
        assert!(err.to_string().contains("world.toml") && err.to_string().contains("widht"), "{err}");
    }

    #[test]
    fn images_of_the_wrong_size_or_range_are_refused_naming_the_array() {
        let err = image_rows(vec![0.5; 2 * 24 * 30], &[2, 24, 30], 32, 24, "x.npz `images`").unwrap_err();
        assert!(err.to_string().contains("30 x 24") && err.to_string().contains("x.npz"), "{err}");
        let mut v = vec![0.5; 2 * 3 * 24 * 32];
        v[7] = 2.0;
        assert!(image_rows(v, &[2, 3, 24, 32], 32, 24, "a").is_err());
        let (m, lead) = image_rows(vec![0.5; 2 * 3 * 24 * 32], &[2, 3, 24, 32], 32, 24, "a").unwrap();
        assert_eq!((m.rows(), m.cols(), lead), (6, 768, vec![2, 3]));
    }
}
