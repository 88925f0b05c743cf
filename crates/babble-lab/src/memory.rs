//! Memory budgets: a config whose sizes would need more memory than the machine has is refused
//! before any work starts, with the number it would need (`babble babble --count 10000000`
//! would otherwise grow toward 115 GB and be killed hours later).
//!
//! Each config kind that sizes large buffers implements [`MemoryEstimate`]: an upper estimate
//! of the bytes its run keeps at once, counted from its own fields,
//!
//! ```text
//! bytes ≈ values held at once × 8 (f64) × copies (the data and its npz or image buffer)
//! ```
//!
//! computed in `f64` so that no product can overflow. [`check`] compares it with
//! [`machine_bytes`]: the smaller of the physical memory (`MemTotal` of `/proc/meminfo`) and
//! the cgroup limit (`memory.max`), or `BABBLE_MEMORY_BYTES` when set (for tests and for
//! machines where neither can be read). Where none is known, only estimates above 2^64 bytes
//! are refused.
//!
//! ```
//! use babble_lab::babbling::BabblingConfig;
//! use babble_lab::memory::MemoryEstimate;
//! let c = BabblingConfig { count: 10_000_000, ..BabblingConfig::default() };
//! assert!(c.memory_bytes() > 100e9); // 10^7 motions x 30 steps x 24 channels x 8 B x 2
//! ```

use crate::config::ConfigError;

/// Bytes of one `f64`.
const F64: f64 = 8.0;

/// What a config's run would hold in memory at once, at most \[bytes\].
pub trait MemoryEstimate {
    /// The estimate \[bytes\]; `f64` so that huge sizes do not overflow.
    fn memory_bytes(&self) -> f64;
    /// The field that sizes the run, named in the refusal (`count`, `duration`).
    fn memory_field(&self) -> &'static str;
}

/// The memory this process may use \[bytes\], if known (see the module docs).
pub(crate) fn machine_bytes() -> Option<f64> {
    if let Some(v) = std::env::var("BABBLE_MEMORY_BYTES").ok().and_then(|s| s.trim().parse::<f64>().ok()) {
        return Some(v);
    }
    let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|t| {
        let line = t.lines().find(|l| l.starts_with("MemTotal:"))?;
        let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kb * 1024.0)
    });
    let cgroup = ["/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"]
        .iter()
        .find_map(|p| std::fs::read_to_string(p).ok()?.trim().parse::<f64>().ok());
    match (total, cgroup) {
        (Some(t), Some(c)) => Some(t.min(c)),
        (t, c) => t.or(c),
    }
}

/// Refuses `value` when its run would need more memory than the machine has.
pub fn check<T: MemoryEstimate>(value: &T, origin: &str) -> Result<(), ConfigError> {
    check_bytes(value.memory_bytes(), machine_bytes(), origin, value.memory_field())
}

/// Refuses `needed` bytes above `available` (or above 2^64 when `available` is unknown).
pub(crate) fn check_bytes(
    needed: f64,
    available: Option<f64>,
    origin: &str,
    field: &str,
) -> Result<(), ConfigError> {
    let limit = available.unwrap_or(u64::MAX as f64);
    if needed.is_finite() && needed <= limit {
        return Ok(());
    }
    let have =
        available.map_or_else(|| "more than can be addressed".to_string(), |a| format!("{} here", gb(a)));
    Err(ConfigError::field(
        origin,
        field,
        format!("the run would need about {} of memory ({have}); make it smaller", gb(needed)),
    ))
}

/// `bytes` as gigabytes for messages.
fn gb(bytes: f64) -> String {
    if bytes.is_finite() { format!("{:.1} GB", bytes / 1e9) } else { "unboundedly much".into() }
}

/// Channels of the chapter-2 dataset (7 angles, 7 velocities, 7 torques, 3 hand coordinates).
const ARM_CHANNELS: f64 = 24.0;

impl MemoryEstimate for crate::babbling::BabblingConfig {
    /// The sequences (`count × window_steps × 24` values) and the npz array built from them.
    fn memory_bytes(&self) -> f64 {
        self.count as f64 * self.window_steps as f64 * ARM_CHANNELS * F64 * 2.0
    }
    fn memory_field(&self) -> &'static str {
        "count"
    }
}

/// `f64` values of one sample of a recorded episode of an `n`-joint arm: time, q, measured q,
/// q̇, τ (4n), hand and measured hand (6), mechanism coordinate and handle force (4).
fn episode_row(n: f64) -> f64 {
    1.0 + 4.0 * n + 6.0 + 4.0
}

impl MemoryEstimate for babble_sim::episode::EpisodeConfig {
    /// The recording (`duration / sample_interval + 1` samples of 7-joint rows) and its npz copy.
    fn memory_bytes(&self) -> f64 {
        let samples = (self.duration / self.sample_interval).max(0.0) + 1.0;
        let bytes = samples * episode_row(self.initial_q.len() as f64) * F64 * 2.0;
        if bytes.is_nan() { f64::INFINITY } else { bytes }
    }
    fn memory_field(&self) -> &'static str {
        "duration"
    }
}

impl MemoryEstimate for crate::training::TrainingConfig {
    /// Training's buffers are sized by the dataset, which is checked when read.
    fn memory_bytes(&self) -> f64 {
        0.0
    }
    fn memory_field(&self) -> &'static str {
        "preset"
    }
}

/// A tabletop run: one rendered episode (`table render`) or a dataset of `motions` motions.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TableRun<'a> {
    /// The world.
    pub params: &'a babble_table::WorldParams,
    /// Motions recorded at once (1 for `table render`, 128 per tool for `table dataset`).
    pub motions: usize,
}

impl MemoryEstimate for TableRun<'_> {
    /// The camera's render buffer (`render_width × render_height` f64 per worker), every
    /// recorded camera image (`motions × steps × width × height` f64, twice: the recordings
    /// and the npz array), and for one episode its frames (12 bytes per render pixel and step:
    /// the f64 scene and the 8-bit pictures of the strip or GIF).
    fn memory_bytes(&self) -> f64 {
        let (cam, steps) = (&self.params.camera, self.params.protocol.steps as f64);
        let render = cam.render_width as f64 * cam.render_height as f64;
        let image = cam.width as f64 * cam.height as f64;
        let frames = if self.motions <= 1 { steps * render * 12.0 } else { 0.0 };
        let workers = std::thread::available_parallelism().map_or(1.0, |n| n.get() as f64);
        render * F64 * workers + self.motions as f64 * steps * image * F64 * 2.0 + frames
    }
    fn memory_field(&self) -> &'static str {
        "camera"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_issue_s_ten_million_motions_need_about_115_gb_and_are_refused_on_24_gb() {
        let c = crate::babbling::BabblingConfig { count: 10_000_000, ..Default::default() };
        // 10^7 x 30 x 24 x 8 B x 2 = 115.2 GB.
        assert!((c.memory_bytes() - 115.2e9).abs() < 1e6, "{}", c.memory_bytes());
        let err = check_bytes(c.memory_bytes(), Some(24e9), "cli", c.memory_field()).unwrap_err();
        assert!(err.to_string().contains("115.2 GB") && err.to_string().contains("24.0 GB"), "{err}");
        assert!(
            check_bytes(crate::babbling::BabblingConfig::default().memory_bytes(), Some(24e9), "c", "n")
                .is_ok()
        );
    }

    #[test]
    fn sizes_beyond_any_machine_are_refused_even_when_its_memory_is_unknown() {
        let c = babble_sim::episode::EpisodeConfig { duration: 1e300, ..Default::default() };
        assert!(check_bytes(c.memory_bytes(), None, "sim.toml", "duration").is_err());
        assert!(check_bytes(f64::NAN, None, "x", "y").is_err());
        assert!(check_bytes(1e6, None, "x", "y").is_ok());
    }
}
