//! Figure 3.17 (§3.5.2): the body modulation trained with parametric-bias nodes instead of
//! extra-context nodes, three seeds each; the closed-loop training error of the grasp signal.
//!
//! Both variants start from the same body model and train only their modulating group (weights
//! and per-sequence initial values, §3.2.2) on the 256 grasping and non-grasping motions of I
//! and T. The grasp error is `Σ_k Σ_{t ≥ 1} (y_g(t) − T_g(t))² / count` of the closed-loop
//! regeneration of every training motion from its own code, recorded during training. The thesis
//! says PB, constant over a sequence, cannot express the switch from not grasping (0.4) to
//! grasping (0.6), so its grasp error stays high.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::output::{write_csv_text, write_json};
use crate::plot::{LinePlot, Series, line_plot};
use crate::reproduce::{
    Cell, Claim, Context, Evidence, Experiment, QUALITATIVE_ALPHA, Reduced, Settings, to_result,
    typed_results,
};
use crate::stats::{mean, std_dev, welch_t_test};
use crate::toolbody::model::Record;
use crate::toolbody::{Modulator, Pipeline};

use crate::toolbody::Ch3Config;

/// The pipeline config: fig3.12's, except that the quick run trains each modulation for 400
/// iterations (six networks instead of one), recording every 50.
pub fn config(settings: &Settings) -> Ch3Config {
    let mut c = super::fig3_12::config(settings);
    if settings.quick {
        c.modulation.iterations = 400;
        c.modulation.record_every = 50;
    }
    c
}

/// Seeds per variant (§3.5.2: three runs).
pub(crate) const SEEDS: usize = 3;

/// Figure 3.17.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Fig3_17;

fn modulator_of(cell: &Cell) -> Result<(Modulator, u64)> {
    let m = serde_json::from_value(cell.params["modulator"].clone())
        .map_err(|e| Error::data(&cell.id, format!("modulator: {e}")))?;
    Ok((m, cell.seed()?))
}

impl Experiment for Fig3_17 {
    fn id(&self) -> &'static str {
        "fig3.17"
    }
    fn title(&self) -> &'static str {
        "body modulation with PB nodes instead of Ce: grasp-signal training error"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        // Measured quick: about 27 s per cell, two at a time on 2 shared cores (400 iterations of 256
        // sequences); full: five new modulations of 20,000 iterations, 145-185 s each, 473 s
        // two at a time on an idle machine (Ce seed 0 is the pipeline's).
        if settings.quick { 160.0 } else { 480.0 }
    }
    fn shared_seconds(&self, settings: &Settings) -> Vec<(&'static str, f64)> {
        super::ch3_common::pipeline_seconds(settings)
    }
    fn cells(&self, settings: &Settings) -> Result<Vec<Cell>> {
        let seeds = settings.seeds_or(SEEDS) as u64;
        Ok([Modulator::Ce, Modulator::Pb]
            .iter()
            .flat_map(|m| {
                (0..seeds).map(move |s| Cell {
                    id: format!("{}/seed{s}", m.group()),
                    params: json!({"modulator": m, "seed": s}),
                })
            })
            .collect())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        let (modulator, seed) = modulator_of(cell)?;
        let pipeline = Pipeline::new(config(ctx.settings), ctx.cache, ctx.progress);
        let ae = pipeline.autoencoder()?;
        let teaching = pipeline.teaching(&ae)?;
        let net = pipeline.modulated(&teaching, modulator, seed)?;
        let last = net.records.last().copied();
        let result = CellResult {
            modulator,
            seed,
            final_grasp_mse: last.map(|r| r.grasp_mse),
            final_mse: last.map(|r| r.mse),
            records: net.records.clone(),
        };
        to_result(cell, &result)
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        let typed: Vec<CellResult> =
            typed_results::<CellResult>(results)?.into_iter().map(|(_, r)| r).collect();
        let finals = |m: Modulator, key: &str| -> Vec<f64> {
            let of = |r: &CellResult| if key == "final_mse" { r.final_mse } else { r.final_grasp_mse };
            typed.iter().filter(|r| r.modulator == m).filter_map(of).collect()
        };
        let mut summary = json!({"seeds": results.len() / 2, "config": config(ctx.settings)});
        for m in [Modulator::Ce, Modulator::Pb] {
            let g = finals(m, "final_grasp_mse");
            summary[m.group()] = json!({
                "final_grasp_mse": mean(&g),
                "final_grasp_mse_std": std_dev(&g),
                "final_grasp_mse_per_seed": g,
                "final_mse": mean(&finals(m, "final_mse")),
            });
        }
        write_json(&dir.join("summary.json"), &summary)?;
        let curves = curves(&typed);
        write_curves_csv(&dir.join("grasp_error.csv"), &curves)?;
        let png = plot(dir, &curves)?;
        let (ce, pb) = (finals(Modulator::Ce, "final_grasp_mse"), finals(Modulator::Pb, "final_grasp_mse"));
        Ok(Reduced {
            claims: vec![claim(&ce, &pb, ctx.settings.quick)],
            figures: vec![relative(dir, &png)],
            ..Reduced::default()
        })
    }
}

/// The mean grasp error of one modulator against iteration.
type Curve = (Modulator, Vec<(f64, f64)>);

/// A cell's result (`cells/<modulator>__seed<k>.json`), read back typed by `reduce`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct CellResult {
    /// Ce or PB.
    pub modulator: Modulator,
    /// The modulation's seed.
    pub seed: u64,
    /// The last record's grasp-signal MSE (`null` without records).
    pub final_grasp_mse: Option<f64>,
    /// The last record's MSE (`null` without records).
    pub final_mse: Option<f64>,
    /// The training records.
    pub records: Vec<Record>,
}

/// Per modulator: the grasp error against iteration, averaged over seeds.
fn curves(results: &[CellResult]) -> Vec<Curve> {
    let mut out = Vec::new();
    for m in [Modulator::Ce, Modulator::Pb] {
        let runs: Vec<&Vec<Record>> =
            results.iter().filter(|r| r.modulator == m).map(|r| &r.records).collect();
        let n = runs.iter().map(|r| r.len()).min().unwrap_or(0);
        let points = (0..n)
            .map(|i| {
                let g: Vec<f64> = runs.iter().map(|r| r[i].grasp_mse).collect();
                (runs[0][i].iteration as f64, mean(&g))
            })
            .collect();
        out.push((m, points));
    }
    out
}

/// PB's final grasp MSE stays high, Ce's falls: Welch's t-test on log10 of the final MSEs (the
/// thesis's 3 runs each are too few for a permutation test to reach p < 0.10), the stated size
/// a factor of 2 between the means of the logs.
fn claim(ce: &[f64], pb: &[f64], quick: bool) -> Claim {
    let (mc, mp) = (mean(ce), mean(pb));
    let log = |v: &[f64]| v.iter().map(|x| x.log10()).collect::<Vec<f64>>();
    let (lc, lp) = (log(ce), log(pb));
    let p = welch_t_test(&lp, &lc).map_or(f64::NAN, |t| t.p);
    let e = Evidence::new(
        mean(&lp) - mean(&lc),
        2f64.log10(),
        "Welch t on log10 MSE",
        p,
        QUALITATIVE_ALPHA,
        ce.len().min(pb.len()),
    );
    Claim::scored(
        "PB nodes cannot learn the switch to grasping: their grasp error stays high".into(),
        "grasp-signal training error of PB stays high, Ce's falls (Fig. 3.17, 3 runs)".into(),
        format!(
            "final grasp MSE: Ce {mc:.2e}, PB {mp:.2e} ({} seeds each) [{}]",
            ce.len(),
            if quick { "quick" } else { "full" }
        ),
        &e,
        "PB's final grasp MSE is >= 2x Ce's (geometric means)",
    )
}

fn write_curves_csv(path: &Path, curves: &[Curve]) -> Result<()> {
    let rows: Vec<Vec<String>> = curves
        .iter()
        .flat_map(|(m, pts)| {
            pts.iter().map(move |(i, g)| vec![m.group().to_string(), i.to_string(), g.to_string()])
        })
        .collect();
    write_csv_text(path, &["modulator", "iteration", "grasp_mse_mean"], &rows)
}

fn plot(dir: &Path, curves: &[Curve]) -> Result<PathBuf> {
    let series = curves
        .iter()
        .map(|(m, pts)| Series { label: m.group().to_uppercase(), points: pts.clone() })
        .collect();
    let p = LinePlot {
        title: "Fig. 3.17: grasp-signal training error, Ce vs PB (mean of seeds)".into(),
        x_label: "training iteration".into(),
        y_label: "grasp-signal MSE (closed loop)".into(),
        series,
    };
    let [_, png] = line_plot(&dir.join("fig3_17"), &p)?;
    Ok(png)
}

fn relative(dir: &Path, path: &Path) -> PathBuf {
    let out = dir.parent().unwrap_or(dir);
    path.strip_prefix(out).map_or_else(|_| path.to_path_buf(), Path::to_path_buf)
}
