//! Shared figure helpers: the embedded font and a few chart shapes, so that
//! every PNG the toolkit writes renders text on a machine without fonts.

pub(crate) mod blend;
pub(crate) mod plan;
pub(crate) mod robot;

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use crate::error::{CliError, CliResult};

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Registers the embedded DejaVu Sans as the `sans-serif` family. Call
/// before drawing any text; cheap after the first call.
pub(crate) fn init_font() {
    REGISTER.call_once(|| {
        for style in [
            FontStyle::Normal,
            FontStyle::Bold,
            FontStyle::Italic,
            FontStyle::Oblique,
        ] {
            // Registration only fails on a malformed font, and this one is embedded.
            let _ = plotters::style::register_font("sans-serif", style, FONT);
        }
    });
}

/// Draws a `size` figure with `draw` into memory and writes it as a PNG
/// through [`cnmp_core::write_atomic`]; a path not ending in `.png` is bad
/// input (exit 2), a drawing or encoding failure exit 1.
pub(crate) fn figure(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> CliResult,
) -> CliResult {
    let png = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !png {
        return Err(CliError::input(format!(
            "{}: figures are PNG files: give a name ending in .png",
            path.display()
        )));
    }
    let (w, h) = size;
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        draw(&root)?;
        root.present().map_err(plot_err(path))?;
    }
    let mut bytes = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut bytes),
        &buf,
        w,
        h,
        image::ColorType::Rgb8,
    )
    .map_err(|e| CliError::failure(format!("{}: cannot encode figure: {e}", path.display())))?;
    cnmp_core::write_atomic(path, &bytes)?;
    Ok(())
}

/// Maps a plotting error on `path` to a one-line failure.
pub(crate) fn plot_err<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> CliError + '_ {
    move |e| CliError::failure(format!("{}: cannot draw figure: {e}", path.display()))
}

/// Draws the legend of `chart`'s labelled series in the figures' style
/// (white at 80 %, a black border), where plotters puts it by default.
pub(crate) fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    path: &Path,
) -> CliResult {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err(path))
}

/// One line of a line chart, with an optional band (mean ± std).
#[derive(Debug, Clone)]
pub(crate) struct Series {
    pub(crate) label: String,
    pub(crate) points: Vec<(f64, f64)>,
    /// Half-width of a shaded band around the line, per point.
    pub(crate) band: Option<Vec<f64>>,
    pub(crate) color: RGBColor,
    pub(crate) dashed: bool,
    pub(crate) markers: bool,
}

impl Series {
    pub(crate) fn line(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Series {
            label: label.into(),
            points,
            band: None,
            color,
            dashed: false,
            markers: false,
        }
    }
}

/// A palette that stays readable on white.
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

fn bounds(series: &[Series]) -> (f64, f64, f64, f64) {
    let mut b = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for s in series {
        for (i, &(x, y)) in s.points.iter().enumerate() {
            let w = s.band.as_ref().map_or(0.0, |b| b[i]);
            b.0 = b.0.min(x);
            b.1 = b.1.max(x);
            b.2 = b.2.min(y - w);
            b.3 = b.3.max(y + w);
        }
    }
    if !b.0.is_finite() {
        return (0.0, 1.0, 0.0, 1.0);
    }
    let pad = |lo: f64, hi: f64| {
        let p = ((hi - lo) * 0.05).max(1e-9);
        (lo - p, hi + p)
    };
    let (x0, x1) = pad(b.0, b.1);
    let (y0, y1) = pad(b.2, b.3);
    (x0, x1, y0, y1)
}

/// Draws line charts side by side into a PNG, one panel per entry of
/// `panels`: (title, x-axis label, y-axis label, series); each panel is
/// `panel_size` pixels.
pub(crate) fn line_panels(
    path: &Path,
    panels: &[(String, String, String, Vec<Series>)],
    panel_size: (u32, u32),
) -> CliResult {
    init_font();
    let n = panels.len().max(1) as u32;
    crate::plot::figure(path, (panel_size.0 * n, panel_size.1), |root| {
        let err = plot_err(path);
        root.fill(&WHITE).map_err(&err)?;
        let areas = root.split_evenly((1, n as usize));
        for ((title, xl, yl, series), area) in panels.iter().zip(areas) {
            let (x0, x1, y0, y1) = bounds(series);
            let mut chart = ChartBuilder::on(&area)
                .caption(title, ("sans-serif", 20))
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(55)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(&err)?;
            chart
                .configure_mesh()
                .x_desc(xl.as_str())
                .y_desc(yl.as_str())
                .draw()
                .map_err(&err)?;
            for s in series {
                let c = s.color;
                if let Some(band) = &s.band {
                    let upper = s.points.iter().zip(band).map(|(&(x, y), w)| (x, y + w));
                    let lower = s
                        .points
                        .iter()
                        .zip(band)
                        .rev()
                        .map(|(&(x, y), w)| (x, y - w));
                    let poly: Vec<(f64, f64)> = upper.chain(lower).collect();
                    chart
                        .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.2).filled())))
                        .map_err(&err)?;
                }
                let style = c.stroke_width(2);
                let drawn = if s.dashed {
                    chart.draw_series(DashedLineSeries::new(s.points.iter().copied(), 6, 4, style))
                } else if s.markers {
                    chart.draw_series(s.points.iter().map(|&p| Circle::new(p, 5, c.filled())))
                } else {
                    chart.draw_series(LineSeries::new(s.points.iter().copied(), style))
                }
                .map_err(&err)?;
                if !s.label.is_empty() {
                    drawn.label(s.label.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
                }
            }
            if series.iter().any(|s| !s.label.is_empty()) {
                legend(&mut chart, path)?;
            }
        }
        Ok(())
    })
}
