//! Query phases: the evenly spaced grid every front end and crate predicts
//! a trajectory on.

use crate::error::{Error, Result};

/// Evenly spaced phases from 0 to 1, `steps` of them (at least 2).
///
/// ```
/// assert_eq!(cnmp_core::phases(3)?, vec![0.0, 0.5, 1.0]);
/// assert!(cnmp_core::phases(1).is_err());
/// # Ok::<(), cnmp_core::Error>(())
/// ```
pub fn phases(steps: usize) -> Result<Vec<f64>> {
    if steps < 2 {
        return Err(Error::InvalidConfig {
            name: "steps",
            reason: format!("at least 2 phases are needed, got {steps}"),
        });
    }
    Ok((0..steps).map(|i| i as f64 / (steps - 1) as f64).collect())
}
