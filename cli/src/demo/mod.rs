//! `cnmp demo`: the main job on built-in data. Trains on `updown` and
//! `three-skills`, writes predictions, the thesis tables and figures.

mod blend;
mod lasa;
mod page;
mod plan;
mod pushed;
mod task_space;
mod training;
mod two_arms;

use std::path::PathBuf;

use cnmp_train::TrainConfig;
use serde_json::{json, Value};

use crate::error::{io_err, CliResult};

/// Run the main job on built-in data: train, predict, evaluate, draw.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Folder for every file the demo writes.
    #[arg(long, default_value = "demo-out")]
    out: PathBuf,
    /// Training seconds per built-in dataset.
    #[arg(long, default_value_t = 40.0)]
    time_budget: f64,
    /// Seed of every training run.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A folder of LASA-style shape folders: the first shape is drawn with demo 0 held out (skipped when the folder does not exist).
    #[arg(long, default_value = "data/lasa")]
    lasa: PathBuf,
    /// Training seconds of the LASA fold.
    #[arg(long, default_value_t = 10.0)]
    lasa_time_budget: f64,
    /// A folder of pose skills (position and quaternion of Baxter's left gripper, as data/baxter-boxes): trained, planned from the box's start to its goal, turned into joints and drawn in 3-D (skipped when the folder does not exist).
    #[arg(long, default_value = "data/baxter-boxes")]
    boxes: PathBuf,
    /// Training seconds of the pose skills.
    #[arg(long, default_value_t = 20.0)]
    boxes_time_budget: f64,
    /// No progress bars.
    #[arg(long, short)]
    quiet: bool,
}

pub(crate) fn run(a: Args) -> CliResult {
    let started = std::time::SystemTime::now();
    std::fs::create_dir_all(&a.out).map_err(io_err(&a.out))?;
    // The folder must take files before minutes of training go into it.
    cnmp_core::check_writable(&a.out.join("summary.json"))?;
    let (updown_model, _, updown) = training::one_dataset("updown", &a)?;
    let (_, _, three) = training::one_dataset("three-skills", &a)?;
    let (arms_model, _, arms) = training::one_dataset("two-arms", &a)?;
    eprintln!("demo: blending up and down");
    let blend = blend::demo(&updown_model, &a.out)?;
    eprintln!("demo: concatenating up and down");
    let plan = plan::demo(&updown_model, &a.out)?;
    eprintln!("demo: planning the two-arm example");
    let arms_plan = two_arms::two_arms_demo(&arms_model, &a.out)?;
    // The reach needs a few seconds (a UR10's six joints, eight demos).
    let (reach_model, _, reach) = training::one_dataset_for("reach", &a, a.time_budget.min(10.0))?;
    eprintln!("demo: a pushed reach on the simulated UR10, closed and open loop");
    let pushed = pushed::demo(&reach_model, &a.out)?;
    let lasa = if a.lasa.is_dir() {
        eprintln!(
            "demo: LASA from {} ({} s of training)",
            a.lasa.display(),
            a.lasa_time_budget
        );
        let config = cnmp_bench::lasa::BenchConfig {
            train: TrainConfig {
                seed: a.seed,
                checkpoint: None,
                ..crate::train::default_config()
            },
            folds: cnmp_bench::FoldConfig {
                time_budget_per_fold: Some(a.lasa_time_budget),
                ..Default::default()
            },
            ..Default::default()
        };
        lasa::demo(&a.lasa, 0, &config, &a.out)?
    } else {
        eprintln!(
            "demo: no LASA figure ({} is not a folder; give --lasa DIR)",
            a.lasa.display()
        );
        Value::Null
    };
    let boxes = if a.boxes.is_dir() {
        eprintln!(
            "demo: task space from {} ({} s of training)",
            a.boxes.display(),
            a.boxes_time_budget
        );
        task_space::demo(&a.boxes, &a)?
    } else {
        eprintln!(
            "demo: no task-space figure ({} is not a folder; give --boxes DIR)",
            a.boxes.display()
        );
        Value::Null
    };
    let summary = json!({
        "lasa": lasa,
        "baxter-boxes": boxes,
        "updown": updown,
        "three-skills": three,
        "two-arms": arms,
        "blend": blend,
        "plan": plan,
        "two-arms-plan": arms_plan,
        "reach": reach,
        "pushed-run": pushed,
    });
    let path = a.out.join("summary.json");
    cnmp_core::write_atomic(
        &path,
        serde_json::to_string_pretty(&summary)
            .expect("json")
            .as_bytes(),
    )?;
    // The page shows the figures of this run only, not those an earlier
    // run left in the folder.
    let drawn = |f: &str| {
        std::fs::metadata(a.out.join(f))
            .and_then(|m| m.modified())
            .is_ok_and(|t| t >= started)
    };
    let index = a.out.join("index.html");
    cnmp_core::write_atomic(&index, page::page(&summary, &drawn).as_bytes())?;
    println!(
        "demo: wrote {} (open {} in a browser)",
        a.out.display(),
        index.display()
    );
    Ok(())
}

/// An untrained network shaped like a model of `updown` (skills `up`, tp 1,
/// and `down`, tp 2), for the demo parts' tests.
#[cfg(test)]
pub(crate) fn untrained_updown(seed: u64) -> cnmp_core::Cnmp {
    use cnmp_core::{CnmpConfig, ModelInfo, Skill};
    let config = CnmpConfig {
        d_tp: 1,
        d_y: 1,
        encoder_hidden: vec![16],
        representation: 16,
        decoder_hidden: vec![16],
        ..Default::default()
    };
    let skill = |name: &str, tp: f64| Skill {
        name: name.into(),
        tp: vec![tp],
    };
    let info = ModelInfo {
        value_names: vec!["y".into()],
        tp_names: vec!["tp".into()],
        skills: vec![skill("up", 1.0), skill("down", 2.0)],
        ..Default::default()
    };
    cnmp_core::Cnmp::new(config, seed)
        .and_then(|m| m.with_info(info))
        .expect("a valid network")
}
