//! How large a number may be, and how messages write one: used by every
//! other module's errors, so it depends on none of them.

/// The largest magnitude a number on the command line (or any list these
/// parsers read) may have: beyond it the network's arithmetic overflows.
pub const MAX_MAGNITUDE: f64 = 1e100;

/// A number as messages write it: plainly when that is short (`0.25`,
/// `1000`), in exponent form when it is not (`1e300`, `1e-300`), so that a
/// refusal of a hostile value stays one readable line.
///
/// ```
/// assert_eq!(cnmp_core::short_number(0.25), "0.25");
/// assert_eq!(cnmp_core::short_number(1e300), "1e300");
/// assert_eq!(cnmp_core::short_number(-1e-300), "-1e-300");
/// ```
pub fn short_number(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e9).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}
