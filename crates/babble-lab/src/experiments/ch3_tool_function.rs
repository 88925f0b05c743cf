//! Figure 3.10 (§3.4.4): success rate of pulling and swinging per tool in the babbling
//! protocol (Figure 3.4), counting the 32 grasping motions per tool and key pose 3.
//!
//! Success is "the object came toward the robot": `y_initial − y_final ≥ 0.04` m (babble-table's
//! `toward_threshold`, §3.3.3 "pull the object toward itself"). The same recordings feed the
//! chapter-3 pipeline (cached per tool).

use std::path::{Path, PathBuf};

use babble_table::ToolKind;
use babble_table::protocol::Finish;
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::output::{write_csv_text, write_json};
use crate::plot::{Bar, BarPlot, bar_plot};
use crate::reproduce::{Cell, Claim, Context, Experiment, Reduced, Settings, Verdict};
use crate::toolbody::Pipeline;

use super::fig3_12::{config, is_trained};

/// Figure 3.10.
#[derive(Debug, Clone, Copy, Default)]
pub struct Fig3_10;

fn rate(ctx: &Context<'_>, tool: ToolKind) -> Result<Value> {
    let c = config(ctx.settings);
    let data = Pipeline::new(c.clone(), ctx.cache, ctx.progress).training_tool(tool)?;
    let last = data.steps - 1;
    let mut out = json!({"tool": tool});
    for finish in [Finish::Swing, Finish::Pull] {
        let sel: Vec<bool> = (0..data.len())
            .filter(|&k| data.motions[k].grasp && data.motions[k].finish == finish)
            .map(|k| {
                data.object_at(k, 0)[1] - data.object_at(k, last)[1] >= c.world.protocol.toward_threshold
            })
            .collect();
        let key = if finish == Finish::Swing { "swing" } else { "pull" };
        out[key] = json!(sel.iter().filter(|&&b| b).count() as f64 / sel.len().max(1) as f64);
        out[format!("{key}_motions")] = json!(sel.len());
    }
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
        let mut summary = serde_json::Map::new();
        let (mut bars, mut rows) = (Vec::new(), Vec::new());
        let (mut pulls, mut swings) = (Vec::new(), Vec::new());
        for (_, r) in results {
            let tool: ToolKind = serde_json::from_value(r["tool"].clone())
                .map_err(|e| Error::data("fig3.10", e.to_string()))?;
            let (s, p) = (r["swing"].as_f64().unwrap_or(f64::NAN), r["pull"].as_f64().unwrap_or(f64::NAN));
            pulls.push(p);
            swings.push(s);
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
        let range =
            |v: &[f64]| v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        let ((pl, ph), (sl, sh)) = (range(&pulls), range(&swings));
        let claim = Claim {
            claim: "the tool decides how well a motion pulls the object (tool function)".into(),
            thesis: "qualitative (Fig. 3.10: success rates differ by tool and motion)".into(),
            ours: format!(
                "pull {:.0}-{:.0} %, swing {:.0}-{:.0} % across {} tools",
                100.0 * pl,
                100.0 * ph,
                100.0 * sl,
                100.0 * sh,
                results.len()
            ),
            verdict: if ph - pl >= 0.15 || sh - sl >= 0.15 {
                Verdict::Reproduced
            } else {
                Verdict::NotReproduced
            },
            rule: "reproduced if pull or swing success spans >= 15 points across the tools".into(),
        };
        let rel: PathBuf =
            png.strip_prefix(dir.parent().unwrap_or(dir)).map_or_else(|_| png.clone(), Path::to_path_buf);
        Ok(Reduced { claims: vec![claim], figures: vec![rel] })
    }
}
