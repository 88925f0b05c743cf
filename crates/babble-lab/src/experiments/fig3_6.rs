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

use std::path::{Path, PathBuf};

use babble_table::render::encode_png;
use babble_table::{Motion, TableModel, ToolKind};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::output::{write_atomic, write_csv_text, write_json};
use crate::reproduce::{Cell, Claim, Context, Experiment, Reduced, Settings, Verdict};
use crate::toolbody::pictures::{self, render, setup_picture, side_by_side, stacked};
use crate::toolbody::trials::toolless_state;
use crate::toolbody::{Ch3Config, Pipeline, TargetImage, ToolData, TrialRecord};

use super::ch3_common::{cell_tool, relative, tool_cells};
use super::fig3_12::{config, is_trained};

/// One generated motion's grasp.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspCase {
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
pub fn is_close(c: &Ch3Config, y: f64) -> bool {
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
    Ok(json!({"tool": tool, "cases": cases}))
}

/// Fractions grasping top, bottom, nothing, and of targets grasping the top.
fn fractions(cases: &[&GraspCase]) -> Value {
    let n = cases.len().max(1) as f64;
    let count = |f: &dyn Fn(&GraspCase) -> bool| cases.iter().filter(|c| f(c)).count() as f64 / n;
    json!({
        "motions": cases.len(),
        "top": count(&|c| c.grasp_touch.is_some_and(|t| t >= 2)),
        "bottom": count(&|c| c.grasp_touch.is_some_and(|t| t < 2)),
        "no_grasp": count(&|c| c.grasp_touch.is_none()),
        "target_top": count(&|c| c.target_touch >= 2),
    })
}

fn rule_holds(close: &Value, away: &Value) -> bool {
    let f = |v: &Value, k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    f(close, "top") > f(close, "bottom") && f(away, "bottom") > f(away, "top")
}

fn position_summary(cases: &[&GraspCase]) -> Value {
    let close: Vec<&GraspCase> = cases.iter().copied().filter(|c| c.close).collect();
    let away: Vec<&GraspCase> = cases.iter().copied().filter(|c| !c.close).collect();
    let (fc, fa) = (fractions(&close), fractions(&away));
    json!({"close": fc, "away": fa, "rule_holds": rule_holds(&fc, &fa)})
}

fn summarise(cases: &[GraspCase]) -> Value {
    let mut tools = serde_json::Map::new();
    let mut order: Vec<ToolKind> = Vec::new();
    cases.iter().for_each(|c| {
        if !order.contains(&c.tool) {
            order.push(c.tool)
        }
    });
    for t in &order {
        let mine: Vec<&GraspCase> = cases.iter().filter(|c| c.tool == *t).collect();
        let mut s = position_summary(&mine);
        s["trained"] = json!(is_trained(*t));
        tools.insert(t.name().into(), s);
    }
    let pooled = |trained: bool| {
        position_summary(&cases.iter().filter(|c| is_trained(c.tool) == trained).collect::<Vec<_>>())
    };
    let holding = |trained: bool| {
        tools.values().filter(|v| v["trained"] == json!(trained) && v["rule_holds"] == json!(true)).count()
    };
    json!({
        "rule": "close -> top (touch 2, 3), away -> bottom (touch 0, 1)",
        "target_image": "recorded at st = 30, rendered without the tool",
        "tools": tools,
        "trained": pooled(true),
        "untrained": pooled(false),
        "trained_tools_holding": holding(true),
        "untrained_tools_holding": holding(false),
    })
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
    let mut cases: Vec<GraspCase> = Vec::new();
    for (c, r) in results {
        let v: Vec<GraspCase> =
            serde_json::from_value(r["cases"].clone()).map_err(|e| Error::data(&c.id, e.to_string()))?;
        cases.extend(v);
    }
    let summary = summarise(&cases);
    write_json(&dir.join("summary.json"), &summary)?;
    write_cases_csv(&dir.join("cases.csv"), &cases)?;
    let mut figures = Vec::new();
    let mut tools: Vec<ToolKind> = Vec::new();
    cases.iter().for_each(|c| {
        if !tools.contains(&c.tool) {
            tools.push(c.tool)
        }
    });
    for t in tools {
        figures.extend(pictures_of(ctx, dir, t)?);
    }
    let holds = |k: &str| summary[k]["rule_holds"] == json!(true);
    let claim = Claim {
        claim: "object close -> grasp the top, away -> the bottom, untrained tools too".into(),
        thesis: "holds for trained and untrained tools (Fig. 3.6)".into(),
        ours: format!(
            "pooled: trained {}, untrained {}; tools holding: trained {} of 2, untrained {} of 5 [{}]",
            if holds("trained") { "holds" } else { "fails" },
            if holds("untrained") { "holds" } else { "fails" },
            summary["trained_tools_holding"],
            summary["untrained_tools_holding"],
            if ctx.settings.quick { "quick" } else { "full" }
        ),
        verdict: if holds("trained") && holds("untrained") {
            Verdict::Reproduced
        } else if holds("trained") || holds("untrained") {
            Verdict::Partly
        } else {
            Verdict::NotReproduced
        },
        rule: "reproduced if the rule holds pooled over trained and over untrained tools; partly if for one"
            .into(),
        test: "none (the grasping rule checked on every tested motion)".into(),
    };
    Ok(Reduced {
        claims: vec![claim],
        figures: figures.iter().map(|f| relative(dir, f)).collect(),
        ..Reduced::default()
    })
}

/// Figure 3.6.
#[derive(Debug, Clone, Copy, Default)]
pub struct Fig3_6;

impl Experiment for Fig3_6 {
    fn id(&self) -> &'static str {
        "fig3.6"
    }
    fn title(&self) -> &'static str {
        "the object's position (close / away) decides the grasping position (top / bottom), st = 30"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        // Its own trials (target without the tool): about 0.3 s per motion quick, 2 s full.
        if settings.quick { 30.0 } else { 60.0 }
    }
    fn shared_seconds(&self, settings: &Settings) -> Vec<(&'static str, f64)> {
        super::ch3_common::pipeline_seconds(settings)
    }
    fn cells(&self, _: &Settings) -> Result<Vec<Cell>> {
        Ok(tool_cells())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        run(ctx, cell)
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        reduce(ctx, results, dir)
    }
}
