//! Shared figure helpers: the embedded font and a few chart shapes, so that
//! every PNG the toolkit writes renders text on a machine without fonts.

pub(crate) mod blend;
pub(crate) mod command;
pub(crate) mod plan;
pub(crate) mod recorder;
pub(crate) mod sheet;
mod tables;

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

/// Sizes of the figures' text (pixels): titles, axis descriptions, tick
/// labels (colour bars use the tick size too) and legend entries.
pub(crate) const TITLE: u32 = 20;
pub(crate) const AXIS_DESC: u32 = 16;
pub(crate) const TICKS: u32 = 14;
pub(crate) const LEGEND: u32 = 15;

/// Panels per row of [`line_panels`].
const PER_ROW: usize = 3;

/// One panel of [`line_panels`]: title, x-axis label, y-axis label, series.
pub(crate) type Panel = (String, String, String, Vec<Series>);

/// One entry of a figure's legend.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Entry {
    pub(crate) label: String,
    pub(crate) color: RGBColor,
    pub(crate) dashed: bool,
    pub(crate) markers: bool,
    pub(crate) band: bool,
    /// A cross instead of a dot (the pruned nodes of a tree).
    pub(crate) cross: bool,
}

impl Entry {
    fn of(s: &Series) -> Entry {
        Entry {
            label: s.label.clone(),
            color: s.color,
            dashed: s.dashed,
            markers: s.markers,
            band: s.band.is_some(),
            cross: false,
        }
    }
}

/// Pixels the legend strip of `entries` takes to the right of the panels.
pub(crate) fn legend_width(entries: &[Entry]) -> u32 {
    if entries.is_empty() {
        return 0;
    }
    let longest = entries
        .iter()
        .map(|e| e.label.chars().count())
        .max()
        .unwrap_or(0) as u32;
    (60 + longest * LEGEND * 55 / 100).min(420)
}

/// Draws `entries` as a column into `area` (the strip beside the panels,
/// so that a legend never covers data), from the top.
pub(crate) fn draw_legend(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    entries: &[Entry],
    path: &Path,
) -> CliResult {
    let err = plot_err(path);
    let font = ("sans-serif", LEGEND).into_font().color(&BLACK);
    for (i, e) in entries.iter().enumerate() {
        let y = 50 + 26 * i as i32;
        let c = e.color;
        if e.band {
            area.draw(&Rectangle::new(
                [(8, y - 7), (40, y + 7)],
                c.mix(0.25).filled(),
            ))
            .map_err(&err)?;
        }
        if e.cross {
            area.draw(&Cross::new((24, y), 6, c.stroke_width(3)))
                .map_err(&err)?;
        } else if e.markers {
            area.draw(&Circle::new((24, y), 5, c.filled()))
                .map_err(&err)?;
        } else if e.dashed {
            for x in [8, 20, 32] {
                area.draw(&PathElement::new(
                    vec![(x, y), (x + 8, y)],
                    c.stroke_width(2),
                ))
                .map_err(&err)?;
            }
        } else {
            area.draw(&PathElement::new(vec![(8, y), (40, y)], c.stroke_width(2)))
                .map_err(&err)?;
        }
        area.draw(&Text::new(e.label.clone(), (48, y - 8), font.clone()))
            .map_err(&err)?;
    }
    Ok(())
}

/// The legend entries of `panels`' labelled series, each label once (the
/// first series of a label gives its style), then `extra`.
fn entries(panels: &[Panel], extra: &[Entry]) -> Vec<Entry> {
    let mut out: Vec<Entry> = Vec::new();
    for s in panels.iter().flat_map(|p| &p.3) {
        if s.label.is_empty() {
            continue;
        }
        match out.iter_mut().find(|e| e.label == s.label) {
            // A series drawn with its band in one panel and without in
            // another (a plane view) is one entry, with the band.
            Some(e) => e.band |= s.band.is_some(),
            None => out.push(Entry::of(s)),
        }
    }
    for e in extra {
        if !out.iter().any(|o| o.label == e.label) {
            out.push(e.clone());
        }
    }
    out
}

/// Draws line charts into a PNG, up to three panels a row, each
/// `panel_size` pixels, with one legend for the figure in a strip to the
/// right: every label once, so a series drawn in several panels (in the
/// same colour) has one entry; `extra` adds entries no series carries (a
/// style shared by many series, say).
pub(crate) fn line_panels(path: &Path, panels: &[Panel], panel_size: (u32, u32)) -> CliResult {
    line_panels_with(path, panels, panel_size, &[])
}

/// [`line_panels`] with extra legend entries.
pub(crate) fn line_panels_with(
    path: &Path,
    panels: &[Panel],
    panel_size: (u32, u32),
    extra: &[Entry],
) -> CliResult {
    init_font();
    let n = panels.len().max(1);
    let cols = n.min(PER_ROW);
    let rows = n.div_ceil(cols);
    let legend = entries(panels, extra);
    let lw = legend_width(&legend);
    let size = (
        panel_size.0 * cols as u32 + lw,
        (panel_size.1 * rows as u32).max(60 + 26 * legend.len() as u32),
    );
    crate::plot::figure(path, size, |root| {
        let err = plot_err(path);
        root.fill(&WHITE).map_err(&err)?;
        let (grid, strip) = root.split_horizontally(panel_size.0 * cols as u32);
        let (grid, _) = grid.split_vertically(panel_size.1 * rows as u32);
        let areas = grid.split_evenly((rows, cols));
        for ((title, xl, yl, series), area) in panels.iter().zip(areas) {
            draw_panel(&area, path, title, xl, yl, series)?;
        }
        draw_legend(&strip, &legend, path)
    })
}

/// One line chart of [`line_panels`].
fn draw_panel(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    path: &Path,
    title: &str,
    xl: &str,
    yl: &str,
    series: &[Series],
) -> CliResult {
    let err = plot_err(path);
    let (x0, x1, y0, y1) = bounds(series);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", TITLE))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(&err)?;
    chart
        .configure_mesh()
        .x_desc(xl)
        .y_desc(yl)
        .label_style(("sans-serif", TICKS))
        .axis_desc_style(("sans-serif", AXIS_DESC))
        .draw()
        .map_err(&err)?;
    // Bands first, so that no band hides a line.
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
                .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.25).filled())))
                .map_err(&err)?;
        }
    }
    for s in series {
        let c = s.color;
        let style = c.stroke_width(2);
        if s.dashed {
            chart.draw_series(DashedLineSeries::new(s.points.iter().copied(), 6, 4, style))
        } else if s.markers {
            chart.draw_series(s.points.iter().map(|&p| Circle::new(p, 5, c.filled())))
        } else {
            chart.draw_series(LineSeries::new(s.points.iter().copied(), style))
        }
        .map_err(&err)?;
    }
    Ok(())
}
