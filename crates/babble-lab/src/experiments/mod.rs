//! One module per thesis figure or claim, each an [`Experiment`] of the reproduce runner.

pub mod ch3_common;
pub mod ch3_pca;
pub mod ch3_tool_codes;
pub mod ch3_tool_function;
pub mod door_sizes;
pub mod drawer_gen;
pub mod features;
pub mod fig2_12;
pub mod fig2_6;
pub mod fig2_8;
pub mod fig2_9;
pub mod fig3_12;
pub mod fig3_17;
pub mod fig3_6;
pub mod fig3_8;
pub mod pd_compare;

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::reproduce::{Cell, Experiment};

/// Every experiment `babble reproduce` knows, in the thesis's order.
pub fn registry() -> Vec<&'static dyn Experiment> {
    vec![
        &fig2_6::Fig2_6,
        &fig2_8::Fig2_8,
        &door_sizes::DoorSizes,
        &pd_compare::PdCompare,
        &fig2_9::Fig2_9,
        &drawer_gen::DrawerGen,
        &fig2_12::Fig2_12,
        &ch3_pca::FIG3_5,
        &fig3_6::FIG3_6,
        &ch3_pca::FIG3_7,
        &fig3_8::FIG3_8,
        &ch3_tool_codes::FIG3_9,
        &ch3_tool_function::Fig3_10,
        &ch3_tool_codes::FIG3_11,
        &fig3_12::FIG3_12,
        &features::Fig3_13,
        &features::SomBaseline,
        &fig3_17::Fig3_17,
    ]
}

/// The runs of `method` in `situation` as success outcomes, rebuilt from a summary's
/// `success_rate` and `seeds` (none when absent): the Fisher tests of pd-compare and
/// drawer-generalization.
pub(crate) fn summary_outcomes(summary: &serde_json::Value, method: &str, situation: &str) -> Vec<bool> {
    let cell = &summary[method][situation];
    let n = cell["seeds"].as_u64().unwrap_or(0) as usize;
    crate::stats::outcomes_from_rate(cell["success_rate"].as_f64().unwrap_or(0.0), n)
}

/// The result of a cell that fine-tunes once and then runs its task online at several sizes
/// (`cells/<cell>.json`; Figure 2.8's crank diameters, door-sizes' handle radii), read back typed
/// by `reduce`: a missing or mistyped field is an error naming the cell. `R` is one online run,
/// `E` the experiment's further fields (flattened into the same object).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct OnlineCell<R, E> {
    /// Babbling condition.
    pub condition: String,
    /// Seed.
    pub seed: u64,
    /// Whether the offline check passed by the cap (the fine-tuning's outcome).
    pub offline_success: bool,
    /// The fine-tuning's first successful check, or the cap.
    pub iterations: usize,
    /// The experiment's own fields.
    #[serde(flatten)]
    pub extra: E,
    /// The online run per size (its key, e.g. `"0.30"`).
    pub online: BTreeMap<String, R>,
}

impl<R, E> OnlineCell<R, E> {
    /// The online run at size `key` (`what`: "diameter", "radius"); an error naming `cell` and
    /// the field when the file has none.
    pub(crate) fn online_at(&self, cell: &Cell, key: &str, what: &str) -> Result<&R> {
        self.online.get(key).ok_or_else(|| {
            let file = std::path::Path::new("cells").join(crate::reproduce::cell_file_name(&cell.id));
            Error::data(
                file,
                format!("cell `{}`: no online run at {what} {key} m (field `online.{key}`)", cell.id),
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::{self, Settings};

    #[test]
    fn estimates_count_the_shared_chapter3_pipeline_once() {
        let full = Settings::new(false, None, Vec::new());
        let pipeline =
            |e: &&dyn Experiment| e.shared_seconds(&full).iter().any(|(n, _)| *n == ch3_common::PIPELINE);
        let sharing: Vec<&dyn Experiment> = registry().into_iter().filter(pipeline).collect();
        assert!(sharing.len() >= 8, "chapter-3 experiments sharing the pipeline: {}", sharing.len());
        let own: f64 = sharing.iter().map(|e| e.expected_seconds(&full)).sum();
        let (_, shared) = sharing[0].shared_seconds(&full)[0];
        // Each cell's share of its experiment's own part, summed: equal up to rounding.
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9 * b;
        assert!(close(reproduce::expected_seconds(&sharing, &full), own + shared));
        let alone = sharing[0].expected_seconds(&full) + shared;
        assert!(close(reproduce::expected_seconds(&sharing[..1], &full), alone));
        let quick = Settings::new(true, None, Vec::new());
        assert!(sharing.iter().all(|e| e.shared_seconds(&quick).is_empty()));
    }

    #[test]
    fn chapter2_estimates_count_the_shared_crank_fine_tunings_once() {
        let full = Settings::new(false, None, Vec::new());
        let find = |id: &str| registry().into_iter().find(|e| e.id() == id).unwrap();
        let (f26, f28, pd) = (find("fig2.6"), find("fig2.8"), find("pd-compare"));
        let alone: f64 = [f26, f28, pd].iter().map(|e| reproduce::expected_seconds(&[*e], &full)).sum();
        let together = reproduce::expected_seconds(&[f26, f28, pd], &full);
        // Figure 2.8's none/active150/ap1/ap150 and the PD comparison's ap1 are Figure 2.6's
        // bodies: together, only their own parts come on top of Figure 2.6.
        let own = |e: &dyn reproduce::Experiment| -> f64 {
            let cells = e.cells(&full).unwrap();
            cells.iter().map(|c| reproduce::cell_cost(e, &full, c, cells.len()).own).sum()
        };
        let expected = reproduce::expected_seconds(&[f26], &full) + own(f28) + own(pd);
        assert!((together - expected).abs() < 1e-6 * together, "{together} {expected}");
        assert!(together < alone);
    }

    #[test]
    fn the_door_sizes_estimate_counts_figure_2_6s_door_fine_tunings_once() {
        let full = Settings::new(false, None, Vec::new());
        let find = |id: &str| registry().into_iter().find(|e| e.id() == id).unwrap();
        let (f26, doors) = (find("fig2.6"), find("door-sizes"));
        let together = reproduce::expected_seconds(&[f26, doors], &full);
        // The door sizes' cells run on Figure 2.6's door fine-tunings and pre-trainings: only
        // their online runs come on top.
        let cells = doors.cells(&full).unwrap();
        let own: f64 = cells.iter().map(|c| reproduce::cell_cost(doors, &full, c, cells.len()).own).sum();
        let expected = reproduce::expected_seconds(&[f26], &full) + own;
        assert!((together - expected).abs() < 1e-6 * together, "{together} {expected}");
        let alone = reproduce::expected_seconds(&[doors], &full);
        assert!(alone > 10.0 * own, "alone, the door sizes fine-tune the door themselves: {alone} s");
    }

    #[test]
    fn the_estimate_of_a_cell_selection_counts_only_the_selected_cells() {
        use crate::taskbody::{Condition, Sizes, TaskKind};
        let full = Settings::new(false, None, Vec::new());
        let fig2_6 = registry().into_iter().find(|e| e.id() == "fig2.6").unwrap();
        let nowhere = std::path::Path::new("/nonexistent/babble-run");
        let of = |prefix: &str| {
            let s = Settings { cells: Some(prefix.into()), ..full.clone() };
            reproduce::expected_remaining_seconds(&[fig2_6], &s, nowhere).unwrap()
        };
        let sizes = Sizes::for_settings(&full);
        let sizes = &sizes;
        let bodies = |task: Option<TaskKind>| -> f64 {
            let mut total = 0.0;
            for &c in &Condition::ALL {
                for seed in 0..sizes.seeds as u64 {
                    total += sizes.body_shares(c, seed, task).iter().map(|(_, s)| s).sum::<f64>();
                }
            }
            total
        };
        // The crank cells: pre-trainings and crank fine-tunings; the door cells: door
        // fine-tunings on the same pre-trainings, counted once.
        let door_tunings = 50.0 * sizes.expected_fine_tune_seconds(TaskKind::Door);
        let (crank, door) = (bodies(Some(TaskKind::Crank)), bodies(Some(TaskKind::Door)));
        assert!((of("crank/") - crank).abs() < 1e-6 * crank);
        assert!((of("door/") - door).abs() < 1e-6 * door);
        let all = reproduce::expected_remaining_seconds(&[fig2_6], &full, nowhere).unwrap();
        assert!((all - door_tunings - crank).abs() < 1e-6 * all, "{all}");
    }
}
