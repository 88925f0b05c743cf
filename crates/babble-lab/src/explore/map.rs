//! The variance map: heat maps of a per-sequence, per-step quantity (the S-MTRNN's predicted
//! joint-angle variance, `explore::variance`), one panel per network, side by side, on one
//! log10 colour scale, written as `stem.svg` and `stem.png`.

use std::path::{Path, PathBuf};

use babble_table::picture::encode_rgb_png;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::output::write_atomic;

const SIZE: (u32, u32) = (1000, 520);

type Panel<'a> = (&'a str, &'a Vec<Vec<f64>>);

/// Draws `panels` (rows = sequences, columns = steps) as heat maps of `log10(value)`.
pub(crate) fn heat_map(stem: &Path, title: &str, panels: &[Panel<'_>]) -> Result<PathBuf> {
    let (lo, hi) = log_range(panels);
    let svg_path = stem.with_extension("svg");
    let png_path = stem.with_extension("png");
    let mut svg = String::new();
    {
        let area = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        draw(&area, title, panels, lo, hi).map_err(|e| plot_err(&svg_path, e))?;
        area.present().map_err(|e| plot_err(&svg_path, e))?;
    }
    write_atomic(&svg_path, svg.as_bytes())?;
    let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let area = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        draw(&area, title, panels, lo, hi).map_err(|e| plot_err(&png_path, e))?;
        area.present().map_err(|e| plot_err(&png_path, e))?;
    }
    let png = encode_rgb_png(&rgb, SIZE.0 as usize, SIZE.1 as usize).map_err(|e| plot_err(&png_path, e))?;
    write_atomic(&png_path, &png)?;
    Ok(png_path)
}

fn plot_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Plot { path: path.to_path_buf(), reason: e.to_string() }
}

/// Range of log10 over every finite positive value (a unit range if there is none).
fn log_range(panels: &[Panel<'_>]) -> (f64, f64) {
    let logs =
        panels.iter().flat_map(|(_, rows)| rows.iter().flatten()).filter(|v| **v > 0.0).map(|v| v.log10());
    let (lo, hi) = logs.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
    if lo.is_finite() && hi > lo { (lo, hi) } else { (0.0, 1.0) }
}

/// Dark blue (low) to yellow (high).
fn colour(fraction: f64) -> RGBColor {
    let f = fraction.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64| (a + f * (b - a)).round() as u8;
    RGBColor(lerp(30.0, 250.0), lerp(30.0, 220.0), lerp(120.0, 40.0))
}

fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel<'_>],
    lo: f64,
    hi: f64,
) -> std::result::Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    area.fill(&WHITE).map_err(e)?;
    let area = area.titled(title, ("sans-serif", 18)).map_err(e)?;
    let parts = area.split_evenly((1, panels.len().max(1)));
    for (part, (name, rows)) in parts.iter().zip(panels) {
        let steps = rows.iter().map(Vec::len).max().unwrap_or(1).max(1);
        let mut chart = ChartBuilder::on(part)
            .caption(format!("{name} (log10 range {lo:.2} .. {hi:.2})"), ("sans-serif", 14))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(0.0..steps as f64, 0.0..rows.len().max(1) as f64)
            .map_err(e)?;
        chart.configure_mesh().disable_mesh().x_desc("step").y_desc("motion").draw().map_err(e)?;
        let cells = rows.iter().enumerate().flat_map(|(i, row)| {
            row.iter().enumerate().map(move |(t, v)| {
                let f = if *v > 0.0 { (v.log10() - lo) / (hi - lo) } else { 0.0 };
                Rectangle::new([(t as f64, i as f64), (t as f64 + 1.0, i as f64 + 1.0)], colour(f).filled())
            })
        });
        chart.draw_series(cells).map_err(e)?;
    }
    Ok(())
}
