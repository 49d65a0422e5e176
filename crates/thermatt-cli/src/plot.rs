//! Figures for the studies: line charts in panels and heat maps, each written as SVG and PNG with `plotters`.
//!
//! PNG text is rasterised by `plotters`' `ab_glyph` backend from DejaVu Sans embedded in the binary (the `dejavu`
//! crate), registered under the family name `sans-serif`, so no system font is needed. SVG text is plain SVG text.
//! Nothing here does physics: callers pass finished numbers.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// The font family every figure uses.
const FONT: &str = "sans-serif";

/// Colours of successive series (a colour-blind-safe set, after Okabe and Ito).
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
    RGBColor(0, 0, 0),
];

fn register_fonts() -> Result<(), String> {
    static ONCE: Once = Once::new();
    let mut result = Ok(());
    ONCE.call_once(|| {
        let regular = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let bold = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
        if regular.is_err() || bold.is_err() {
            result = Err("the embedded DejaVu Sans font did not load".to_string());
        }
    });
    result
}

/// One line (or set of markers) in a panel.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// (x, y) points in data units; non-finite points (and, on a log axis, y ≤ 0) are skipped.
    pub points: Vec<(f64, f64)>,
    /// Index into the palette.
    pub color: usize,
    /// Draw a marker at each point.
    pub markers: bool,
    /// Draw the connecting line.
    pub line: bool,
}

impl Series {
    /// A line with markers.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>, color: usize) -> Self {
        Series {
            name: name.into(),
            points,
            color,
            markers: true,
            line: true,
        }
    }

    /// A line without markers.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>, color: usize) -> Self {
        Series {
            markers: false,
            ..Series::new(name, points, color)
        }
    }
}

/// One chart: axes, labels and series.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Panel caption.
    pub title: String,
    /// x-axis label with units.
    pub x_label: String,
    /// y-axis label with units.
    pub y_label: String,
    /// The series.
    pub series: Vec<Series>,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Logarithmic x axis (with a linear y axis only).
    pub log_x: bool,
}

/// A figure: a caption over a grid of panels.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Figure caption.
    pub title: String,
    /// Panels, filled row by row.
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
    /// Size in pixels.
    pub size: (u32, u32),
}

/// A heat map of a scalar over a rectangular grid, with markers.
#[derive(Debug, Clone)]
pub struct Heatmap {
    /// Caption.
    pub title: String,
    /// x-axis label with units.
    pub x_label: String,
    /// y-axis label with units.
    pub y_label: String,
    /// x range of the grid (cell centres at the ends).
    pub x_range: (f64, f64),
    /// y range of the grid.
    pub y_range: (f64, f64),
    /// Grid points along x.
    pub nx: usize,
    /// Grid points along y.
    pub ny: usize,
    /// Values, row-major: `values[iy * nx + ix]`.
    pub values: Vec<f64>,
    /// What the colour means, with units.
    pub value_label: String,
    /// Points to mark: (x, y, is_truth). The truth is a cross, other points are circles.
    pub markers: Vec<(f64, f64, bool)>,
}

fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.filter(|v| v.is_finite()).fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    } else {
        let pad = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        (lo - pad, hi + pad)
    }
}

fn err<E: std::fmt::Display>(e: E) -> String {
    format!("plot: {e}")
}

/// Draws the series of a panel and its legend into a built chart (linear or log axes).
macro_rules! series_and_legend {
    ($chart:expr, $panel:expr, $usable:expr) => {{
        for s in &$panel.series {
            let color = PALETTE[s.color % PALETTE.len()];
            let data: Vec<(f64, f64)> = s.points.iter().copied().filter(|p| $usable(p)).collect();
            if s.line {
                $chart
                    .draw_series(LineSeries::new(data.clone(), color.stroke_width(2)))
                    .map_err(err)?
                    .label(&s.name)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
            }
            if s.markers {
                let a = $chart
                    .draw_series(data.iter().map(|&p| Circle::new(p, 3, color.filled())))
                    .map_err(err)?;
                if !s.line {
                    a.label(&s.name)
                        .legend(move |(x, y)| Circle::new((x + 9, y), 3, color.filled()));
                }
            }
        }
        $chart
            .configure_series_labels()
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(err)?;
    }};
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> Result<(), String> {
    let usable = |p: &(f64, f64)| {
        p.0.is_finite() && p.1.is_finite() && (!panel.log_y || p.1 > 0.0) && (!panel.log_x || p.0 > 0.0)
    };
    let pts = || panel.series.iter().flat_map(|s| s.points.iter().filter(|p| usable(p)));
    let (x0, x1) = finite_range(pts().map(|p| p.0)).map_or((0.0, 1.0), |(a, b)| padded(a, b));
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(&panel.title, (FONT, 18))
        .margin(8)
        .x_label_area_size(42)
        .y_label_area_size(70);
    if panel.log_y {
        let (lo, hi) = finite_range(pts().map(|p| p.1)).unwrap_or((1e-3, 1.0));
        let (y0, y1) = (lo / 2.0, hi * 2.0);
        let mut chart = builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale()).map_err(err)?;
        chart
            .configure_mesh()
            .max_light_lines(1)
            .x_desc(&panel.x_label)
            .y_desc(&panel.y_label)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()
            .map_err(err)?;
        series_and_legend!(chart, panel, usable);
    } else if panel.log_x {
        let (lo, hi) = finite_range(pts().map(|p| p.0)).unwrap_or((1e-3, 1.0));
        let (y0, y1) = finite_range(pts().map(|p| p.1)).map_or((0.0, 1.0), |(a, b)| padded(a.min(0.0), b));
        let mut chart = builder
            .build_cartesian_2d((lo / 1.5..hi * 1.5).log_scale(), y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .max_light_lines(1)
            .x_desc(&panel.x_label)
            .y_desc(&panel.y_label)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
            .x_label_formatter(&|v| format!("{v}"))
            .draw()
            .map_err(err)?;
        series_and_legend!(chart, panel, usable);
    } else {
        let (y0, y1) = finite_range(pts().map(|p| p.1)).map_or((0.0, 1.0), |(a, b)| padded(a.min(0.0), b));
        let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?;
        chart
            .configure_mesh()
            .max_light_lines(1)
            .x_desc(&panel.x_label)
            .y_desc(&panel.y_label)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
            .draw()
            .map_err(err)?;
        series_and_legend!(chart, panel, usable);
    }
    Ok(())
}

fn draw_figure<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(&fig.title, (FONT, 22)).map_err(err)?;
    let cols = fig.columns.max(1);
    let rows = fig.panels.len().div_ceil(cols).max(1);
    let areas = root.split_evenly((rows, cols));
    for (area, panel) in areas.iter().zip(&fig.panels) {
        draw_panel(area, panel)?;
    }
    root.present().map_err(err)
}

/// A colour on a perceptually ordered dark-blue → green → yellow scale, `t` ∈ [0, 1].
fn scale_color(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 1.0 };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + f * (q - p)).round().clamp(0.0, 255.0) as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn draw_heatmap<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, map: &Heatmap) -> Result<(), String> {
    let (main, bar) = area.split_horizontally(area.dim_in_pixel().0.saturating_sub(90));
    let (lo, hi) = finite_range(map.values.iter().copied()).unwrap_or((0.0, 1.0));
    let span = if hi > lo { hi - lo } else { 1.0 };
    let (nx, ny) = (map.nx.max(2), map.ny.max(2));
    let dx = (map.x_range.1 - map.x_range.0) / (nx - 1) as f64;
    let dy = (map.y_range.1 - map.y_range.0) / (ny - 1) as f64;
    let xr = (map.x_range.0 - dx / 2.0)..(map.x_range.1 + dx / 2.0);
    let yr = (map.y_range.0 - dy / 2.0)..(map.y_range.1 + dy / 2.0);
    let mut chart = ChartBuilder::on(&main)
        .caption(&map.title, (FONT, 18))
        .margin(8)
        .x_label_area_size(42)
        .y_label_area_size(56)
        .build_cartesian_2d(xr, yr)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&map.x_label)
        .y_desc(&map.y_label)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw()
        .map_err(err)?;
    let cells = (0..ny).flat_map(|iy| (0..nx).map(move |ix| (ix, iy)));
    chart
        .draw_series(cells.map(|(ix, iy)| {
            let v = map.values.get(iy * nx + ix).copied().unwrap_or(f64::NAN);
            let x = map.x_range.0 + ix as f64 * dx;
            let y = map.y_range.0 + iy as f64 * dy;
            Rectangle::new(
                [(x - dx / 2.0, y - dy / 2.0), (x + dx / 2.0, y + dy / 2.0)],
                scale_color((v - lo) / span).filled(),
            )
        }))
        .map_err(err)?;
    let white = WHITE.stroke_width(2);
    chart
        .draw_series(
            map.markers
                .iter()
                .filter(|m| !m.2)
                .map(|&(x, y, _)| Circle::new((x, y), 5, white)),
        )
        .map_err(err)?
        .label("local minimum of the section")
        .legend(|(x, y)| Circle::new((x + 9, y), 5, BLACK.stroke_width(2)));
    chart
        .draw_series(
            map.markers
                .iter()
                .filter(|m| m.2)
                .map(|&(x, y, _)| Cross::new((x, y), 7, RED.stroke_width(3))),
        )
        .map_err(err)?
        .label("truth")
        .legend(|(x, y)| Cross::new((x + 9, y), 6, RED.stroke_width(3)));
    chart
        .configure_series_labels()
        .label_font((FONT, 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(err)?;
    // Colour bar.
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(40)
        .margin_bottom(50)
        .margin_right(8)
        .y_label_area_size(48)
        .build_cartesian_2d(0.0..1.0, lo..(lo + span))
        .map_err(err)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(&map.value_label)
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 13))
        .draw()
        .map_err(err)?;
    let steps = 64;
    cb.draw_series((0..steps).map(|k| {
        let a = lo + span * k as f64 / steps as f64;
        let b = lo + span * (k + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            scale_color((k as f64 + 0.5) / steps as f64).filled(),
        )
    }))
    .map_err(err)?;
    Ok(())
}

fn draw_heatmaps<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    maps: &[Heatmap],
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, (FONT, 22)).map_err(err)?;
    let areas = root.split_evenly((1, maps.len().max(1)));
    for (area, map) in areas.iter().zip(maps) {
        draw_heatmap(area, map)?;
    }
    root.present().map_err(err)
}

fn both(stem: &Path) -> (PathBuf, PathBuf) {
    (stem.with_extension("svg"), stem.with_extension("png"))
}

/// Writes `fig` to `stem.svg` and `stem.png`; returns the two paths.
pub fn write_figure(stem: &Path, fig: &Figure) -> Result<Vec<PathBuf>, String> {
    register_fonts()?;
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        ensure_dir(dir)?;
    }
    let (svg, png) = both(stem);
    draw_figure(SVGBackend::new(&svg, fig.size).into_drawing_area(), fig)
        .map_err(|e| format!("{}: {e}", svg.display()))?;
    draw_figure(BitMapBackend::new(&png, fig.size).into_drawing_area(), fig)
        .map_err(|e| format!("{}: {e}", png.display()))?;
    Ok(vec![svg, png])
}

/// Writes heat maps side by side to `stem.svg` and `stem.png`; returns the two paths.
pub fn write_heatmaps(stem: &Path, title: &str, maps: &[Heatmap], size: (u32, u32)) -> Result<Vec<PathBuf>, String> {
    register_fonts()?;
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        ensure_dir(dir)?;
    }
    let (svg, png) = both(stem);
    draw_heatmaps(SVGBackend::new(&svg, size).into_drawing_area(), title, maps)
        .map_err(|e| format!("{}: {e}", svg.display()))?;
    draw_heatmaps(BitMapBackend::new(&png, size).into_drawing_area(), title, maps)
        .map_err(|e| format!("{}: {e}", png.display()))?;
    Ok(vec![svg, png])
}

/// Creates an output folder (and its parents).
pub fn ensure_dir(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_is_monotone_in_brightness_and_total() {
        let lum = |c: RGBColor| 0.2126 * c.0 as f64 + 0.7152 * c.1 as f64 + 0.0722 * c.2 as f64;
        let mut prev = -1.0;
        for k in 0..=20 {
            let l = lum(scale_color(k as f64 / 20.0));
            assert!(l > prev, "luminance must rise along the scale");
            prev = l;
        }
        assert_eq!(scale_color(f64::NAN), scale_color(1.0));
        assert_eq!(scale_color(-3.0), scale_color(0.0));
    }

    #[test]
    fn ranges_skip_non_finite_values() {
        let r = finite_range([1.0, f64::NAN, -2.0, f64::INFINITY].into_iter());
        assert_eq!(r, Some((-2.0, 1.0)));
        assert_eq!(finite_range([f64::NAN].into_iter()), None);
    }
}
