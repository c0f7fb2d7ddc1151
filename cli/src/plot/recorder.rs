//! The figure of a robot recording (recorder layout): the 3D end-effector
//! path coloured by gripper aperture with the tool's orientation frames
//! along it, and one subplot per joint or Cartesian dimension over time.

use std::path::Path;

use clap::ValueEnum;
use plotters::prelude::*;
use robots::{Recording, RobotKind, POSE_COLUMNS};

use crate::robot::load_arm;

use crate::error::{CliError, CliResult};
use crate::plot::{init_font, plot_err, PALETTE};
use crate::robot::robot_err;

/// Which dimensions get a subplot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum Dims {
    /// Joints when the file has them, else the pose.
    Auto,
    /// One subplot per joint.
    Joint,
    /// One subplot per pose column (p_x .. q_w).
    Cartesian,
}

/// What the recorder figure needs from the command line.
#[derive(Debug)]
pub(crate) struct RecorderArgs<'a> {
    pub(crate) file: &'a Path,
    pub(crate) out: &'a Path,
    pub(crate) robot: Option<&'a str>,
    pub(crate) arm: usize,
    pub(crate) dims: Dims,
}

/// Draws the recording `a.file` into `a.out`.
pub(crate) fn draw_recording(a: RecorderArgs<'_>) -> CliResult {
    let mut rec = Recording::read(a.file).map_err(robot_err(a.file))?;
    let Some(cols) = rec.arms.get(a.arm).cloned() else {
        return Err(CliError::input(format!(
            "{}: --arm {}, but the file has {} arm(s)",
            a.file.display(),
            a.arm,
            rec.arms.len()
        )));
    };
    if rec.samples.len() < 2 {
        return Err(CliError::input(format!(
            "{}: fewer than two rows",
            a.file.display()
        )));
    }
    let use_joints = match a.dims {
        Dims::Joint => true,
        Dims::Cartesian => false,
        Dims::Auto => !cols.joint_names.is_empty(),
    };
    // Poses from the file, else by FK of the named or recognised robot;
    // joint subplots need no robot, so without one they are drawn alone.
    let mut has_path = cols.has_pose;
    if !cols.has_pose {
        let arm = match a.robot {
            Some(r) => Some(load_arm(r, None, None, None)?),
            None => RobotKind::ALL
                .into_iter()
                .map(RobotKind::arm)
                .find(|arm| arm.joint_names() == cols.joint_names.as_slice()),
        };
        match arm {
            Some(arm) => {
                rec.compute_arm_poses(a.arm, &arm)
                    .map_err(robot_err(a.file))?;
                has_path = true;
            }
            None if use_joints => {}
            None => {
                return Err(CliError::input(format!(
                    "{}: no pose columns and joints [{}] of no known robot: pass --robot (a built-in name or a URDF file) to draw the pose, or --dims joint",
                    a.file.display(),
                    cols.joint_names.join(", ")
                )))
            }
        }
    }
    let t0 = rec.samples[0].time_ms;
    let time: Vec<f64> = rec
        .samples
        .iter()
        .map(|s| (s.time_ms - t0) / 1000.0)
        .collect();
    let path: Option<Vec<[f64; 7]>> =
        has_path.then(|| rec.samples.iter().map(|s| s.arms[a.arm].pose).collect());
    let gripper: Option<Vec<f64>> = cols.has_gripper.then(|| {
        rec.samples
            .iter()
            .map(|s| s.arms[a.arm].gripper_position)
            .collect()
    });
    let dims: Vec<(String, Vec<f64>)> = if use_joints {
        if cols.joint_names.is_empty() {
            return Err(CliError::input(format!(
                "{}: no joint columns",
                a.file.display()
            )));
        }
        cols.joint_names
            .iter()
            .enumerate()
            .map(|(j, n)| {
                (
                    n.clone(),
                    rec.samples
                        .iter()
                        .map(|s| s.arms[a.arm].joints[j])
                        .collect(),
                )
            })
            .collect()
    } else {
        POSE_COLUMNS
            .iter()
            .enumerate()
            .map(|(k, n)| {
                (
                    n.trim_matches('_').to_string(),
                    rec.samples.iter().map(|s| s.arms[a.arm].pose[k]).collect(),
                )
            })
            .collect()
    };
    draw(
        a.out,
        a.file,
        &time,
        path.as_deref(),
        gripper.as_deref(),
        &dims,
        use_joints,
    )
}

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (lo - pad, hi + pad)
}

fn draw(
    out: &Path,
    file: &Path,
    time: &[f64],
    path: Option<&[[f64; 7]]>,
    gripper: Option<&[f64]>,
    dims: &[(String, Vec<f64>)],
    joints: bool,
) -> CliResult {
    init_font();
    let err = plot_err(out);
    let name = file.file_name().map_or_else(
        || file.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let width = if path.is_some() { 1500 } else { 900 };
    crate::plot::figure(out, (width, 800), |root| {
        root.fill(&WHITE).map_err(&err)?;
        let right = match path {
            Some(path) => {
                let (left, right) = root.split_horizontally(700);
                draw_path(&left, out, &name, path, gripper)?;
                right
            }
            None => {
                let (top, rest) = root.split_vertically(40);
                top.draw(&Text::new(
                    format!("{name}: joints (no pose columns and no known robot: --robot R adds the end-effector path)"),
                    (10, 12),
                    ("sans-serif", 15).into_font(),
                ))
                .map_err(&err)?;
                rest
            }
        };
        draw_dims(&right, out, time, dims, joints)
    })
}

/// Orientation frames drawn along a path.
const FRAMES: usize = 12;

/// The tool's x, y and z axes (red, green, blue) at `FRAMES` poses evenly
/// spaced along `poses`, each axis `length` long, as segments in the
/// figure's axes (x, z up, y); none where a quaternion is not a rotation.
fn frames(poses: &[[f64; 7]], length: f64) -> Vec<PathElement<(f64, f64, f64)>> {
    let colours = [
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(31, 119, 180),
    ];
    let n = poses.len();
    let mut out = Vec::new();
    for k in 0..FRAMES {
        let p = &poses[k * (n - 1) / (FRAMES - 1).max(1)];
        let Ok(q) = cnmp_core::Quat::new([p[3], p[4], p[5], p[6]]) else {
            continue;
        };
        for (axis, colour) in colours.iter().enumerate() {
            let mut e = [0.0; 3];
            e[axis] = length;
            let d = q.rotate(e);
            out.push(PathElement::new(
                vec![(p[0], p[2], p[1]), (p[0] + d[0], p[2] + d[2], p[1] + d[1])],
                colour.stroke_width(2),
            ));
        }
    }
    out
}

/// The 3D end-effector path, each segment coloured by the gripper
/// aperture, with orientation frames along it.
fn draw_path(
    left: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    out: &Path,
    name: &str,
    poses: &[[f64; 7]],
    gripper: Option<&[f64]>,
) -> CliResult {
    let err = plot_err(out);
    let path: Vec<(f64, f64, f64)> = poses.iter().map(|p| (p[0], p[1], p[2])).collect();
    {
        // The 3D path, each segment coloured by the gripper aperture.
        let (xr, yr, zr) = (
            range(path.iter().map(|p| p.0)),
            range(path.iter().map(|p| p.1)),
            range(path.iter().map(|p| p.2)),
        );
        let mut chart = ChartBuilder::on(left)
            .caption(format!("{name}: end effector (m)"), ("sans-serif", 20))
            .margin(20)
            .build_cartesian_3d(xr.0..xr.1, zr.0..zr.1, yr.0..yr.1)
            .map_err(&err)?;
        chart.with_projection(|mut p| {
            p.pitch = 0.5;
            p.yaw = 0.7;
            p.scale = 0.85;
            p.into_matrix()
        });
        chart
            .configure_axes()
            .x_labels(5)
            .y_labels(5)
            .z_labels(5)
            .draw()
            .map_err(&err)?;
        let (g0, g1) = gripper.map_or((0.0, 1.0), |g| {
            let (lo, hi) = g
                .iter()
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(*v), b.max(*v))
                });
            if lo.is_finite() && hi > lo {
                (lo, hi)
            } else {
                (lo.min(0.0), lo.max(0.0) + 1.0)
            }
        });
        let colour = |i: usize| -> RGBColor {
            match gripper {
                Some(g) if g[i].is_finite() => ViridisRGB::get_color_normalized(g[i], g0, g1),
                _ => PALETTE[0],
            }
        };
        // Plotters' 3D axes are (x, y-up, z): show base z as "up".
        chart
            .draw_series(path.windows(2).enumerate().map(|(i, w)| {
                PathElement::new(
                    vec![(w[0].0, w[0].2, w[0].1), (w[1].0, w[1].2, w[1].1)],
                    colour(i).stroke_width(3),
                )
            }))
            .map_err(&err)?;
        chart
            .draw_series([0, path.len() - 1].map(|i| {
                let p = path[i];
                Circle::new((p.0, p.2, p.1), 5, colour(i).filled())
            }))
            .map_err(&err)?;
        let span = [xr, yr, zr].iter().map(|r| r.1 - r.0).fold(0.0, f64::max);
        chart
            .draw_series(frames(poses, 0.08 * span))
            .map_err(&err)?;
        let varies = gripper.is_some_and(|g| g.iter().any(|v| v.is_finite() && *v != g[0]));
        let legend = match gripper {
            Some(_) if varies => format!(
                "colour: gripper aperture {g0:.3} (dark) .. {g1:.3} (yellow); axes x, z (up), y; tool frames x red, y green, z blue"
            ),
            Some(g) => format!("gripper constant at {:.3}; axes x, z (up), y; tool frames x red, y green, z blue", g[0]),
            None => "no gripper column; axes x, z (up), y; tool frames x red, y green, z blue".to_string(),
        };
        left.draw(&Text::new(
            legend,
            (20, left.dim_in_pixel().1 as i32 - 30),
            ("sans-serif", 15).into_font(),
        ))
        .map_err(&err)?;
    }
    Ok(())
}

/// One subplot per dimension over time.
fn draw_dims(
    right: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    out: &Path,
    time: &[f64],
    dims: &[(String, Vec<f64>)],
    joints: bool,
) -> CliResult {
    let err = plot_err(out);
    {
        let n = dims.len().max(1);
        let cols = if n > 4 { 2 } else { 1 };
        let rows = n.div_ceil(cols);
        let areas = right.split_evenly((rows, cols));
        let tr = range(time.iter().copied());
        for (k, ((label, values), area)) in dims.iter().zip(areas).enumerate() {
            let vr = range(values.iter().copied());
            let mut c = ChartBuilder::on(&area)
                .caption(
                    format!("{label}{}", if joints { " (rad)" } else { "" }),
                    ("sans-serif", 14),
                )
                .margin(6)
                .x_label_area_size(22)
                .y_label_area_size(48)
                .build_cartesian_2d(tr.0..tr.1, vr.0..vr.1)
                .map_err(&err)?;
            c.configure_mesh()
                .x_labels(5)
                .y_labels(4)
                .x_desc("s")
                .label_style(("sans-serif", 11))
                .draw()
                .map_err(&err)?;
            let colour = PALETTE[k % PALETTE.len()];
            c.draw_series(LineSeries::new(
                time.iter().copied().zip(values.iter().copied()),
                colour.stroke_width(2),
            ))
            .map_err(&err)?;
        }
    }
    Ok(())
}
