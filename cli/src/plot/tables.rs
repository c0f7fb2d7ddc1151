//! Figures of the trajectory tables the toolkit writes, read back from
//! their CSV: a prediction (`t`, `<dim>_mean`, `<dim>_std`, with the
//! demonstration `<dim>` where the file has it), a blend (its task
//! parameters over time and its conditions `cond_<dim>`), a plan (`skill`
//! per row: the skill boundaries), the planning demo's sequences
//! (`sequence`, `skills`), the demo's predictions of each demonstration
//! (`demo`, `validation`), and a blend's conditioning path (`obs_t`).

use std::path::Path;

use plotters::style::RGBColor;

use crate::error::{CliError, CliResult};
use crate::plot::sheet::Sheet;
use crate::plot::{line_panels_with, Entry, Panel, Series, PALETTE};

/// Most value dimensions a figure draws (one panel each).
const MAX_DIMS: usize = 12;
/// Most sequences or demonstrations named in a legend.
const MAX_NAMED: usize = 12;
/// The demonstrations' colour where one colour means "the data".
const DARK: RGBColor = RGBColor(60, 60, 60);
/// Skill boundaries.
const BOUNDARY: RGBColor = RGBColor(150, 150, 150);

/// One value dimension: its `<dim>_mean` column and the columns beside it.
#[derive(Debug)]
struct Dim {
    name: String,
    mean: usize,
    std: Option<usize>,
    truth: Option<usize>,
    cond: Option<usize>,
}

/// Columns that name rows rather than hold values.
const LABELS: [&str; 6] = ["t", "skill", "sequence", "skills", "demo", "validation"];

/// Whether the header is a trajectory table of the toolkit.
pub(crate) fn is_trajectory(names: &[String]) -> bool {
    names.iter().any(|n| n == "t") && names.iter().any(|n| n.ends_with("_mean"))
}

/// Whether the header is a blend's conditioning path (`--path-out`).
pub(crate) fn is_path(names: &[String]) -> bool {
    names.first().is_some_and(|n| n == "t") && names.iter().any(|n| n == "obs_t")
}

fn dims(sheet: &Sheet) -> Vec<Dim> {
    sheet
        .names
        .iter()
        .enumerate()
        .filter_map(|(j, n)| {
            let name = n.strip_suffix("_mean")?.to_string();
            Some(Dim {
                std: sheet.col(&format!("{name}_std")),
                truth: sheet.col(&name),
                cond: sheet.col(&format!("cond_{name}")),
                mean: j,
                name,
            })
        })
        .collect()
}

/// The numeric columns no dimension claims: task parameters.
fn task_parameters(sheet: &Sheet, dims: &[Dim]) -> Vec<usize> {
    (0..sheet.names.len())
        .filter(|&j| {
            !LABELS.contains(&sheet.names[j].as_str())
                && !dims.iter().any(|d| {
                    j == d.mean || Some(j) == d.std || Some(j) == d.truth || Some(j) == d.cond
                })
        })
        .collect()
}

/// The values of one dimension, read once.
struct Values {
    mean: Vec<f64>,
    band: Option<Vec<f64>>,
    truth: Option<Vec<f64>>,
    cond: Option<Vec<Option<f64>>>,
}

fn values(sheet: &Sheet, d: &Dim) -> CliResult<Values> {
    Ok(Values {
        mean: sheet.numbers(d.mean)?,
        band: d
            .std
            .map(|j| {
                sheet
                    .numbers(j)
                    .map(|v| v.iter().map(|s| 2.0 * s).collect())
            })
            .transpose()?,
        truth: d.truth.map(|j| sheet.numbers(j)).transpose()?,
        cond: d.cond.map(|j| sheet.optional(j)).transpose()?,
    })
}

/// A line over `rows` of `t` and `v`, with its band.
fn line(
    label: impl Into<String>,
    rows: &[usize],
    t: &[f64],
    v: &Values,
    color: RGBColor,
) -> Series {
    Series {
        band: v
            .band
            .as_ref()
            .map(|b| rows.iter().map(|&i| b[i]).collect()),
        ..Series::line(
            label,
            rows.iter().map(|&i| (t[i], v.mean[i])).collect(),
            color,
        )
    }
}

/// Draws the figure of a trajectory table `sheet` into `out`.
pub(crate) fn trajectory(sheet: &Sheet, out: &Path) -> CliResult {
    let t = sheet
        .col("t")
        .ok_or_else(|| CliError::input(format!("{}: no `t` column", sheet.path().display())))?;
    let t = sheet.numbers(t)?;
    let mut dims = dims(sheet);
    let note = if dims.len() > MAX_DIMS {
        let n = dims.len();
        dims.truncate(MAX_DIMS);
        format!(" (first {MAX_DIMS} of {n} dimensions)")
    } else {
        String::new()
    };
    let tps = task_parameters(sheet, &dims);
    let vals = dims
        .iter()
        .map(|d| values(sheet, d))
        .collect::<CliResult<Vec<_>>>()?;
    let name = sheet
        .path()
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    if let Some(demo) = sheet.col("demo") {
        return demos(sheet, out, &t, &dims, &vals, &tps, demo);
    }
    if let Some(seq) = sheet.col("sequence") {
        return sequences(sheet, out, &t, &dims, &vals, seq, &name);
    }
    if let Some(skill) = sheet.col("skill") {
        return plan(sheet, out, &t, &dims, &vals, skill, &name);
    }
    let rows: Vec<usize> = (0..sheet.len()).collect();
    let blend = !tps.is_empty() || dims.iter().any(|d| d.cond.is_some());
    let what = if blend { "blend" } else { "prediction" };
    let mut panels: Vec<Panel> = Vec::new();
    let cond_series = |pick: &dyn Fn(usize, f64) -> (f64, f64), v: &Values| {
        v.cond.as_ref().map(|c| Series {
            markers: true,
            ..Series::line(
                "condition",
                c.iter()
                    .enumerate()
                    .filter_map(|(i, y)| y.map(|y| pick(i, y)))
                    .collect(),
                PALETTE[3],
            )
        })
    };
    if dims.len() == 2 {
        // The plane of the two dimensions, as the LASA figures show it.
        let (a, b) = (&vals[0], &vals[1]);
        // The label of the mean over time (the entry shows its band).
        let label = if a.band.is_some() {
            "mean ± 2 std"
        } else {
            "mean"
        };
        let mut s = vec![Series::line(
            label,
            rows.iter().map(|&i| (a.mean[i], b.mean[i])).collect(),
            PALETTE[0],
        )];
        if let (Some(x), Some(y)) = (&a.truth, &b.truth) {
            s.insert(
                0,
                Series {
                    dashed: true,
                    ..Series::line(
                        "demonstration",
                        rows.iter().map(|&i| (x[i], y[i])).collect(),
                        DARK,
                    )
                },
            );
        }
        if let (Some(x), Some(y)) = (&a.cond, &b.cond) {
            let pts: Vec<(f64, f64)> = x
                .iter()
                .zip(y)
                .filter_map(|(x, y)| Some(((*x)?, (*y)?)))
                .collect();
            s.push(Series {
                markers: true,
                ..Series::line("condition", pts, PALETTE[3])
            });
        }
        panels.push((
            format!("{name}: {} and {}", dims[0].name, dims[1].name),
            dims[0].name.clone(),
            dims[1].name.clone(),
            s,
        ));
    }
    for (d, v) in dims.iter().zip(&vals) {
        let mut s = Vec::new();
        if let Some(truth) = &v.truth {
            s.push(Series {
                dashed: true,
                ..Series::line(
                    "demonstration",
                    rows.iter().map(|&i| (t[i], truth[i])).collect(),
                    DARK,
                )
            });
        }
        let label = if v.band.is_some() {
            "mean ± 2 std"
        } else {
            "mean"
        };
        s.push(line(label, &rows, &t, v, PALETTE[0]));
        s.extend(cond_series(&|i, y| (t[i], y), v));
        panels.push((
            format!("{name}: {what} of {}{note}", d.name),
            "phase t".into(),
            d.name.clone(),
            s,
        ));
    }
    if !tps.is_empty() {
        let s = tps
            .iter()
            .enumerate()
            .map(|(k, &j)| {
                Ok(Series::line(
                    format!("task parameter {}", sheet.names[j]),
                    t.iter().copied().zip(sheet.numbers(j)?).collect(),
                    PALETTE[(k + 1) % PALETTE.len()],
                ))
            })
            .collect::<CliResult<Vec<_>>>()?;
        panels.push((
            format!("{name}: task parameters of the {what}"),
            "phase t".into(),
            "task parameter".into(),
            s,
        ));
    }
    line_panels_with(out, &panels, (560, 440), &[])
}

/// Consecutive runs of equal labels: (label, rows).
fn runs<'a>(labels: &[&'a str]) -> Vec<(&'a str, Vec<usize>)> {
    let mut out: Vec<(&str, Vec<usize>)> = Vec::new();
    for (i, &l) in labels.iter().enumerate() {
        match out.last_mut() {
            Some((last, rows)) if *last == l => rows.push(i),
            _ => out.push((l, vec![i])),
        }
    }
    out
}

/// A plan: each skill's part in its own colour (one legend entry per
/// skill), the boundaries between skills as grey dashed lines.
fn plan(
    sheet: &Sheet,
    out: &Path,
    t: &[f64],
    dims: &[Dim],
    vals: &[Values],
    skill: usize,
    name: &str,
) -> CliResult {
    let skills = sheet.texts(skill);
    let parts = runs(&skills);
    let mut names: Vec<&str> = Vec::new();
    for (s, _) in &parts {
        if !names.contains(s) {
            names.push(s);
        }
    }
    let order: Vec<String> = parts.iter().map(|(s, _)| s.to_string()).collect();
    let mut panels = Vec::new();
    for (d, v) in dims.iter().zip(vals) {
        let mut s = Vec::new();
        let (lo, hi) = span(v);
        for (k, (skill, rows)) in parts.iter().enumerate() {
            let c = PALETTE[names.iter().position(|n| n == skill).unwrap_or(0) % PALETTE.len()];
            s.push(line(*skill, rows, t, v, c));
            if k > 0 {
                let b = t[rows[0]];
                s.push(Series {
                    dashed: true,
                    ..Series::line("skill boundary", vec![(b, lo), (b, hi)], BOUNDARY)
                });
            }
        }
        panels.push((
            format!("{name}: plan, {}", d.name),
            "t (one unit per skill)".into(),
            d.name.clone(),
            s,
        ));
    }
    if panels.is_empty() {
        return Err(CliError::input(format!(
            "{}: a plan with no value columns",
            sheet.path().display()
        )));
    }
    panels[0].0 = format!("{name}: {}", order.join(" -> "));
    line_panels_with(out, &panels, (640, 440), &[])
}

/// The lowest and highest value of a dimension, its band included.
fn span(v: &Values) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for (i, m) in v.mean.iter().enumerate() {
        let w = v.band.as_ref().map_or(0.0, |b| b[i]);
        lo = lo.min(m - w);
        hi = hi.max(m + w);
    }
    (lo, hi)
}

/// The planning demo's sequences: one line per sequence, named by its
/// skills when there are few.
fn sequences(
    sheet: &Sheet,
    out: &Path,
    t: &[f64],
    dims: &[Dim],
    vals: &[Values],
    seq: usize,
    name: &str,
) -> CliResult {
    let ids = sheet.texts(seq);
    let labels = sheet.col("skills").map(|j| sheet.texts(j));
    let parts = runs(&ids);
    let named = parts.len() <= MAX_NAMED;
    let mut panels = Vec::new();
    for (d, v) in dims.iter().zip(vals) {
        let s = parts
            .iter()
            .enumerate()
            .map(|(k, (id, rows))| {
                let label = match (&labels, named) {
                    (Some(l), true) => l[rows[0]].to_string(),
                    (None, true) => format!("sequence {id}"),
                    _ => String::new(),
                };
                let mut line = line(label, rows, t, v, PALETTE[k % PALETTE.len()]);
                line.band = None;
                line
            })
            .collect();
        panels.push((
            format!("{name}: {} sequences, {}", parts.len(), d.name),
            "t over the sequence".into(),
            d.name.clone(),
            s,
        ));
    }
    line_panels_with(out, &panels, (760, 480), &[])
}

/// The demo's predictions of each demonstration from its first point:
/// demonstrated (training) and interpolated (validation) demos side by
/// side, one colour per skill or task-parameter vector in both panels.
fn demos(
    sheet: &Sheet,
    out: &Path,
    t: &[f64],
    dims: &[Dim],
    vals: &[Values],
    tps: &[usize],
    demo: usize,
) -> CliResult {
    let ids = sheet.texts(demo);
    let validation = sheet.col("validation").map(|j| sheet.texts(j));
    let skill = sheet.col("skill").map(|j| sheet.texts(j));
    let tp_cols = tps
        .iter()
        .map(|&j| sheet.numbers(j))
        .collect::<CliResult<Vec<_>>>()?;
    // The label of a row's task: its skill, else its task parameters.
    let task = |i: usize| -> String {
        match &skill {
            Some(s) if !s[i].is_empty() => s[i].to_string(),
            _ if tp_cols.is_empty() => "demos".to_string(),
            _ => format!(
                "tp {}",
                cnmp_train::tp_label(&tp_cols.iter().map(|c| c[i]).collect::<Vec<_>>())
            ),
        }
    };
    let parts = runs(&ids);
    let mut tasks: Vec<String> = Vec::new();
    for (_, rows) in &parts {
        let l = task(rows[0]);
        if !tasks.contains(&l) {
            tasks.push(l);
        }
    }
    let mut panels = Vec::new();
    for (d, v) in dims.iter().zip(vals) {
        for (title, held) in [("demonstrated", "false"), ("interpolated", "true")] {
            let mut s = Vec::new();
            for (_, rows) in parts.iter().filter(|(_, rows)| {
                validation
                    .as_ref()
                    .map_or(held == "false", |val| val[rows[0]] == held)
            }) {
                let l = task(rows[0]);
                let c = PALETTE[tasks.iter().position(|x| *x == l).unwrap_or(0) % PALETTE.len()];
                if let Some(truth) = &v.truth {
                    s.push(Series {
                        dashed: true,
                        ..Series::line("", rows.iter().map(|&i| (t[i], truth[i])).collect(), c)
                    });
                    s.push(Series {
                        markers: true,
                        ..Series::line("", vec![(t[rows[0]], truth[rows[0]])], BLACKISH)
                    });
                }
                s.push(line(l, rows, t, v, c));
            }
            if !s.is_empty() {
                panels.push((
                    format!("{title}: {}", d.name),
                    "phase t".into(),
                    d.name.clone(),
                    s,
                ));
            }
        }
    }
    let extra = [
        Entry {
            label: "demonstration (dashed)".into(),
            color: DARK,
            dashed: true,
            markers: false,
            band: false,
            cross: false,
        },
        Entry {
            label: "observed first point".into(),
            color: BLACKISH,
            dashed: false,
            markers: true,
            band: false,
            cross: false,
        },
        Entry {
            label: "CNMP mean ± 2 std (solid)".into(),
            color: DARK,
            dashed: false,
            markers: false,
            band: true,
            cross: false,
        },
    ];
    line_panels_with(out, &panels, (560, 440), &extra)
}

/// The observed first points.
const BLACKISH: RGBColor = RGBColor(0, 0, 0);

/// A blend's conditioning path: at each query time, the observation the
/// blend conditioned on, one panel per column (its phase, task parameters
/// and values).
pub(crate) fn path(sheet: &Sheet, out: &Path) -> CliResult {
    let t = sheet.numbers(0)?;
    let name = sheet
        .path()
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let mut panels = Vec::new();
    for j in (1..sheet.names.len()).take(MAX_DIMS) {
        let col = &sheet.names[j];
        let v = sheet.numbers(j)?;
        let what = col.strip_prefix("obs_").unwrap_or(col);
        panels.push((
            format!("{name}: {what} of the observation"),
            "query phase t".into(),
            what.to_string(),
            vec![Series::line(
                "the observation conditioned on",
                t.iter().copied().zip(v).collect(),
                PALETTE[0],
            )],
        ));
    }
    line_panels_with(out, &panels, (480, 400), &[])
}
