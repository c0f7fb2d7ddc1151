//! The LASA part of `cnmp demo`: one real shape, one demo held out, the
//! CNMP conditioned on three of its via-points, drawn against the demos:
//! positions, and velocities beside them (a network of ReLUs shows its
//! kinks there as steps).

use std::path::Path;

use cnmp_bench::lasa::{self, BenchConfig, Conditioned, PHASES, PROTOCOLS};
use serde_json::{json, Value};

use crate::error::{CliError, CliResult};
use crate::plot::{line_panels, Series, PALETTE};
use crate::util::{num, Table};

/// Light grey for the training demos.
const GREY: plotters::style::RGBColor = plotters::style::RGBColor(170, 170, 170);
/// The held-out demo.
const BLACK: plotters::style::RGBColor = plotters::style::RGBColor(0, 0, 0);

/// Trains on the first shape of `data` with its demo `held_out` left out,
/// scores the fold and draws `lasa.png` (x-y, x and y over phase, their
/// velocities over phase) and
/// writes `lasa_prediction.csv` into `out`.
pub(crate) fn demo(
    data: &Path,
    held_out: usize,
    config: &BenchConfig,
    out: &Path,
) -> CliResult<Value> {
    let shapes = lasa::load_shapes(data)?;
    let shape = &shapes[0];
    if shape.data.d_y() != 2 {
        return Err(CliError::input(format!(
            "{}: the LASA figure draws 2-D shapes, `{}` has {} value columns",
            data.display(),
            shape.name,
            shape.data.d_y()
        )));
    }
    let (fold, model) = lasa::run_fold(shape, held_out, config)?;
    let held = shape.data.demos[held_out].resample(PHASES);
    let scored = match config.pass_through.wrap(&model)? {
        Some(through) => lasa::score(&through, &held)?,
        None => lasa::score(&model, &held)?,
    };
    let three = PROTOCOLS.len() - 1;
    let (pred, _) = &scored[three];
    write_csv(pred, &held, &out.join("lasa_prediction.csv"))?;
    plot(shape, held_out, &held, pred, &out.join("lasa.png"))?;
    let by_protocol = |scores: &[lasa::ProtocolScore]| -> serde_json::Map<String, Value> {
        PROTOCOLS
            .iter()
            .zip(scores)
            .map(|(p, s)| {
                (
                    p.name.to_string(),
                    json!({"rmse": s.rmse, "via_error": s.via_error}),
                )
            })
            .collect()
    };
    let scores = by_protocol(&fold.scores);
    let promp = by_protocol(&fold.promp);
    println!(
        "== LASA {} (demo {held_out} held out, {} steps): RMSE {} mm, ProMP {} mm, mean demo {:.3} mm",
        shape.name,
        fold.steps,
        rmses(&fold.scores),
        rmses(&fold.promp),
        fold.mean_demo
    );
    Ok(json!({
        "shape": shape.name,
        "held_out": held_out,
        "steps": fold.steps,
        "mean_demo": fold.mean_demo,
        "scores": scores,
        "promp": promp,
    }))
}

/// `start 1.234, start_mid ..., three ...`: the RMSE of each protocol.
fn rmses(scores: &[lasa::ProtocolScore]) -> String {
    PROTOCOLS
        .iter()
        .zip(scores)
        .map(|(p, s)| format!("{} {:.3}", p.name, s.rmse))
        .collect::<Vec<_>>()
        .join(", ")
}

fn write_csv(pred: &Conditioned, held: &[f64], path: &Path) -> CliResult {
    let mut table = Table::new(
        ["t", "x", "y", "x_mean", "y_mean", "x_std", "y_std"]
            .map(String::from)
            .to_vec(),
    );
    for i in 0..PHASES {
        let t = i as f64 / (PHASES - 1) as f64;
        table.push(vec![
            num(t),
            num(held[2 * i]),
            num(held[2 * i + 1]),
            num(pred.mean[2 * i]),
            num(pred.mean[2 * i + 1]),
            num(pred.std[2 * i]),
            num(pred.std[2 * i + 1]),
        ]);
    }
    Ok(table.write(path)?)
}

fn plot(
    shape: &lasa::Shape,
    held_out: usize,
    held: &[f64],
    pred: &Conditioned,
    path: &Path,
) -> CliResult {
    let d_y = shape.data.d_y();
    let phase = |i: usize| i as f64 / (PHASES - 1) as f64;
    let vias: Vec<usize> = PROTOCOLS[PROTOCOLS.len() - 1]
        .phases
        .iter()
        .map(|&p| lasa::phase_index(p))
        .collect();
    let blue = PALETTE[0];
    let red = PALETTE[3];
    // Panel 0: the plane; panels 1 and 2: each dimension over phase;
    // panels 3 and 4: each dimension's velocity over phase.
    let mut panels = Vec::new();
    for panel in 0..=2 * d_y.min(2) {
        let velocity = panel > d_y;
        let dim = if velocity {
            panel - d_y - 1
        } else {
            panel.max(1) - 1
        };
        let pick = |v: &[f64], i: usize| -> (f64, f64) {
            if panel == 0 {
                (v[i * d_y], v[i * d_y + 1])
            } else if velocity {
                (phase(i), rate(v, d_y, dim, i))
            } else {
                (phase(i), v[i * d_y + dim])
            }
        };
        let mut series = Vec::new();
        for (k, d) in shape.data.demos.iter().enumerate() {
            if k == held_out {
                continue;
            }
            let v = d.resample(PHASES);
            let label = if series.is_empty() {
                "training demos"
            } else {
                ""
            };
            series.push(Series::line(
                label,
                (0..PHASES).map(|i| pick(&v, i)).collect(),
                GREY,
            ));
        }
        series.push(Series {
            dashed: true,
            ..Series::line(
                format!("held-out demo {held_out}"),
                (0..PHASES).map(|i| pick(held, i)).collect(),
                BLACK,
            )
        });
        let band = (panel > 0 && !velocity)
            .then(|| (0..PHASES).map(|i| 2.0 * pred.std[i * d_y + dim]).collect());
        series.push(Series {
            band,
            ..Series::line(
                "CNMP mean ± 2 std",
                (0..PHASES).map(|i| pick(&pred.mean, i)).collect(),
                blue,
            )
        });
        if !velocity {
            series.push(Series {
                markers: true,
                ..Series::line(
                    "via-points",
                    vias.iter().map(|&i| pick(held, i)).collect(),
                    red,
                )
            });
        }
        let names = &shape.data.value_names;
        let (title, xl, yl) = if panel == 0 {
            (
                format!("LASA {}: 3 via-points", shape.name),
                format!("{} (mm)", names[0]),
                format!("{} (mm)", names[1]),
            )
        } else if velocity {
            (
                format!("{} velocity over phase", names[dim]),
                "phase".to_string(),
                format!("d{} / d phase (mm)", names[dim]),
            )
        } else {
            (
                format!("{} over phase", names[dim]),
                "phase".to_string(),
                format!("{} (mm)", names[dim]),
            )
        };
        panels.push((title, xl, yl, series));
    }
    line_panels(path, &panels, (520, 480))
}

/// The rate of change of dimension `dim` of `v` (`PHASES x d_y`) at row `i`
/// per unit phase: the central difference inside, one-sided at the ends.
fn rate(v: &[f64], d_y: usize, dim: usize, i: usize) -> f64 {
    let (a, b) = (i.saturating_sub(1), (i + 1).min(PHASES - 1));
    let h = (b - a) as f64 / (PHASES - 1) as f64;
    (v[b * d_y + dim] - v[a * d_y + dim]) / h
}
