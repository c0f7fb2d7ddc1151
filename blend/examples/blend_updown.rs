//! Blends the `updown` skills: from an ascending demo at t = 0 to a
//! descending one at t = 1, and compares with the plain CNMP conditioned on
//! both points at once.
//!
//! `cargo run -p blend --example blend_updown -- MODEL.cnmp` with a model
//! trained on `updown` (`cnmp train --dataset updown --out MODEL.cnmp`);
//! without an argument an untrained network stands in, so the numbers only
//! show the shape of the output.

use blend::{phases, BlendConfig, Blender, ScheduleKind};
use cnmp_core::{Cnmp, CnmpConfig, Observation, Variant};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = match std::env::args().nth(1) {
        Some(path) => Cnmp::load(path)?,
        None => {
            eprintln!("no model given: using an untrained network");
            let config = CnmpConfig {
                variant: Variant::Both,
                d_tp: 1,
                d_y: 1,
                ..Default::default()
            };
            Cnmp::new(config, 1)?
        }
    };
    let conditions = [
        Observation::new(0.0, [1.0], [-0.05]),
        Observation::new(1.0, [2.0], [0.05]),
    ];
    let times = phases(200)?;
    for name in ["linear", "sigmoid:10", "step:0.5", "log", "minjerk"] {
        let schedule: ScheduleKind = name.parse()?;
        let r =
            Blender::new(schedule, BlendConfig::default())?.blend(&model, &conditions, &times)?;
        let tr = &r.transitions[0];
        println!(
            "{name:>10}: condition errors {:.4?} (baseline {:.4?}), max step {:.4?} (baseline {:.4?}); \
             path from t={:.3} to t={:.3}, distance {:.4}",
            r.metrics.blend.condition_errors,
            r.metrics.baseline.condition_errors,
            r.metrics.blend.max_step,
            r.metrics.baseline.max_step,
            tr.start.t,
            tr.end.t,
            tr.distance,
        );
    }
    Ok(())
}
