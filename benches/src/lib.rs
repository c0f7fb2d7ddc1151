//! # cnmp-benches
//!
//! Settings and fixtures shared by the criterion benchmarks of the toolkit.
//! Run them with `cargo bench -p cnmp-benches`; results land in
//! `target/criterion/<group>/<id>/`. The groups `train_step/thesis` and
//! `predict/trajectory_200` are the ones compared with the PyTorch
//! reference (`cnmp_torch.py bench`) in `docs/RESULTS.md`.
//!
//! ```
//! let (model, data) = cnmp_benches::updown_model();
//! assert_eq!(model.config().d_y, data.d_y());
//! ```

use std::time::Duration;

use cnmp_core::{Cnmp, CnmpConfig};
use cnmp_train::Dataset;

/// Measurement time of every benchmark (short: the machine has 2 cores).
pub const MEASUREMENT: Duration = Duration::from_secs(4);

/// Warm-up time of every benchmark.
pub const WARM_UP: Duration = Duration::from_secs(1);

/// A thesis-sized network (128-wide, 3 layers each side) for the built-in
/// `updown` set, as the reference benchmark builds it (d_x = 2, d_y = 1).
pub fn updown_model() -> (Cnmp, Dataset) {
    let data = Dataset::builtin("updown").expect("built-in dataset");
    let config = CnmpConfig {
        d_tp: data.d_tp(),
        d_y: data.d_y(),
        ..Default::default()
    };
    (Cnmp::new(config, 0).expect("valid config"), data)
}
