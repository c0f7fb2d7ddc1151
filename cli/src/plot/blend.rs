//! Figures of the blend demo: the task-parameter interpolation surface,
//! the blended trajectory over the demonstrations, and the conditioning path.

use std::path::Path;

use blend::{Blend, Surface};
use cnmp_core::Observation;
use plotters::prelude::*;

use crate::error::CliResult;
use crate::plot::{init_font, line_panels, plot_err, Series, AXIS_DESC, PALETTE, TICKS, TITLE};

/// The heat map of the predicted value over time x task parameter (first
/// value dimension; the y axis is the first task parameter, or the mix for
/// vector task parameters), with the blend's task parameters over time on top.
pub(crate) fn surface(path: &Path, s: &Surface, blend: &Blend) -> CliResult {
    init_font();
    let err = plot_err(path);
    let scalar = s.tp.first().is_some_and(|tp| tp.len() == 1);
    let row_y: Vec<f64> = if scalar {
        s.tp.iter().map(|tp| tp[0]).collect()
    } else {
        s.mix.clone()
    };
    let (y0, y1) = (
        row_y.iter().copied().fold(f64::INFINITY, f64::min),
        row_y.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let (y0, y1) = if y1 > y0 {
        (y0, y1)
    } else {
        (y0 - 0.5, y0 + 0.5)
    };
    let values: Vec<f64> = (0..s.tp.len())
        .flat_map(|r| (0..s.t.len()).map(move |c| (r, c)))
        .map(|(r, c)| s.mean_at(r, c)[0])
        .collect();
    let vmin = values.iter().copied().fold(f64::INFINITY, f64::min);
    let vmax = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let vmax = if vmax > vmin { vmax } else { vmin + 1e-9 };
    let color = |v: f64| ViridisRGB.get_color_normalized(v as f32, vmin as f32, vmax as f32);

    crate::plot::figure(path, (940, 600), |root| {
        root.fill(&WHITE).map_err(&err)?;
        let (main, bar) = root.split_horizontally(800);
        let mut chart = ChartBuilder::on(&main)
            .caption(
                "Predicted mean over phase and task parameter; white: the blend's task parameter",
                ("sans-serif", TITLE - 2),
            )
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(0.0..1.0, y0..y1)
            .map_err(&err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("phase t")
            .y_desc(if scalar { "task parameter" } else { "mix" })
            .label_style(("sans-serif", TICKS))
            .axis_desc_style(("sans-serif", AXIS_DESC))
            .draw()
            .map_err(&err)?;
        let (nr, nc) = (s.tp.len(), s.t.len());
        let half = |v: &[f64], i: usize| -> (f64, f64) {
            let lo = if i == 0 {
                v[0]
            } else {
                0.5 * (v[i - 1] + v[i])
            };
            let hi = if i + 1 == v.len() {
                v[i]
            } else {
                0.5 * (v[i] + v[i + 1])
            };
            (lo, hi)
        };
        chart
            .draw_series((0..nr).flat_map(|r| {
                let (ya, yb) = half(&row_y, r);
                let t = &s.t;
                (0..nc).map(move |c| {
                    let (xa, xb) = half(t, c);
                    Rectangle::new([(xa, ya), (xb, yb)], color(s.mean_at(r, c)[0]).filled())
                })
            }))
            .map_err(&err)?;
        let tp_path: Vec<(f64, f64)> = blend
            .trajectory
            .t
            .iter()
            .zip(&blend.path)
            .map(|(&t, o)| {
                let y = if scalar {
                    o.tp[0]
                } else {
                    // The mix of a vector tp: its distance from the first row's
                    // tp over the rows' span.
                    let (a, b) = (&s.tp[0], &s.tp[nr - 1]);
                    let span: f64 = a.iter().zip(b).map(|(x, y)| (y - x) * (y - x)).sum();
                    let along: f64 =
                        o.tp.iter()
                            .zip(a)
                            .zip(b)
                            .map(|((v, x), y)| (v - x) * (y - x))
                            .sum();
                    if span > 0.0 {
                        along / span
                    } else {
                        0.0
                    }
                };
                (t, y)
            })
            .collect();
        chart
            .draw_series(LineSeries::new(tp_path, WHITE.stroke_width(3)))
            .map_err(&err)?;

        let mut cb = ChartBuilder::on(&bar)
            .margin_top(44)
            .margin_bottom(60)
            .margin_right(8)
            .y_label_area_size(100)
            .build_cartesian_2d(0.0..1.0, vmin..vmax)
            .map_err(&err)?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc("predicted value (first dimension)")
            .label_style(("sans-serif", TICKS))
            .axis_desc_style(("sans-serif", AXIS_DESC))
            .draw()
            .map_err(&err)?;
        let steps = 100;
        cb.draw_series((0..steps).map(|i| {
            let a = vmin + (vmax - vmin) * i as f64 / steps as f64;
            let b = vmin + (vmax - vmin) * (i + 1) as f64 / steps as f64;
            Rectangle::new([(0.0, a), (1.0, b)], color(0.5 * (a + b)).filled())
        }))
        .map_err(&err)?;
        Ok(())
    })
}

/// The blended trajectory with its std band over the training
/// demonstrations, the other schedules, the baseline and the conditions.
pub(crate) fn trajectory(
    path: &Path,
    data: &cnmp_train::Dataset,
    conditions: &[Observation],
    main: &Blend,
    all: &[(String, &Blend)],
) -> CliResult {
    let mut series = Vec::new();
    let skills: Vec<Option<&String>> = {
        let mut v: Vec<Option<&String>> = Vec::new();
        for d in data.training() {
            if !v.contains(&d.skill.as_ref()) {
                v.push(d.skill.as_ref());
            }
        }
        v
    };
    let mut labelled = Vec::new();
    for d in data.training() {
        let k = skills
            .iter()
            .position(|s| *s == d.skill.as_ref())
            .unwrap_or(0);
        let c = [LIGHT, DARK][k % 2];
        let label = if labelled.contains(&k) {
            String::new()
        } else {
            labelled.push(k);
            format!(
                "demos {}",
                d.skill
                    .clone()
                    .unwrap_or_else(|| cnmp_train::tp_label(&d.tp))
            )
        };
        let pts = d
            .phase
            .iter()
            .zip(&d.values)
            .map(|(&t, &y)| (t, y))
            .collect();
        series.push(Series::line(label, pts, c));
    }
    let xy = |b: &Blend| -> Vec<(f64, f64)> {
        b.trajectory
            .t
            .iter()
            .enumerate()
            .map(|(i, &t)| (t, b.trajectory.mean_at(i)[0]))
            .collect()
    };
    let mut base = Series::line("plain CNMP, both conditions", xy_baseline(main), PALETTE[3]);
    base.dashed = true;
    series.push(base);
    for (k, (name, b)) in all.iter().enumerate().skip(1) {
        series.push(Series::line(
            format!("blend {name}"),
            xy(b),
            schedule_colour(k),
        ));
    }
    let mut s = Series::line(
        format!("blend {} ± 2 std", all[0].0),
        xy(main),
        schedule_colour(0),
    );
    s.band = Some(
        (0..main.trajectory.len())
            .map(|i| 2.0 * main.trajectory.std_at(i)[0])
            .collect(),
    );
    series.push(s);
    let mut conds = Series::line(
        "conditions",
        conditions.iter().map(|c| (c.t, c.y[0])).collect(),
        BLACK,
    );
    conds.markers = true;
    series.push(conds);
    line_panels(
        path,
        &[(
            "Blend from up (t=0) to down (t=1)".into(),
            "phase t".into(),
            "y".into(),
            series,
        )],
        (900, 560),
    )
}

/// The demos of the first skill and the trajectory of the first condition.
const LIGHT: RGBColor = RGBColor(170, 170, 170);
/// The demos of the second skill and the trajectory of the second condition.
const DARK: RGBColor = RGBColor(100, 100, 100);

/// The colour of the `k`-th schedule of the demo (linear first), the same
/// in every blend figure; red stays the plain CNMP's and the conditions'.
fn schedule_colour(k: usize) -> RGBColor {
    PALETTE[[0, 4, 5, 6, 2, 1][k % 6]]
}

fn xy_baseline(b: &Blend) -> Vec<(f64, f64)> {
    b.baseline
        .t
        .iter()
        .enumerate()
        .map(|(i, &t)| (t, b.baseline.mean_at(i)[0]))
        .collect()
}

/// The conditioning path: where the single observation sits at each time,
/// over the two conditions' own trajectories; and the task parameter over
/// time for every schedule.
pub(crate) fn path(
    file: &Path,
    main: &Blend,
    traj_a: &[(f64, f64)],
    traj_b: &[(f64, f64)],
    all: &[(String, &Blend)],
) -> CliResult {
    let mut left = vec![
        Series::line("trajectory of condition 1", traj_a.to_vec(), LIGHT),
        Series::line("trajectory of condition 2", traj_b.to_vec(), DARK),
    ];
    let mut obs: Vec<(f64, f64)> = main.path.iter().map(|o| (o.t, o.y[0])).collect();
    obs.dedup();
    let mut p = Series::line("conditioning point", obs, PALETTE[3]);
    p.markers = true;
    left.push(p);
    let right: Vec<Series> = all
        .iter()
        .enumerate()
        .map(|(k, (name, b))| {
            let pts = b
                .trajectory
                .t
                .iter()
                .zip(&b.path)
                .map(|(&t, o)| (t, o.tp[0]))
                .collect();
            Series::line(format!("blend {name}"), pts, schedule_colour(k))
        })
        .collect();
    line_panels(
        file,
        &[
            (
                "Conditioning path".into(),
                "phase t".into(),
                "y".into(),
                left,
            ),
            (
                "Task parameter over time".into(),
                "phase t".into(),
                "tp".into(),
                right,
            ),
        ],
        (640, 480),
    )
}
