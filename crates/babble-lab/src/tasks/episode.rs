//! Task measures of one scripted episode (`babble sim`'s `metrics.json`), counted with the
//! tasks' own success windows so that a scripted episode and a task demonstration are scored
//! alike: crank revolutions in the task direction, door cycles through
//! [`DoorTask`]'s window (`success_low_deg`..`success_high_deg`: 8-53° for babble's door, whose
//! drive opens 60°; the thesis's door opens 145° and counts 8-138°, §2.3.4.1), drawer
//! excursions of [`DrawerTask`]'s `success_length` (0.36 m, §2.4.3.1).

use babble_sim::episode::{EpisodeConfig, Recording};
use babble_sim::{MechanismConfig, MechanismKind, metrics};
use serde::Serialize;

use super::{DoorTask, DrawerTask};
use crate::error::Result;

/// Task measures of one episode; `None` where they do not apply.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpisodeMetrics {
    /// Recorded samples.
    pub samples: usize,
    /// Simulated duration (s).
    pub duration_s: f64,
    /// The mechanism held, if any.
    pub mechanism: Option<MechanismKind>,
    /// Full crank revolutions in the task direction (§2.3.3).
    pub crank_revolutions: Option<usize>,
    /// Door open–close cycles through the door task's success window (module doc).
    pub door_cycles: Option<usize>,
    /// Drawer out-and-back cycles of the drawer task's success length (module doc).
    pub drawer_cycles: Option<usize>,
    /// Mechanism coordinate at the first sample (rad or m).
    pub mechanism_start: Option<f64>,
    /// Mechanism coordinate at the last sample (rad or m).
    pub mechanism_end: Option<f64>,
    /// Largest |p_ee − h(s)| over the samples (m).
    pub max_loop_closure_violation_m: Option<f64>,
    /// Wall-clock time of the simulation (s).
    pub wall_time_s: f64,
}

/// The measures of `rec`, recorded by `config` in `wall` seconds.
pub fn episode_metrics(config: &EpisodeConfig, rec: &Recording, wall: f64) -> Result<EpisodeMetrics> {
    let s = &rec.mechanism;
    let mut m = EpisodeMetrics {
        samples: rec.time.len(),
        duration_s: rec.time.last().copied().unwrap_or(0.0),
        mechanism: None,
        crank_revolutions: None,
        door_cycles: None,
        drawer_cycles: None,
        mechanism_start: s.first().copied(),
        mechanism_end: s.last().copied(),
        max_loop_closure_violation_m: None,
        wall_time_s: wall,
    };
    let Some(mc) = &config.mechanism else { return Ok(m) };
    let mechanism = mc.build()?;
    m.mechanism = Some(mechanism.kind);
    match mc {
        MechanismConfig::Crank(p) => m.crank_revolutions = Some(metrics::crank_revolutions(s, p.direction)),
        MechanismConfig::Door(_) => m.door_cycles = Some(DoorTask::default().score(s).count),
        MechanismConfig::Drawer(_) => m.drawer_cycles = Some(DrawerTask::default().score(s).count),
    }
    m.max_loop_closure_violation_m = rec.loop_closure_violation(&mechanism).into_iter().reduce(f64::max);
    Ok(m)
}

#[cfg(test)]
mod tests {
    use babble_sim::mechanisms::DoorParams;

    use super::*;

    #[test]
    fn a_scripted_door_episode_counts_cycles_in_the_door_task_s_window() {
        let task = DoorTask::default();
        let (lo, hi) = (task.success_low_deg, task.success_high_deg);
        // Two swings from below the window's low end to past its high end and back, then one
        // that stops short of the high end: two cycles, as the door task would count them.
        let deg = [0.0, hi + 1.0, lo - 1.0, hi + 1.0, lo - 1.0, hi - 5.0, 0.0];
        let rec = Recording {
            time: (0..deg.len()).map(|k| 0.05 * k as f64).collect(),
            mechanism: deg.iter().map(|d: &f64| d.to_radians()).collect(),
            ..Recording::default()
        };
        let config = EpisodeConfig {
            mechanism: Some(MechanismConfig::Door(DoorParams::default())),
            ..Default::default()
        };
        let m = episode_metrics(&config, &rec, 0.0).unwrap();
        assert_eq!((m.door_cycles, m.crank_revolutions, m.drawer_cycles), (Some(2), None, None));
        assert_eq!(m.door_cycles, Some(task.score(&rec.mechanism).count));
        assert_eq!((m.mechanism, m.samples), (Some(MechanismKind::Door), deg.len()));
    }
}
