//! Trains a CNMP on the built-in `updown` set for a few seconds and prints
//! the thesis table.
//!
//! `cargo run --release -p cnmp-train --example train_updown`

use cnmp_train::{train, Dataset, TrainConfig};

fn main() -> cnmp_train::Result<()> {
    let data = Dataset::builtin("updown")?;
    let config = TrainConfig {
        time_budget: Some(5.0),
        ..TrainConfig::default()
    };
    let report = train(&data, &config, &mut |p| {
        println!(
            "step {:>7}  loss {:>8.4}  validation MSE {:.3e}",
            p.step,
            p.loss,
            p.report.selection_mse()
        );
    })?;
    println!("{} steps in {:.1} s", report.steps, report.seconds);
    for (kind, groups) in [
        ("demonstrated", &report.report.demonstrated),
        ("interpolated", &report.report.interpolated),
    ] {
        for g in groups {
            println!(
                "{kind:<13} tp {:<4} MSE {:.3e}  MAE {:.3e}",
                g.tp, g.metrics.mse, g.metrics.mae
            );
        }
    }
    Ok(())
}
