//! The door sizes of §2.3.4.2: online door opening and closing on doors the network never saw
//! (handle radii 0.45 and 0.40 m beside the trained 0.55 m), after each babbling condition of
//! Figure 2.6. The thesis reports no numbers, only that "in the door opening/closing task, I
//! did not observe significant difference in the performance even with different door sizes".
//!
//! Each cell `<condition>/seed<s>` takes Figure 2.6's cached door fine-tuning of its
//! (condition, seed) ([`fine_tuned`]; in one run folder the door cells of Figure 2.6 computed
//! it, as Figure 2.8 reuses the crank's) and runs the network **online** on each door, as
//! Figure 2.8 runs it on each crank ([`mtrnn_online`]): at step k the measured joint angles
//! and end-effector position replace the corresponding inputs of eq. 2.3, the predicted joint
//! angles are the PD set points. Success on every door is Figure 2.6's: the door covers the
//! success range (8–53°) in at least the cycles the teaching signal covers on the trained door
//! ([`CellResult::taught_count`]) and in no more than the task's (30 at full size).
//!
//! **Choices (the thesis gives no sizes and no placement).**
//! - Radii: 0.45 and 0.40 m, smaller than the trained 0.55 m as Figure 2.8's cranks are
//!   smaller than the trained one. A larger door does not fit babble's arm: at 0.55 m only
//!   about 80° of the arc is reachable (`babble_sim::mechanisms::door`).
//! - Placement ([`resized_door`]): the closed door keeps its handle where the trained door's
//!   is, so the arm attaches in the trained posture and the first input `x(0)` is the trained
//!   one; the hinge moves along the closed door towards the handle, `hinge' = h(0) − r' e` with
//!   `e = (h(0) − hinge) / r` the closed door's direction. Axis, closed angle and travel stay.
//! - Inertia: the door keeps its mass and its width scales with the radius, so `I' = I (r'/r)²`
//!   and the mass felt at the handle, `I / r²` (1.98 kg), is the trained door's. What changes
//!   is only the curvature of the handle's path.
//! - Reach: every door is checked before any training, by inverse kinematics along its arc
//!   from closed through the drive's open angle (60°, [`check_reachable_through`]).
//! - Conditions: all five of Figure 2.6 (none, active150, ap1, ap2, ap150), since their door
//!   fine-tunings exist; Figure 2.8's active1 has no door fine-tuning.
//!
//! The claim is one of no difference ([`no_difference`]), per condition and unseen radius
//! against the trained radius, the weakest deciding ([`door_size_claim`]).

use std::collections::BTreeMap;
use std::path::Path;

use babble_nn::mtrnn::InitialState;
use babble_sim::MechanismConfig;
use babble_sim::mechanisms::DoorParams;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use super::OnlineCell;
use crate::config::ConfigError;
use crate::error::{Error, Result};
use crate::output::{write_csv_text, write_json};
use crate::plot::{Bar, BarPlot, bar_plot};
use crate::reproduce::{
    Cell, CellCost, Claim, Context, Experiment, Reduced, Settings, Verdict, no_difference,
    no_difference_rule, p_text, to_result, typed_results, weakest,
};
use crate::stats::{RateComparison, compare_rates, mean};
use crate::taskbody::{Condition, FineTuning, Sizes, TaskKind, fine_tuned};
use crate::tasks::{DemoParams, SensorNoise, Task, check_reachable_through};
use crate::training::TrainedModel;

use super::fig2_6;
use super::fig2_8::{Feedback, mtrnn_online};

/// Handle radii \[m\]: the trained one (§2.3.3) first, then the unseen ones (choice, module docs).
pub const RADII: [f64; 3] = [0.55, 0.45, 0.40];

/// The unseen radii \[m\].
const UNSEEN: [f64; 2] = [RADII[1], RADII[2]];

/// Door angle through which every door must be reachable \[deg\]: the drive's open angle
/// ([`crate::tasks::DoorTask::open_deg`]'s default).
const REACH_DEG: f64 = 60.0;

/// IK points of the reach check along that arc (one every 1.5°).
const REACH_POINTS: usize = 40;

/// Seconds of one cell's own work at full size: the reach checks and three online door runs of
/// 1339 samples. Measured: 1.6 s for `none/seed0` on Figure 2.6's cached fine-tuning (binary
/// 1246abc, AMD EPYC, both cores busy with other cells).
const ONLINE_SECONDS: f64 = 2.0;

/// The door sizes experiment (§2.3.4.2, claim 2.8-d of `docs/claims-audit.md`).
#[derive(Debug, Clone, Copy, Default)]
pub struct DoorSizes;

/// Figure 2.6's sizes with this experiment's seed count: 10 full (Figure 2.6's), 2 quick (the
/// fewest the rule decides on; Figure 2.6's quick door cells of seeds 0-1 are the same
/// fine-tunings).
pub(crate) fn door_sizes_sizes(settings: &Settings) -> Sizes {
    let seeds = settings.seeds_or(if settings.quick { 2 } else { 10 });
    Sizes { seeds, ..Sizes::for_settings(settings) }
}

/// `trained` with handle radius `radius` \[m\], rescaled about its closed handle (module docs):
/// the handle at the closed angle stays, the hinge moves along the closed door, the inertia
/// scales with the radius squared. A radius that is not finite and positive is refused by name.
pub fn resized_door(trained: &DoorParams, radius: f64) -> Result<DoorParams> {
    if !(radius.is_finite() && radius > 0.0) {
        let msg = format!("must be finite and > 0, got {radius}");
        return Err(ConfigError::field("door sizes", "door.handle_radius", msg).into());
    }
    let closed = trained.lower_deg.to_radians();
    let handle = MechanismConfig::Door(trained.clone()).build()?.handle(closed);
    let hinge = nalgebra::Vector3::from(trained.hinge);
    let along = (handle - hinge) / trained.handle_radius;
    let moved = handle - along * radius;
    let scale = radius / trained.handle_radius;
    Ok(DoorParams {
        handle_radius: radius,
        hinge: [moved.x, moved.y, moved.z],
        inertia: trained.inertia * scale * scale,
        ..trained.clone()
    })
}

/// The door task of `sizes` with handle radius `radius` \[m\] ([`resized_door`]).
pub fn door_with_radius(sizes: &Sizes, radius: f64) -> Result<Task> {
    let Task::Door(mut door) = sizes.door() else {
        return Err(Error::data("door sizes", "Sizes::door is not a door"));
    };
    door.door = resized_door(&door.door, radius)?;
    Ok(Task::Door(door))
}

/// Refuses, before any training, a door size the arm cannot follow through [`REACH_DEG`].
pub fn check_door_reach(sizes: &Sizes, radius: f64, demo: &DemoParams) -> Result<()> {
    let task = door_with_radius(sizes, radius)?;
    check_reachable_through(&task, demo, REACH_DEG.to_radians(), REACH_POINTS).map_err(|e| {
        let msg = format!("handle radius {radius} m: {e}");
        ConfigError::field("door sizes", "door.handle_radius", msg).into()
    })
}

fn radius_key(r: f64) -> String {
    format!("{r:.2}")
}

/// Whether `cycles` is a success: at least the taught cycles (capped at the task's), at most
/// the task's (Figure 2.6's rule, [`crate::taskbody::taught_count`]). A taught count of 0 (a
/// fine-tuning recorded before it was measured) asks for the task's exact count.
fn door_success(cycles: usize, taught: usize, required: usize) -> bool {
    let least = if taught == 0 { required } else { taught.min(required) };
    (least..=required).contains(&cycles)
}

/// One online run of `model` on the door of handle radius `radius`.
fn online_run(sizes: &Sizes, model: &TrainedModel, radius: f64, taught: usize) -> Result<DoorRun> {
    let task = door_with_radius(sizes, radius)?;
    let run = mtrnn_online(
        &task,
        &sizes.demo(),
        &SensorNoise::default(),
        model,
        InitialState::Sequence(0),
        sizes.door_steps,
        Feedback::FULL,
    )?;
    Ok(DoorRun {
        success: door_success(run.score.count, taught, sizes.door_cycles),
        cycles: run.score.count,
        max_deg: run.score.progress,
    })
}

impl Experiment for DoorSizes {
    fn id(&self) -> &'static str {
        "door-sizes"
    }
    fn title(&self) -> &'static str {
        "door: online generation on unseen door sizes (handle radii 0.45, 0.40 m) after babbling"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        if settings.quick {
            // Measured: 32 s alone (`babble reproduce door-sizes --quick`, its own fine-tunings,
            // one job, both cores busy); beside Figure 2.6 only the online runs.
            return 35.0;
        }
        // Its own part: the online runs; the door fine-tunings are Figure 2.6's (`cell_seconds`).
        let sizes = door_sizes_sizes(settings);
        ONLINE_SECONDS * (Condition::ALL.len() * sizes.seeds) as f64
    }
    fn cell_seconds(&self, settings: &Settings, cell: &Cell) -> Option<CellCost> {
        if settings.quick {
            return None;
        }
        let sizes = door_sizes_sizes(settings);
        let (condition, seed) = fig2_6::cell_condition(cell).ok()?;
        Some(CellCost {
            own: ONLINE_SECONDS,
            shared: sizes.body_shares(condition, seed, Some(TaskKind::Door)),
        })
    }
    fn cells(&self, settings: &Settings) -> Result<Vec<Cell>> {
        let sizes = door_sizes_sizes(settings);
        let demo = sizes.demo();
        for r in RADII {
            check_door_reach(&sizes, r, &demo)?;
        }
        Ok(Condition::ALL
            .iter()
            .flat_map(|c| {
                (0..sizes.seeds as u64).map(move |s| Cell {
                    id: format!("{}/seed{s}", c.name()),
                    params: json!({"condition": c.name(), "seed": s}),
                })
            })
            .collect())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        let sizes = door_sizes_sizes(ctx.settings);
        let (condition, seed) = fig2_6::cell_condition(cell)?;
        let tuning = sizes.for_task(TaskKind::Door);
        let babbling = tuning.babbling(condition, seed);
        let request = FineTuning {
            experiment: "door-sizes",
            cell: &cell.id,
            kind: TaskKind::Door,
            sizes: &tuning,
            babbling: babbling.as_ref(),
            seed,
        };
        let done = fine_tuned(ctx, &request)?;
        let taught = done.outcome.taught_count;
        let mut online = BTreeMap::new();
        for r in RADII {
            online.insert(radius_key(r), online_run(&sizes, &done.model, r, taught)?);
        }
        let success = done.outcome.success_iteration;
        let result = CellResult {
            condition: condition.name().to_string(),
            seed,
            offline_success: success.is_some(),
            iterations: success.unwrap_or(tuning.max_iterations),
            extra: Taught { taught_count: taught },
            online,
        };
        to_result(cell, &result)
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        let sizes = door_sizes_sizes(ctx.settings);
        let typed: Vec<(&Cell, CellResult)> = typed_results(results)?;
        let mut summary = json!({"sizes": sizes, "radii": RADII});
        let (mut bars, mut rows) = (Vec::new(), Vec::new());
        for c in present(&typed) {
            for r in RADII {
                let runs = runs_at(&typed, c, r)?;
                let rate = success_rate(&runs);
                let cycles = mean(&runs.iter().map(|(_, x)| x.cycles as f64).collect::<Vec<_>>());
                let key = radius_key(r);
                summary[c.name()][&key] =
                    json!({"success_rate": rate, "cycles_mean": cycles, "seeds": runs.len()});
                bars.push(Bar { label: format!("{} {key}", c.name()), mean: rate, spread: 0.0 });
                rows.push(vec![c.name().to_string(), key, rate.to_string(), cycles.to_string()]);
            }
        }
        write_json(&dir.join("summary.json"), &summary)?;
        write_csv_text(
            &dir.join("success.csv"),
            &["condition", "radius_m", "success_rate", "cycles_mean"],
            &rows,
        )?;
        let plot = BarPlot {
            title: "Door, online generation: success rate by condition and handle radius [m]".into(),
            y_label: "success rate".into(),
            bars,
        };
        let [_, png] = bar_plot(&dir.join("door_sizes"), &plot)?;
        Ok(Reduced {
            claims: vec![door_size_claim(&typed, &sizes)?],
            figures: vec![fig2_6::relative(dir, &png)],
            ..Reduced::default()
        })
    }
}

/// One online door run of a cell.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct DoorRun {
    /// Whether the run is a success (module docs).
    pub success: bool,
    /// Cycles covering the success range.
    pub cycles: usize,
    /// Largest door angle reached \[deg\].
    pub max_deg: f64,
}

/// A door-sizes cell's result: the online run per handle radius (`"0.55"`, `"0.45"`, `"0.40"`).
pub(crate) type CellResult = OnlineCell<DoorRun, Taught>;

/// Door-sizes' further cell field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct Taught {
    /// Cycles the teaching signal covers on the trained door (the success threshold).
    pub taught_count: usize,
}

/// The online run at radius `key`.
fn online_at<'a>(r: &'a CellResult, cell: &Cell, key: &str) -> Result<&'a DoorRun> {
    r.online_at(cell, key, "radius")
}

/// The conditions with at least one cell, in Figure 2.6's order (a `--cells` run has fewer).
fn present(typed: &[(&Cell, CellResult)]) -> Vec<Condition> {
    Condition::ALL.into_iter().filter(|c| typed.iter().any(|(_, r)| r.condition == c.name())).collect()
}

/// The online runs of `condition` at radius `r`, (seed, run) in seed order.
fn runs_at(typed: &[(&Cell, CellResult)], condition: Condition, r: f64) -> Result<Vec<(u64, DoorRun)>> {
    let key = radius_key(r);
    let mut runs: Vec<(u64, DoorRun)> = typed
        .iter()
        .filter(|(_, x)| x.condition == condition.name())
        .map(|(c, x)| online_at(x, c, &key).map(|run| (x.seed, *run)))
        .collect::<Result<_>>()?;
    runs.sort_by_key(|&(seed, _)| seed);
    Ok(runs)
}

fn success_rate(runs: &[(u64, DoorRun)]) -> f64 {
    mean(&runs.iter().map(|(_, r)| f64::from(u8::from(r.success))).collect::<Vec<_>>())
}

fn wins(runs: &[(u64, DoorRun)]) -> Vec<bool> {
    runs.iter().map(|(_, r)| r.success).collect()
}

/// One part of the claim: `condition`'s trained radius against the unseen radius `r`.
struct Part {
    condition: Condition,
    radius: f64,
    cmp: RateComparison,
}

/// `condition`'s rates and mean cycles at every radius (`none 100/90/100 (30.0/29.1/30.0
/// cycles)`) and its parts: the trained radius against each unseen one.
fn condition_parts(typed: &[(&Cell, CellResult)], condition: Condition) -> Result<(String, Vec<Part>)> {
    let trained = runs_at(typed, condition, RADII[0])?;
    let (mut rates, mut cycles, mut parts) = (Vec::new(), Vec::new(), Vec::new());
    for r in RADII {
        let runs = runs_at(typed, condition, r)?;
        rates.push(format!("{:.0}", 100.0 * success_rate(&runs)));
        cycles.push(format!("{:.1}", mean(&runs.iter().map(|(_, x)| x.cycles as f64).collect::<Vec<_>>())));
        if UNSEEN.contains(&r) {
            let cmp = compare_rates(&wins(&trained), &wins(&runs));
            parts.push(Part { condition, radius: r, cmp });
        }
    }
    Ok((format!("{} {} ({} cycles)", condition.name(), rates.join("/"), cycles.join("/")), parts))
}

/// Online success rate on the trained door below which a part of the door-size claim cannot
/// count as reproduced: "no difference in the performance" presumes a performance, and a
/// condition that fails the trained door online in most seeds shows none (babble's floor; the
/// thesis gives no number, its door conditions succeed in 80-100 % of runs, §2.3.4.1).
pub const TRAINED_DOOR_FLOOR: f64 = 0.5;

/// One condition and unseen radius: [`no_difference`], except that a part whose trained-door
/// online rate is below [`TRAINED_DOOR_FLOOR`] is not reproduced (equal failure is not equal
/// performance).
fn part_verdict(p: &Part) -> Verdict {
    match no_difference(&p.cmp) {
        Verdict::Reproduced | Verdict::Partly if p.cmp.rates.0 < TRAINED_DOOR_FLOOR => Verdict::NotReproduced,
        v => v,
    }
}

/// 2.8-d: the door succeeds online as often on the unseen sizes as on the trained one. A
/// claim of no difference ([`no_difference`]) for each condition and each unseen radius,
/// Fisher's test of the trained radius's online successes against that radius's; the weakest
/// part decides (reading: the thesis's "no significant difference" is meant of every
/// condition and every size, so one significant gap refutes it, and a 1-seed or absent
/// condition leaves it inconclusive).
fn door_size_claim(typed: &[(&Cell, CellResult)], sizes: &Sizes) -> Result<Claim> {
    let mut parts = Vec::new();
    let mut rates = Vec::new();
    for c in present(typed) {
        let (text, mine) = condition_parts(typed, c)?;
        rates.push(text);
        parts.extend(mine);
    }
    // No part (no cell) is inconclusive too: `weakest` of nothing.
    let verdict = weakest(parts.iter().map(part_verdict));
    let largest = parts.iter().max_by(|a, b| a.cmp.difference.abs().total_cmp(&b.cmp.difference.abs()));
    let gap = largest.map_or("no cells".to_string(), |p| {
        // `+ 0.0`: no "-0 points" for equal rates.
        format!("{} at {:.2} m, {:+.0} points", p.condition.name(), p.radius, -100.0 * p.cmp.difference + 0.0)
    });
    let n = parts.iter().map(|p| p.cmp.n).min().unwrap_or(0);
    let tests: Vec<String> = parts
        .iter()
        .map(|p| format!("{} {:.2} m p = {}", p.condition.name(), p.radius, p_text(p.cmp.fisher.p)))
        .collect();
    Ok(Claim {
        claim: "door: online generation succeeds as often on unseen door sizes as on the trained one".into(),
        thesis: "no significant difference in the performance with different door sizes (§2.3.4.2; no \
                 sizes or numbers)"
            .into(),
        ours: format!(
            "online success % (mean cycles) at 0.55/0.45/0.40 m: {}; largest gap (unseen - trained): {gap} ({} seed(s), {} \
             cycles; choice: smaller doors about the trained closed handle, inertia by radius squared)",
            rates.join(", "),
            sizes.seeds,
            sizes.door_cycles
        ),
        verdict,
        rule: format!(
            "per condition and unseen radius (0.45, 0.40 m) against the trained 0.55 m, {}; a part whose \
             trained door succeeds online in under {:.0} % of seeds is not reproduced (no performance to \
             keep); the weakest condition and radius decide",
            no_difference_rule("trained", "unseen"),
            100.0 * TRAINED_DOOR_FLOOR
        ),
        test: format!("Fisher, trained vs unseen radius: {}; n = {n} per group", tests.join(", ")),
        cells: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The door fine-tunings are cached under (task, sizes with the seed count zeroed, babbling,
    /// seed): the door sizes find Figure 2.6's door cells' in the same run folder only if these
    /// are equal, at full size and quick, under both joint readings.
    #[test]
    fn the_door_sizes_reuse_figure_2_6s_door_fine_tunings() {
        for (quick, joint_model) in
            [(false, babble_sim::JointModel::PassiveRich), (true, babble_sim::JointModel::Literal)]
        {
            let settings = Settings { joint_model, ..Settings::new(quick, None, Vec::new()) };
            let fig2_6 = Sizes::for_settings(&settings).for_task(TaskKind::Door);
            let here = door_sizes_sizes(&settings).for_task(TaskKind::Door);
            assert_eq!(fig2_6.keyed(), here.keyed());
            for c in Condition::ALL {
                for seed in [0, 7] {
                    assert_eq!(fig2_6.babbling(c, seed), here.babbling(c, seed), "{c:?}");
                }
            }
        }
    }

    #[test]
    fn a_smaller_door_keeps_the_closed_handle_and_the_mass_felt_at_it() {
        let trained = DoorParams::default();
        let handle = |d: &DoorParams| MechanismConfig::Door(d.clone()).build().unwrap().handle(0.0);
        for r in UNSEEN {
            let small = resized_door(&trained, r).unwrap();
            assert!((handle(&small) - handle(&trained)).norm() < 1e-12, "closed handle moved at {r} m");
            let hinge = nalgebra::Vector3::from(small.hinge);
            assert!(((handle(&small) - hinge).norm() - r).abs() < 1e-12);
            let felt = |d: &DoorParams| d.inertia / (d.handle_radius * d.handle_radius);
            assert!((felt(&small) - felt(&trained)).abs() < 1e-12);
        }
        let same = resized_door(&trained, trained.handle_radius).unwrap();
        let moved = nalgebra::Vector3::from(same.hinge) - nalgebra::Vector3::from(trained.hinge);
        assert!(
            moved.norm() < 1e-12 && same.inertia == trained.inertia,
            "the trained size is the trained door"
        );
    }

    #[test]
    fn every_door_size_is_reachable_and_a_bad_radius_is_refused_by_field_name() {
        let sizes = door_sizes_sizes(&Settings::new(false, None, Vec::new()));
        let demo = sizes.demo();
        for r in RADII {
            check_door_reach(&sizes, r, &demo).unwrap_or_else(|e| panic!("{r} m: {e}"));
        }
        // A 1.2 m door: the arm cannot follow its 60° arc (a 1.2 m chord).
        let far = check_door_reach(&sizes, 1.2, &demo).unwrap_err().to_string();
        assert!(far.contains("door.handle_radius") && far.contains("cannot follow"), "{far}");
        for bad in [0.0, -0.4, f64::NAN] {
            let err = door_with_radius(&sizes, bad).unwrap_err().to_string();
            assert!(err.contains("door.handle_radius") && err.contains("> 0"), "{err}");
        }
    }

    #[test]
    fn door_success_is_figure_2_6s_taught_count_rule() {
        assert!(door_success(30, 30, 30));
        assert!(!door_success(29, 30, 30) && !door_success(31, 30, 30), "neither fewer nor more");
        assert!(door_success(28, 28, 30), "the cycles the teaching covers suffice");
        assert!(!door_success(0, 0, 30), "an unmeasured taught count asks for every cycle");
    }

    fn cell(id: &str) -> Cell {
        Cell { id: id.into(), params: json!({}) }
    }

    /// `seeds` cells of every condition; condition `c`'s online run at radius index `i` (0:
    /// 0.55, 1: 0.45, 2: 0.40 m) of seed `s` succeeds when `wins(c, i, s)`.
    fn cells(seeds: u64, wins: impl Fn(Condition, usize, u64) -> bool) -> Vec<(Cell, CellResult)> {
        let mut out = Vec::new();
        for c in Condition::ALL {
            for seed in 0..seeds {
                let online = (0..RADII.len())
                    .map(|i| {
                        let success = wins(c, i, seed);
                        let run = DoorRun { success, cycles: if success { 30 } else { 12 }, max_deg: 60.0 };
                        (radius_key(RADII[i]), run)
                    })
                    .collect();
                let r = CellResult {
                    condition: c.name().into(),
                    seed,
                    offline_success: true,
                    iterations: 4000,
                    extra: Taught { taught_count: 30 },
                    online,
                };
                out.push((cell(&format!("{}/seed{seed}", c.name())), r));
            }
        }
        out
    }

    fn claim(cells: &[(Cell, CellResult)]) -> Claim {
        let typed: Vec<(&Cell, CellResult)> = cells.iter().map(|(c, r)| (c, r.clone())).collect();
        door_size_claim(&typed, &door_sizes_sizes(&Settings::new(false, None, Vec::new()))).unwrap()
    }

    #[test]
    fn no_difference_across_door_sizes_has_each_of_the_four_answers() {
        // Every condition succeeds on every door: no difference.
        assert_eq!(claim(&cells(10, |_, _, _| true)).verdict, Verdict::Reproduced);
        // ap150 fails one seed of ten at 0.40 m: 10 points, within the margin.
        let one = |c, i, s| !(c == Condition::Ap150 && i == 2 && s == 0);
        assert_eq!(claim(&cells(10, one)).verdict, Verdict::Reproduced);
        // ap1 fails three of ten at 0.45 m: 30 points, Fisher p = 0.211.
        let three = |c, i, s| !(c == Condition::Ap1 && i == 1 && s < 3);
        assert_eq!(claim(&cells(10, three)).verdict, Verdict::Partly);
        // none fails half the seeds at 0.40 m: 50 points, p = 0.033; the other conditions'
        // agreement does not rescue it.
        let half = |c, i, s| !(c == Condition::None && i == 2 && s < 5);
        let c = claim(&cells(10, half));
        assert_eq!(c.verdict, Verdict::NotReproduced);
        assert!(
            c.test.contains("none 0.40 m p = 0.033") && c.ours.contains("none at 0.40 m, -50 points"),
            "{c:?}"
        );
        // Failing every door alike is no performance kept: today's no-difference rule alone
        // would call it reproduced.
        let fails = claim(&cells(10, |_, _, _| false));
        assert_eq!(fails.verdict, Verdict::NotReproduced, "{fails:?}");
        // ap2 succeeds on the trained door in 4 of 10 and on the unseen ones alike: below the
        // floor, not reproduced, though the rates do not differ.
        let weak = |c, _, s| c != Condition::Ap2 || s < 4;
        assert_eq!(claim(&cells(10, weak)).verdict, Verdict::NotReproduced);
        // One seed decides nothing.
        assert_eq!(claim(&cells(1, |_, _, _| true)).verdict, Verdict::Inconclusive);
        assert_eq!(claim(&[]).verdict, Verdict::Inconclusive);
    }

    #[test]
    fn a_cell_result_with_a_missing_radius_or_misspelt_field_is_an_error_naming_the_cell() {
        let (c, r) = cells(1, |_, _, _| true).remove(0);
        let good = to_result(&c, &r).unwrap();
        let results = [(c.clone(), good.clone())];
        let typed: Vec<(&Cell, CellResult)> = typed_results(&results).unwrap();
        assert_eq!(typed[0].1, r);
        let err = online_at(&typed[0].1, &c, "0.30").unwrap_err().to_string();
        assert!(err.contains("none__seed0.json") && err.contains("online.0.30"), "{err}");
        let mut bad = good;
        bad["taugt_count"] = bad["taught_count"].take();
        bad.as_object_mut().unwrap().remove("taught_count");
        let err = typed_results::<CellResult>(&[(c, bad)]).unwrap_err().to_string();
        assert!(err.contains("none__seed0.json") && err.contains("taught_count"), "{err}");
    }
}
