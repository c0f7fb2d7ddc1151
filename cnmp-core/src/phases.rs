//! Query phases: the evenly spaced grid every front end and crate predicts
//! a trajectory on.

use crate::error::{Error, Result};

/// The most phases [`phases`] gives: a million rows, each a prediction held
/// in memory (a model of 7 values: about 200 MB of means and stds).
pub const MAX_PHASES: usize = 1_000_000;

/// Evenly spaced phases from 0 to 1, `steps` of them (2 to [`MAX_PHASES`]).
///
/// ```
/// assert_eq!(cnmp_core::phases(3)?, vec![0.0, 0.5, 1.0]);
/// assert!(cnmp_core::phases(1).is_err());
/// assert!(cnmp_core::phases(cnmp_core::MAX_PHASES + 1).is_err());
/// # Ok::<(), cnmp_core::Error>(())
/// ```
pub fn phases(steps: usize) -> Result<Vec<f64>> {
    if !(2..=MAX_PHASES).contains(&steps) {
        return Err(Error::InvalidConfig {
            name: "steps",
            reason: format!(
                "{steps} phases is outside 2..={MAX_PHASES} (each is a prediction held in memory)"
            ),
        });
    }
    Ok((0..steps).map(|i| i as f64 / (steps - 1) as f64).collect())
}
