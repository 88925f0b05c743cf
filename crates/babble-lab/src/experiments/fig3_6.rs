//! Figure 3.6 (§3.4.1.2): the object's position decides where the generated motion grasps the
//! tool — the thesis: the top when the object is close to the robot, the bottom when it is away,
//! even with untrained tools.
//!
//! For each tool and each grasping test motion (Figure 3.12's set), the robot is shown the
//! initial state and the target image at `st = 30` rendered **without the tool** (§3.4.1.2:
//! "to prevent determining the grasping position directly from the target image, it is shown
//! without the tool"); eq. 3.4 infers `Cs(0)`, `Ce(0)`, the generated motion is executed, and
//! the grasping position is the protocol touch nearest to where the hand took the tool
//! ([`crate::toolbody::trials`]: touches 0, 1 bottom, 2, 3 top). The object is *close* when its
//! start lies nearer the robot than the mean `y` of the four protocol locations (locations 0,
//! 1 at `y` = 0.42, 0.52 m), *away* otherwise (0.72, 0.70 m).
//!
//! summary.json gives per tool and object position the fractions of generated motions grasping
//! the top, the bottom, or not at all, and whether the rule holds: `top > bottom` for close
//! objects and `bottom > top` for away ones. At full size the target motions themselves grasp
//! top and bottom equally often at every location (the protocol crosses touch with location;
//! `target_top` reports the tested subset's share), so a rule that holds comes from the network,
//! not from the targets. One picture per tool shows a close and an
//! away case (initial scene translucent, target clear, then the executed motion's last frame),
//! and their episodes are written as GIFs.

use super::ch3_common::ToolExperiment;
use std::path::{Path, PathBuf};

use babble_table::render::encode_png;
use babble_table::{Motion, TableModel, ToolKind};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::output::{write_atomic, write_csv_text, write_json};
use crate::reproduce::{
    Cell, Claim, Context, Evidence, QUALITATIVE_ALPHA, Reduced, Verdict, to_result, typed_results, verdict,
    weakest,
};
use crate::stats::fisher_exact;
use crate::toolbody::pictures::{self, render, setup_picture, side_by_side, stacked};
use crate::toolbody::trials::toolless_state;
use crate::toolbody::{Ch3Config, Pipeline, TargetImage, ToolData, TrialRecord};

use super::ch3_common::{cell_tool, relative};
use super::fig3_12::config;
use crate::toolbody::is_trained;

/// One generated motion's grasp.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct GraspCase {
    /// The tool.
    pub tool: ToolKind,
    /// The target motion's index in `Motion::all_for`.
    pub motion: usize,
    /// Whether the object starts close to the robot (module doc).
    pub close: bool,
    /// Touch of the target motion (0..4).
    pub target_touch: usize,
    /// Touch the executed generated motion grasped, if it grasped.
    pub grasp_touch: Option<usize>,
}

/// Whether an object starting at `y` is close to the robot (module doc).
pub(crate) fn is_close(c: &Ch3Config, y: f64) -> bool {
    let locs = &c.world.protocol.object_locations;
    y < locs.iter().map(|l| l[1]).sum::<f64>() / locs.len() as f64
}

fn trials(ctx: &Context<'_>, tool: ToolKind) -> Result<(Ch3Config, Vec<TrialRecord>)> {
    let c = config(ctx.settings);
    let pipeline = Pipeline::new(c.clone(), ctx.cache, ctx.progress);
    let t = pipeline.trials(tool, &c.test_indices(), c.generation.st, TargetImage::WithoutTool)?;
    Ok((c, t))
}

fn run(ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
    let tool = cell_tool(cell)?;
    let (c, trials) = trials(ctx, tool)?;
    let all = Motion::all_for(tool);
    let cases = trials
        .iter()
        .map(|t| {
            let m =
                all.get(t.motion).ok_or_else(|| Error::data(tool.name(), format!("motion {}", t.motion)))?;
            Ok(GraspCase {
                tool,
                motion: t.motion,
                close: is_close(&c, t.initial_object[1]),
                target_touch: m.touch,
                grasp_touch: t.grasp_touch,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    to_result(cell, &CellResult { tool, cases })
}

/// A cell's result (`cells/tool__<tool>.json`), read back typed by `reduce`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct CellResult {
    /// The cell's tool.
    pub tool: ToolKind,
    /// Every tested grasping motion's grasp.
    pub cases: Vec<GraspCase>,
}

/// Fractions of the generated motions of one object position grasping the top, the bottom or
/// nothing, and of their targets grasping the top.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub(crate) struct Fractions {
    /// Generated motions.
    pub motions: usize,
    /// Grasping touch 2 or 3.
    pub top: f64,
    /// Grasping touch 0 or 1.
    pub bottom: f64,
    /// Not grasping.
    pub no_grasp: f64,
    /// Targets grasping the top (the protocol's share, not the network's).
    pub target_top: f64,
    /// Generated motions grasping the top, as a count.
    pub top_count: u64,
    /// Generated motions grasping the bottom, as a count.
    pub bottom_count: u64,
}

fn fractions(cases: &[&GraspCase]) -> Fractions {
    let n = cases.len().max(1) as f64;
    let count = |f: &dyn Fn(&GraspCase) -> bool| cases.iter().filter(|c| f(c)).count();
    let top = count(&|c| c.grasp_touch.is_some_and(|t| t >= 2));
    let bottom = count(&|c| c.grasp_touch.is_some_and(|t| t < 2));
    Fractions {
        motions: cases.len(),
        top: top as f64 / n,
        bottom: bottom as f64 / n,
        no_grasp: count(&|c| c.grasp_touch.is_none()) as f64 / n,
        target_top: count(&|c| c.target_touch >= 2) as f64 / n,
        top_count: top as u64,
        bottom_count: bottom as u64,
    }
}

/// The thesis's majorities: close objects grasped more often at the top, away ones at the bottom.
fn rule_holds(close: &Fractions, away: &Fractions) -> bool {
    close.top > close.bottom && away.bottom > away.top
}

/// Close and away fractions of `cases`.
fn positions(cases: &[&GraspCase]) -> (Fractions, Fractions) {
    let close: Vec<&GraspCase> = cases.iter().copied().filter(|c| c.close).collect();
    let away: Vec<&GraspCase> = cases.iter().copied().filter(|c| !c.close).collect();
    (fractions(&close), fractions(&away))
}

fn position_summary(cases: &[&GraspCase]) -> Value {
    let (fc, fa) = positions(cases);
    json!({"close": fc, "away": fa, "rule_holds": rule_holds(&fc, &fa)})
}

fn tools_in_order(cases: &[GraspCase]) -> Vec<ToolKind> {
    let mut order: Vec<ToolKind> = Vec::new();
    cases.iter().for_each(|c| {
        if !order.contains(&c.tool) {
            order.push(c.tool)
        }
    });
    order
}

fn of_group(cases: &[GraspCase], trained: bool) -> Vec<&GraspCase> {
    cases.iter().filter(|c| is_trained(c.tool) == trained).collect()
}

fn summarise(cases: &[GraspCase]) -> Value {
    let mut tools = serde_json::Map::new();
    let mut holding = [0usize; 2];
    for t in tools_in_order(cases) {
        let mine: Vec<&GraspCase> = cases.iter().filter(|c| c.tool == t).collect();
        let (fc, fa) = positions(&mine);
        holding[usize::from(is_trained(t))] += usize::from(rule_holds(&fc, &fa));
        let mut s = position_summary(&mine);
        s["trained"] = json!(is_trained(t));
        tools.insert(t.name().into(), s);
    }
    json!({
        "rule": "close -> top (touch 2, 3), away -> bottom (touch 0, 1)",
        "target_image": "recorded at st = 30, rendered without the tool",
        "tools": tools,
        "trained": position_summary(&of_group(cases, true)),
        "untrained": position_summary(&of_group(cases, false)),
        "trained_tools_holding": holding[1],
        "untrained_tools_holding": holding[0],
    })
}

/// The evidence of one tool group (trained or untrained): among the generated motions that
/// grasp, the share grasping the top for close objects minus that for away objects (the
/// thesis's direction is positive), Fisher's exact test of the 2 x 2 table position x grasped
/// part, and the smaller of the close and away grasp counts as `n`.
pub(crate) fn grasp_evidence(close: &Fractions, away: &Fractions) -> Evidence {
    let share = |f: &Fractions| {
        let n = f.top_count + f.bottom_count;
        if n == 0 { f64::NAN } else { f.top_count as f64 / n as f64 }
    };
    let table = [[close.top_count, close.bottom_count], [away.top_count, away.bottom_count]];
    let n = (close.top_count + close.bottom_count).min(away.top_count + away.bottom_count) as usize;
    let p = fisher_exact(table).p;
    Evidence::new(
        share(close) - share(away),
        0.0,
        "Fisher (position x grasped part)",
        p,
        QUALITATIVE_ALPHA,
        n,
    )
}

/// The verdict of one group: [`grasp_evidence`] by the one rule, and "reproduced" only when the
/// thesis's majorities hold too (close: top > bottom; away: bottom > top), else at most partly.
pub(crate) fn grasp_verdict(close: &Fractions, away: &Fractions) -> Verdict {
    let v = verdict(&grasp_evidence(close, away));
    if v == Verdict::Reproduced && !rule_holds(close, away) { Verdict::Partly } else { v }
}

/// The Figure 3.6 row: trained and untrained tools each by [`grasp_verdict`], the weaker deciding.
fn claim(cases: &[GraspCase], quick: bool) -> Claim {
    let groups = [true, false].map(|trained| positions(&of_group(cases, trained)));
    let pct = |x: f64| format!("{:.0} %", 100.0 * x);
    let show = |(c, a): &(Fractions, Fractions)| {
        format!(
            "close top {} / bottom {} (targets top {}), away top {} / bottom {} (targets top {})",
            pct(c.top),
            pct(c.bottom),
            pct(c.target_top),
            pct(a.top),
            pct(a.bottom),
            pct(a.target_top)
        )
    };
    let evidence = groups.map(|(c, a)| grasp_evidence(&c, &a));
    let mut row = Claim::scored(
        "object close -> grasp the top, away -> the bottom, untrained tools too".into(),
        "holds for trained and untrained tools (Fig. 3.6)".into(),
        format!(
            "trained: {}; untrained: {} [{}]",
            show(&groups[0]),
            show(&groups[1]),
            if quick { "quick" } else { "full" }
        ),
        &evidence[0],
        "for trained and for untrained tools, close objects are grasped at the top more often than away \
         ones (Fisher) and the majorities hold (close: top > bottom, away: bottom > top; else at most \
         partly), the weaker group deciding",
    );
    row.verdict = weakest(groups.iter().map(|(c, a)| grasp_verdict(c, a)));
    row.test = format!("trained: {}; untrained: {}", evidence[0].summary(), evidence[1].summary());
    row
}

fn write_cases_csv(path: &Path, cases: &[GraspCase]) -> Result<()> {
    let rows: Vec<Vec<String>> = cases
        .iter()
        .map(|c| {
            vec![
                c.tool.name().to_string(),
                c.motion.to_string(),
                (if c.close { "close" } else { "away" }).into(),
                c.target_touch.to_string(),
                c.grasp_touch.map_or_else(String::new, |t| t.to_string()),
            ]
        })
        .collect();
    write_csv_text(path, &["tool", "motion", "object", "target_touch", "grasp_touch"], &rows)
}

/// Per tool: the first close and the first away case as a Figure 3.6 picture and as GIFs.
fn pictures_of(ctx: &Context<'_>, dir: &Path, tool: ToolKind) -> Result<Option<PathBuf>> {
    let (c, trials) = trials(ctx, tool)?;
    let pipeline = Pipeline::new(c.clone(), ctx.cache, ctx.progress);
    let data = pipeline.tool_data(tool, &c.test_indices())?;
    let table = TableModel::new(c.world.clone())?;
    let st = c.generation.st;
    let first = |close: bool| (0..trials.len()).find(|&k| is_close(&c, trials[k].initial_object[1]) == close);
    let ks: Vec<usize> = [first(true), first(false)].into_iter().flatten().collect();
    if ks.is_empty() {
        return Ok(None);
    }
    let rows =
        ks.iter().map(|&k| case_picture(&table, &data, &trials[k], k, st)).collect::<Result<Vec<_>>>()?;
    let png = dir.join(format!("fig3_6_{}.png", crate::toolbody::artefacts::tool_slug(tool)));
    write_atomic(&png, &encode_png(&stacked(&rows))?)?;
    pictures::write_episode_gifs(
        &dir.join("episodes"),
        &table,
        &data,
        &trials,
        &ks,
        (st, TargetImage::WithoutTool),
    )?;
    Ok(Some(png))
}

/// `setup (initial translucent, target clear) | executed last frame`.
fn case_picture(
    table: &TableModel,
    data: &ToolData,
    trial: &TrialRecord,
    k: usize,
    st: usize,
) -> Result<babble_table::render::Picture> {
    let rec = pictures::replay(table, data, trial, k)?;
    let initial = render(table, &rec.scene_state(0));
    let target = render(table, &toolless_state(table, data, k, st - 1));
    let last = render(table, &rec.scene_state(rec.len().saturating_sub(1)));
    let last = babble_table::render::Picture {
        width: last.width,
        height: last.height,
        pixels: last.pixels.iter().map(|&g| (255.0 * g.clamp(0.0, 1.0)).round() as u8).collect(),
    };
    Ok(side_by_side(&[setup_picture(table, &initial, &target), last]))
}

fn reduce(ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
    let typed: Vec<(&Cell, CellResult)> = typed_results(results)?;
    let cases: Vec<GraspCase> = typed.into_iter().flat_map(|(_, r)| r.cases).collect();
    let summary = summarise(&cases);
    write_json(&dir.join("summary.json"), &summary)?;
    write_cases_csv(&dir.join("cases.csv"), &cases)?;
    let mut figures = Vec::new();
    for t in tools_in_order(&cases) {
        figures.extend(pictures_of(ctx, dir, t)?);
    }
    Ok(Reduced {
        claims: vec![claim(&cases, ctx.settings.quick)],
        figures: figures.iter().map(|f| relative(dir, f)).collect(),
        ..Reduced::default()
    })
}

/// Figure 3.6 (its own trials, the target without the tool: about 0.3 s per motion quick, 2 s
/// full).
pub(crate) const FIG3_6: ToolExperiment = ToolExperiment {
    id: "fig3.6",
    title: "the object's position (close / away) decides the grasping position (top / bottom), st = 30",
    seconds: (30.0, 60.0),
    run,
    reduce,
};

#[cfg(test)]
mod tests {
    use super::*;

    /// Close and away fractions with these top / bottom grasp counts (no misses).
    fn counts(close: (u64, u64), away: (u64, u64)) -> (Fractions, Fractions) {
        let f = |(top, bottom): (u64, u64)| {
            let n = (top + bottom).max(1) as f64;
            Fractions {
                motions: (top + bottom) as usize,
                top: top as f64 / n,
                bottom: bottom as f64 / n,
                no_grasp: 0.0,
                target_top: 0.5,
                top_count: top,
                bottom_count: bottom,
            }
        };
        (f(close), f(away))
    }

    #[test]
    fn the_grasping_rule_gives_each_of_its_four_answers() {
        // scipy.stats.fisher_exact([[12, 4], [3, 13]]).pvalue = 0.0038; [[30, 2], [9, 7]]: 0.0036;
        // [[3, 1], [1, 3]]: 0.49 (scipy 1.17, by hand in the venv of tools/stats_reference.py).
        let (c, a) = counts((12, 4), (3, 13));
        assert_eq!(grasp_verdict(&c, &a), Verdict::Reproduced);
        // Associated in the thesis's direction and significant, but away objects are still
        // grasped at the top more often: the thesis's majorities fail, so at most partly.
        let (c, a) = counts((30, 2), (9, 7));
        assert!(grasp_evidence(&c, &a).p < 0.05);
        assert_eq!(grasp_verdict(&c, &a), Verdict::Partly);
        // The majorities hold on 4 + 4 grasps, but p = 0.49: the old rule said "holds", now not.
        let (c, a) = counts((3, 1), (1, 3));
        assert!(rule_holds(&c, &a) && grasp_evidence(&c, &a).p > 0.10);
        assert_eq!(grasp_verdict(&c, &a), Verdict::NotReproduced);
        // The other way round, however significant.
        let (c, a) = counts((2, 14), (13, 3));
        assert_eq!(grasp_verdict(&c, &a), Verdict::NotReproduced);
        // One away grasp: too few to decide.
        let (c, a) = counts((12, 4), (0, 1));
        assert_eq!(grasp_verdict(&c, &a), Verdict::Inconclusive);
    }

    fn case(tool: ToolKind, close: bool, grasp: Option<usize>) -> GraspCase {
        GraspCase { tool, motion: 0, close, target_touch: 0, grasp_touch: grasp }
    }

    #[test]
    fn the_row_holds_only_as_far_as_the_weaker_tool_group() {
        let mut cases = Vec::new();
        for tool in [ToolKind::I, ToolKind::L] {
            cases.extend((0..12).map(|_| case(tool, true, Some(3))));
            cases.extend((0..3).map(|_| case(tool, true, Some(0))));
            cases.extend((0..12).map(|_| case(tool, false, Some(1))));
            cases.extend((0..3).map(|_| case(tool, false, Some(2))));
        }
        assert_eq!(claim(&cases, false).verdict, Verdict::Reproduced);
        // Untrained tools that never grasp: inconclusive overall, not "partly".
        let trained_only: Vec<GraspCase> = cases
            .iter()
            .map(|c| if c.tool == ToolKind::L { GraspCase { grasp_touch: None, ..*c } } else { *c })
            .collect();
        let row = claim(&trained_only, false);
        assert_eq!(row.verdict, Verdict::Inconclusive, "{}", row.test);
        assert!(
            row.test.contains("trained: Fisher") && row.test.contains("untrained: Fisher"),
            "{}",
            row.test
        );
    }

    #[test]
    fn a_misspelt_cell_field_is_an_error_naming_the_cell_file_and_field() {
        let cell = Cell { id: "tool/i".into(), params: json!({"tool": "I"}) };
        let good =
            to_result(&cell, &CellResult { tool: ToolKind::I, cases: vec![case(ToolKind::I, true, None)] })
                .unwrap();
        assert_eq!(typed_results::<CellResult>(&[(cell.clone(), good.clone())]).unwrap()[0].1.cases.len(), 1);
        let mut bad = good;
        bad["case"] = bad["cases"].take();
        bad.as_object_mut().unwrap().remove("cases");
        let err = typed_results::<CellResult>(&[(cell, bad)]).unwrap_err().to_string();
        assert!(err.contains("tool__i.json") && err.contains("cases"), "{err}");
    }
}
