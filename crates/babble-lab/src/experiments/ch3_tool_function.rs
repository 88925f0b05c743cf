//! Figure 3.10 (§3.4.4): success rate of pulling and swinging per tool in the babbling
//! protocol (Figure 3.4), counting the 32 grasping motions per tool and key pose 3.
//!
//! Success is "the object came toward the robot": `y_initial − y_final ≥ 0.04` m (babble-table's
//! `toward_threshold`, §3.3.3 "pull the object toward itself"). The same recordings feed the
//! chapter-3 pipeline (cached per tool).
//!
//! Rows: the tools with a protrusion on the left (T, reverse L, J, C) move the object more often
//! than those without one (I, L, |-), pulls and swings pooled; the protrusion is required to
//! pull ([`pull_needs_protrusion_verdict`]); the left-protrusion tools swing an object that starts
//! close to the robot ([`super::fig3_6::is_close`]) more often ([`close_swing_evidence`]); the
//! longer C tool pulls best.

use std::path::{Path, PathBuf};

use babble_table::ToolKind;
use babble_table::protocol::Finish;
use babble_table::tools::SHAFT_WIDTH;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::error::Result;
use crate::output::{write_csv_text, write_json};
use crate::plot::{Bar, BarPlot, bar_plot};
use crate::reproduce::{
    Cell, Claim, Context, Evidence, Experiment, MIN_PER_GROUP, PARTLY_P, QUALITATIVE_ALPHA, Reduced,
    Settings, Verdict, typed_results, verdict,
};
use crate::stats::{compare_rates, outcomes_from_rate};
use crate::toolbody::Pipeline;

use super::fig3_6::is_close;
use super::fig3_12::config;
use crate::toolbody::is_trained;

/// Figure 3.10.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Fig3_10;

fn rate(ctx: &Context<'_>, tool: ToolKind) -> Result<Value> {
    let c = config(ctx.settings);
    let data = Pipeline::new(c.clone(), ctx.cache, ctx.progress).training_tool(tool)?;
    let last = data.steps - 1;
    let mut out = json!({"tool": tool});
    let toward =
        |k: usize| data.object_at(k, 0)[1] - data.object_at(k, last)[1] >= c.world.protocol.toward_threshold;
    for finish in [Finish::Swing, Finish::Pull] {
        let sel: Vec<bool> = (0..data.len())
            .filter(|&k| data.motions[k].grasp && data.motions[k].finish == finish)
            .map(toward)
            .collect();
        let key = if finish == Finish::Swing { "swing" } else { "pull" };
        out[key] = json!(sel.iter().filter(|&&b| b).count() as f64 / sel.len().max(1) as f64);
        out[format!("{key}_motions")] = json!(sel.len());
    }
    let close_swings: Vec<bool> = (0..data.len())
        .filter(|&k| data.motions[k].grasp && data.motions[k].finish == Finish::Swing)
        .filter(|&k| is_close(&c, data.object_at(k, 0)[1]))
        .map(toward)
        .collect();
    out["close_swing_successes"] = json!(close_swings.iter().filter(|&&b| b).count());
    out["close_swing_motions"] = json!(close_swings.len());
    Ok(out)
}

impl Experiment for Fig3_10 {
    fn id(&self) -> &'static str {
        "fig3.10"
    }
    fn title(&self) -> &'static str {
        "pull and swing success per tool in the grasping babbling motions"
    }
    fn expected_seconds(&self, _: &Settings) -> f64 {
        // Measured: about 4.5 s of tabletop simulation per tool (128 motions).
        35.0
    }
    fn cells(&self, _: &Settings) -> Result<Vec<Cell>> {
        Ok(super::ch3_common::tool_cells())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        let tool = super::ch3_common::cell_tool(cell)?;
        rate(ctx, tool)
    }
    fn reduce(&self, _: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        let typed: Vec<(&Cell, ToolRates)> = typed_results(results)?;
        let mut summary = serde_json::Map::new();
        let (mut bars, mut rows) = (Vec::new(), Vec::new());
        for (_, r) in &typed {
            let (tool, s, p) = (r.tool, r.swing, r.pull);
            summary.insert(tool.name().into(), json!({"swing": s, "pull": p, "trained": is_trained(tool)}));
            bars.push(Bar { label: format!("{} swing", tool.name()), mean: 100.0 * s, spread: 0.0 });
            bars.push(Bar { label: format!("{} pull", tool.name()), mean: 100.0 * p, spread: 0.0 });
            rows.push(vec![tool.name().to_string(), s.to_string(), p.to_string()]);
        }
        write_json(&dir.join("summary.json"), &Value::Object(summary))?;
        write_csv_text(&dir.join("success.csv"), &["tool", "swing", "pull"], &rows)?;
        let plot = BarPlot {
            title: "Fig. 3.10: object pulled toward the robot (grasping motions)".into(),
            y_label: "success rate (%)".into(),
            bars,
        };
        let [_, png] = bar_plot(&dir.join("fig3_10"), &plot)?;
        let rates: Vec<ToolRates> = typed.into_iter().map(|(_, r)| r).collect();
        let claims = vec![
            protrusion_claim(&rates),
            pull_needs_protrusion_claim(&rates),
            close_swing_claim(&rates),
            c_pulls_claim(&rates),
        ];
        let rel: PathBuf =
            png.strip_prefix(dir.parent().unwrap_or(dir)).map_or_else(|_| png.clone(), Path::to_path_buf);
        Ok(Reduced { claims, figures: vec![rel], ..Reduced::default() })
    }
}

/// One cell's result (one tool's rates), read back typed by `reduce`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct ToolRates {
    /// The tool.
    pub tool: ToolKind,
    /// Success rate of the swinging motions.
    pub swing: f64,
    /// Success rate of the pulling motions.
    pub pull: f64,
    /// Number of swinging motions.
    pub swing_motions: usize,
    /// Number of pulling motions.
    pub pull_motions: usize,
    /// Successful swinging motions whose object starts close to the robot
    /// ([`super::fig3_6::is_close`]).
    pub close_swing_successes: usize,
    /// Swinging motions whose object starts close to the robot.
    pub close_swing_motions: usize,
}

impl ToolRates {
    /// The motions of `finish` as outcomes (swing when `pull` is false).
    fn outcomes(&self, pull: bool) -> Vec<bool> {
        if pull {
            outcomes_from_rate(self.pull, self.pull_motions)
        } else {
            outcomes_from_rate(self.swing, self.swing_motions)
        }
    }
}

/// Whether `tool` has a protrusion on the left: a rectangle of babble-table's geometry reaching
/// left of the shaft (T, reverse L, J and C do; I, L and |-, whose bar points right, do not).
fn left_protrusion(tool: ToolKind) -> bool {
    tool.rects().iter().any(|r| r.center[0] - r.half[0] < -0.5 * SHAFT_WIDTH - 1e-9)
}

/// The motions of `tools` matching `keep`, pulls and/or swings, as outcomes.
fn pooled(rates: &[ToolRates], keep: impl Fn(ToolKind) -> bool, finishes: &[bool]) -> Vec<bool> {
    let kept = rates.iter().filter(|r| keep(r.tool));
    kept.flat_map(|r| finishes.iter().flat_map(move |&p| r.outcomes(p))).collect()
}

/// §3.4.4: tools with a protrusion on the left succeed more often than those without one (I,
/// L, |-; pulls and swings pooled; Fisher).
fn protrusion_claim(rates: &[ToolRates]) -> Claim {
    let cmp = compare_rates(
        &pooled(rates, left_protrusion, &[true, false]),
        &pooled(rates, |t| !left_protrusion(t), &[true, false]),
    );
    let e = Evidence::new(cmp.difference, 0.0, "Fisher", cmp.fisher.p, QUALITATIVE_ALPHA, cmp.n);
    let per: Vec<String> = rates
        .iter()
        .map(|r| format!("{} {:.0}/{:.0}", r.tool.name(), 100.0 * r.pull, 100.0 * r.swing))
        .collect();
    Claim::scored(
        "tools with a protrusion on the left move the object more often than those without one (I, L, |-)"
            .into(),
        "success higher for tools with a left protrusion than without, such as I and L (§3.4.4, Fig. 3.10)"
            .into(),
        format!(
            "pull/swing %: {}; left protrusion {:.0} % vs I, L and |- {:.0} % (pulls and swings pooled)",
            per.join(", "),
            100.0 * cmp.rates.0,
            100.0 * cmp.rates.1
        ),
        &e,
        "the left-protrusion tools' success rate is above that of the tools without one (I, L, |-)",
    )
}

/// Pull success rate at or below which a tool "cannot" pull (babble's reading of "required",
/// audit M14: the thesis gives no number).
pub(crate) const REQUIRED_MAX_RATE: f64 = 0.10;

/// §3.4.4's "the protrusion on the left side is required to perform the pulling function
/// successfully" (audit M14-b): the left-protrusion tools' pull success rate minus that of the
/// tools without one (I, L, |-), Fisher's exact test, `n` the smaller group's pulls.
pub(crate) fn pull_needs_protrusion_evidence(rates: &[ToolRates]) -> Evidence {
    let cmp = compare_rates(
        &pooled(rates, left_protrusion, &[true]),
        &pooled(rates, |t| !left_protrusion(t), &[true]),
    );
    Evidence::new(
        cmp.difference,
        0.0,
        "Fisher (pulls, with vs without)",
        cmp.fisher.p,
        QUALITATIVE_ALPHA,
        cmp.n,
    )
}

/// The verdict of [`pull_needs_protrusion_evidence`] by the one rule, and "reproduced" only when
/// every tool without a left protrusion pulls successfully in at most [`REQUIRED_MAX_RATE`] of its
/// pulls (without the protrusion, pulling fails), else at most partly.
pub(crate) fn pull_needs_protrusion_verdict(rates: &[ToolRates]) -> Verdict {
    let v = verdict(&pull_needs_protrusion_evidence(rates));
    let fails_without =
        rates.iter().filter(|r| !left_protrusion(r.tool)).all(|r| r.pull <= REQUIRED_MAX_RATE);
    if v == Verdict::Reproduced && !fails_without { Verdict::Partly } else { v }
}

fn pull_needs_protrusion_claim(rates: &[ToolRates]) -> Claim {
    let e = pull_needs_protrusion_evidence(rates);
    let group = |left: bool| {
        let kept: Vec<String> = rates
            .iter()
            .filter(|r| left_protrusion(r.tool) == left)
            .map(|r| format!("{} {:.0} %", r.tool.name(), 100.0 * r.pull))
            .collect();
        kept.join(", ")
    };
    let pulls = |left: bool| pooled(rates, |t| left_protrusion(t) == left, &[true]);
    let (with, without) = (pulls(true), pulls(false));
    Claim {
        claim: "the protrusion on the left is required to pull the object successfully".into(),
        thesis: "the protrusion on the left side is required to perform the pulling function successfully \
                 (§3.4.4, Fig. 3.10)"
            .into(),
        ours: format!("pull success: {}", with_without(&with, &without, group)),
        verdict: pull_needs_protrusion_verdict(rates),
        rule: format!(
            "reproduced if the left-protrusion tools' pull success rate is above that of the tools without one \
             (I, L, |-; Fisher p < {QUALITATIVE_ALPHA}) and each tool without one succeeds in at most {:.0} % \
             of its pulls (babble's reading of \"required\": the thesis gives no number; else at most partly); \
             partly if in the thesis's direction with p < {PARTLY_P}; not reproduced otherwise; inconclusive \
             with fewer than {MIN_PER_GROUP} pulls in a group",
            100.0 * REQUIRED_MAX_RATE
        ),
        test: e.summary(),
        cells: None,
    }
}

/// `left protrusion 60 % of 64 (T ..., ...); without 10 % of 48 (...)`: the two groups'
/// outcomes, each with `group(left)`'s per-tool text.
fn with_without(with: &[bool], without: &[bool], group: impl Fn(bool) -> String) -> String {
    format!(
        "left protrusion {:.0} % of {} ({}); without {:.0} % of {} ({})",
        percent(with),
        with.len(),
        group(true),
        percent(without),
        without.len(),
        group(false)
    )
}

/// The share of `outcomes` that are successes \[%\] (0 for none).
fn percent(outcomes: &[bool]) -> f64 {
    100.0 * outcomes.iter().filter(|&&x| x).count() as f64 / outcomes.len().max(1) as f64
}

/// The close-object swings (`close_swing_*`) of the tools with (`left`) or without a left
/// protrusion, as outcomes.
fn close_swings(rates: &[ToolRates], left: bool) -> Vec<bool> {
    let kept = rates.iter().filter(|r| left_protrusion(r.tool) == left);
    kept.flat_map(|r| (0..r.close_swing_motions).map(move |k| k < r.close_swing_successes)).collect()
}

/// §3.4.4's "these tools are more helpful for swinging an object close to the robot" (audit
/// M14-c; "these tools" read as the tools with a left protrusion): their success rate on the
/// swings whose object starts close to the robot minus that of the tools without one (I, L,
/// |-), Fisher's exact test, `n` the smaller group's close swings.
pub(crate) fn close_swing_evidence(rates: &[ToolRates]) -> Evidence {
    let cmp = compare_rates(&close_swings(rates, true), &close_swings(rates, false));
    Evidence::new(
        cmp.difference,
        0.0,
        "Fisher (close-object swings, with vs without)",
        cmp.fisher.p,
        QUALITATIVE_ALPHA,
        cmp.n,
    )
}

fn close_swing_claim(rates: &[ToolRates]) -> Claim {
    let group = |left: bool| {
        let kept: Vec<String> = rates
            .iter()
            .filter(|r| left_protrusion(r.tool) == left)
            .map(|r| format!("{} {}/{}", r.tool.name(), r.close_swing_successes, r.close_swing_motions))
            .collect();
        kept.join(", ")
    };
    let (with, without) = (close_swings(rates, true), close_swings(rates, false));
    Claim::scored(
        "the tools with a protrusion on the left are more helpful for swinging an object close to the robot"
            .into(),
        "tools with a protrusion on the left side are more helpful for swinging an object close to the robot \
         (§3.4.4, Fig. 3.10; \"these tools\" read as the left-protrusion tools)"
            .into(),
        format!(
            "success of the swings with the object starting close to the robot: {}",
            with_without(&with, &without, group)
        ),
        &close_swing_evidence(rates),
        "the left-protrusion tools' (T, RL, J, C) success rate on swings of an object starting close to the \
         robot is above that of the tools without one (I, L, |-)",
    )
}

/// §3.4.4: the longer C tool suits pulling: its pulls succeed more often than the other
/// tools' (Fisher).
fn c_pulls_claim(rates: &[ToolRates]) -> Claim {
    let cmp = compare_rates(
        &pooled(rates, |t| t == ToolKind::C, &[true]),
        &pooled(rates, |t| t != ToolKind::C, &[true]),
    );
    let e = Evidence::new(cmp.difference, 0.0, "Fisher", cmp.fisher.p, QUALITATIVE_ALPHA, cmp.n);
    Claim::scored(
        "the longer C-shaped tool suits pulling".into(),
        "C is longer than the others, so suitable for pulling the object close (§3.4.4, Fig. 3.10)".into(),
        format!(
            "pull success: C {:.0} % vs the other tools {:.0} %",
            100.0 * cmp.rates.0,
            100.0 * cmp.rates.1
        ),
        &e,
        "C's pulling success rate is above the other tools' pooled",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every tool with `motions` pulls (and swings), pulling successfully at `with` if it has a
    /// left protrusion and at `without` if not.
    fn tools(with: f64, without: f64, motions: usize) -> Vec<ToolRates> {
        crate::toolbody::TOOLS
            .iter()
            .map(|&tool| ToolRates {
                tool,
                swing: 0.5,
                pull: if left_protrusion(tool) { with } else { without },
                swing_motions: motions,
                pull_motions: motions,
                close_swing_successes: motions / 4,
                close_swing_motions: motions / 2,
            })
            .collect()
    }

    #[test]
    fn the_protrusion_on_the_left_is_required_to_pull() {
        // 64 of 128 pulls with a protrusion, 0 of 96 without: Fisher p = 3.0e-20 (scipy).
        assert_eq!(pull_needs_protrusion_verdict(&tools(0.5, 0.0, 32)), Verdict::Reproduced);
        let row = pull_needs_protrusion_claim(&tools(0.5, 0.0, 32));
        assert!(
            row.ours.contains("left protrusion 50 % of 128") && row.ours.contains("|- 0 %"),
            "{}",
            row.ours
        );
        // 76 of 128 against 24 of 96: significant, but I, L and |- pull in 25 % of their pulls:
        // the protrusion helps, it is not required: partly.
        let e = pull_needs_protrusion_evidence(&tools(0.6, 0.25, 32));
        assert!(e.p < 1e-5, "{e:?}");
        assert_eq!(pull_needs_protrusion_verdict(&tools(0.6, 0.25, 32)), Verdict::Partly);
        // Two pulls per tool: 4 of 8 against 0 of 6, Fisher p = 0.085 (scipy): partly.
        let e = pull_needs_protrusion_evidence(&tools(0.5, 0.0, 2));
        assert!((e.p - 0.08492).abs() < 1e-4, "{e:?}");
        assert_eq!(pull_needs_protrusion_verdict(&tools(0.5, 0.0, 2)), Verdict::Partly);
        // Equal rates: not reproduced.
        assert_eq!(pull_needs_protrusion_verdict(&tools(0.3, 0.3, 32)), Verdict::NotReproduced);
        // No tool without a protrusion: inconclusive.
        let with_only: Vec<ToolRates> =
            tools(0.5, 0.0, 32).into_iter().filter(|r| left_protrusion(r.tool)).collect();
        assert_eq!(pull_needs_protrusion_verdict(&with_only), Verdict::Inconclusive);
    }

    /// Every tool with `motions` swings of a close object, `with` of them successful if it has a
    /// left protrusion and `without` if not.
    fn close(with: usize, without: usize, motions: usize) -> Vec<ToolRates> {
        let close = |r: ToolRates| ToolRates {
            close_swing_successes: if left_protrusion(r.tool) { with } else { without },
            close_swing_motions: motions,
            ..r
        };
        tools(0.5, 0.5, 32).into_iter().map(close).collect()
    }

    #[test]
    fn the_tools_with_a_left_protrusion_are_more_helpful_for_swinging_an_object_close_to_the_robot() {
        let v = |rates: &[ToolRates]| verdict(&close_swing_evidence(rates));
        // 44 of 64 close swings with a protrusion, 6 of 48 without: Fisher p = 1.4e-9 (scipy).
        let rates = close(11, 2, 16);
        assert_eq!(v(&rates), Verdict::Reproduced);
        let row = close_swing_claim(&rates);
        assert_eq!(row.verdict, Verdict::Reproduced, "{}", row.test);
        assert!(
            row.ours.contains("left protrusion 69 % of 64 (T 11/16") && row.ours.contains("|- 2/16"),
            "{}",
            row.ours
        );
        // Two close swings per tool: 4 of 8 against 0 of 6, Fisher p = 0.085 (scipy): partly.
        let e = close_swing_evidence(&close(1, 0, 2));
        assert!((e.p - 0.08492).abs() < 1e-4, "{e:?}");
        assert_eq!(v(&close(1, 0, 2)), Verdict::Partly);
        // Equal rates, or the tools without a protrusion swinging better: not reproduced.
        assert_eq!(v(&close(8, 8, 16)), Verdict::NotReproduced);
        assert_eq!(v(&close(2, 10, 16)), Verdict::NotReproduced);
        // No close object was swung: inconclusive.
        assert_eq!(v(&close(0, 0, 0)), Verdict::Inconclusive);
    }

    #[test]
    fn the_tools_with_a_left_protrusion_are_t_reverse_l_j_and_c() {
        let left: Vec<ToolKind> = ToolKind::ALL.into_iter().filter(|&t| left_protrusion(t)).collect();
        assert_eq!(left, [ToolKind::T, ToolKind::ReverseL, ToolKind::J, ToolKind::C]);
    }
}
