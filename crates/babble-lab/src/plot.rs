//! Figures as SVG and PNG: line plots (learning curves, trajectories) and bar charts with
//! spread (iterations per condition), drawn with `plotters` and the shipped DejaVu Sans font
//! (`assets/fonts`, no system fonts needed).
//!
//! Each function takes a path *stem* and writes `stem.svg` and `stem.png`, atomically.

use std::path::{Path, PathBuf};
use std::sync::Once;

use babble_table::picture::encode_rgb_png;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::output::write_atomic;

const FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
const SIZE: (u32, u32) = (800, 500);

/// Registers the shipped font with plotters once per process (every babble plot calls it).
pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is compiled in; failing to parse it would be a packaging bug.
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .map_err(|_| ())
            .expect("shipped DejaVuSans.ttf parses");
    });
}

/// One named curve.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// `(x, y)` points in order.
    pub points: Vec<(f64, f64)>,
}

/// A line plot.
#[derive(Debug, Clone, Default)]
pub struct LinePlot {
    /// Title above the plot.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
}

/// One bar: mean and spread (drawn as an error bar of +- spread).
#[derive(Debug, Clone)]
pub struct Bar {
    /// Label under the bar.
    pub label: String,
    /// Height.
    pub mean: f64,
    /// Half-length of the error bar (e.g. one standard deviation).
    pub spread: f64,
}

/// A bar's label with its success rate, as the thesis's bar charts print it: `ap150 (67 %)`.
pub(crate) fn success_label(name: &str, rate: f64) -> String {
    format!("{name} ({:.0} %)", 100.0 * rate)
}

/// A bar chart with error bars.
#[derive(Debug, Clone, Default)]
pub(crate) struct BarPlot {
    /// Title above the plot.
    pub title: String,
    /// y-axis label.
    pub y_label: String,
    /// The bars, left to right.
    pub bars: Vec<Bar>,
}

fn stem_with(stem: &Path, ext: &str) -> PathBuf {
    let mut name = stem.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(format!(".{ext}"));
    stem.with_file_name(name)
}

fn plot_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Plot { path: path.to_path_buf(), reason: e.to_string() }
}

/// Something that can be drawn on any plotters backend.
trait Figure {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> std::result::Result<(), String>;
}

/// Draws `fig` into `stem.svg` and `stem.png`; returns the two paths.
fn save(stem: &Path, fig: &impl Figure) -> Result<[PathBuf; 2]> {
    register_font();
    let (svg_path, png_path) = (stem_with(stem, "svg"), stem_with(stem, "png"));
    let mut svg = String::new();
    {
        let area = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        fig.draw(&area).map_err(|e| plot_err(&svg_path, e))?;
        area.present().map_err(|e| plot_err(&svg_path, e))?;
    }
    write_atomic(&svg_path, svg.as_bytes())?;
    let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let area = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        fig.draw(&area).map_err(|e| plot_err(&png_path, e))?;
        area.present().map_err(|e| plot_err(&png_path, e))?;
    }
    write_atomic(
        &png_path,
        &encode_rgb_png(&rgb, SIZE.0 as usize, SIZE.1 as usize).map_err(|e| plot_err(&png_path, e))?,
    )?;
    Ok([svg_path, png_path])
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 * lo.abs().max(1.0) };
    (lo - pad, hi + pad)
}

/// Line and label colours (matplotlib's tab10), shared by every figure: ten, so that Figure
/// 3.12's seven tools and its baseline get eight different colours.
pub(crate) const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

impl Figure for LinePlot {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> std::result::Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        area.fill(&WHITE).map_err(e)?;
        let xs = bounds(self.series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
        let ys = bounds(self.series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(xs.0..xs.1, ys.0..ys.1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(e)?;
        for (i, s) in self.series.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), color.stroke_width(2)))
                .map_err(e)?
                .label(&s.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        }
        if self.series.iter().any(|s| !s.label.is_empty()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()
                .map_err(e)?;
        }
        Ok(())
    }
}

impl Figure for BarPlot {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> std::result::Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        area.fill(&WHITE).map_err(e)?;
        let top = self.bars.iter().map(|b| b.mean + b.spread).fold(0.0_f64, f64::max);
        let top = if top > 0.0 && top.is_finite() { top * 1.1 } else { 1.0 };
        let n = self.bars.len().max(1);
        let labels: Vec<String> = self.bars.iter().map(|b| b.label.clone()).collect();
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(85)
            .build_cartesian_2d(-0.5..n as f64 - 0.5, 0.0..top)
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n)
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    labels.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            // Whole numbers for counts such as iterations (no "160000.0"), two decimals for rates.
            .y_label_formatter(&|y| if top > 10.0 { format!("{y:.0}") } else { format!("{y:.2}") })
            .y_desc(&self.y_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(e)?;
        for (i, b) in self.bars.iter().enumerate() {
            let (x0, x1) = (i as f64 - 0.3, i as f64 + 0.3);
            let color = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(std::iter::once(Rectangle::new([(x0, 0.0), (x1, b.mean)], color.filled())))
                .map_err(e)?;
            let xc = i as f64;
            let (lo, hi) = ((b.mean - b.spread).max(0.0), b.mean + b.spread);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(xc, lo), (xc, hi)],
                    BLACK.stroke_width(2),
                )))
                .map_err(e)?;
        }
        Ok(())
    }
}

/// Writes a line plot as `stem.svg` and `stem.png`.
pub fn line_plot(stem: &Path, plot: &LinePlot) -> Result<[PathBuf; 2]> {
    save(stem, plot)
}

/// Writes a bar chart with error bars as `stem.svg` and `stem.png`.
pub(crate) fn bar_plot(stem: &Path, plot: &BarPlot) -> Result<[PathBuf; 2]> {
    save(stem, plot)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_bar_plots_write_svg_and_png() {
        let dir = tempfile::tempdir().unwrap();
        let plot = LinePlot {
            title: "loss".into(),
            x_label: "iteration".into(),
            y_label: "E".into(),
            series: vec![Series {
                label: "train".into(),
                points: (0..50).map(|i| (i as f64, (-0.1 * i as f64).exp())).collect(),
            }],
        };
        let [svg, png] = line_plot(&dir.path().join("loss"), &plot).unwrap();
        assert!(std::fs::read_to_string(svg).unwrap().contains("<svg"));
        assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
        let bars = BarPlot {
            title: "iterations".into(),
            y_label: "iterations".into(),
            bars: ["none", "active150", "ap1", "ap2", "ap150"]
                .iter()
                .enumerate()
                .map(|(i, l)| Bar { label: (*l).into(), mean: 1.0 + i as f64, spread: 0.5 })
                .collect(),
        };
        let [_, png] = bar_plot(&dir.path().join("bars"), &bars).unwrap();
        // Every bar is labelled (plotters' default tick placement skipped every second one).
        let svg = std::fs::read_to_string(dir.path().join("bars.svg")).unwrap();
        for label in ["none", "active150", "ap1", "ap2", "ap150"] {
            assert!(svg.lines().any(|l| l.trim() == label), "missing label {label}");
        }
        assert!(png.exists());
    }
}
