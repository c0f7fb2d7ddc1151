//! Text forms of the core's values: number lists and skills (`NAME=a,b`),
//! read the same way by every front end.

use std::str::FromStr;

use crate::error::{Error, Result};
use crate::meta::Skill;

use crate::number::MAX_MAGNITUDE;

/// What is wrong when `found` numbers are given where the model has one per
/// name of `names`, in the words every front end uses (it puts the flag or
/// argument in front); `None` when the counts agree.
///
/// ```
/// let names = ["x".to_string(), "y".to_string()];
/// assert_eq!(cnmp_core::count_mismatch(2, "values", &names), None);
/// assert_eq!(
///     cnmp_core::count_mismatch(1, "values", &names).unwrap(),
///     "1 values given, the model has 2 (x, y)"
/// );
/// ```
pub fn count_mismatch(found: usize, noun: &str, names: &[String]) -> Option<String> {
    (found != names.len()).then(|| {
        format!(
            "{found} {noun} given, the model has {} ({})",
            names.len(),
            names.join(", ")
        )
    })
}

/// Parses `a,b,c` into finite numbers (an empty string is an empty list);
/// `what` names the input in errors, which say which entry is wrong.
///
/// ```
/// assert_eq!(cnmp_core::parse_numbers("1, 2.5", "--tp").unwrap(), [1.0, 2.5]);
/// let e = cnmp_core::parse_numbers("1,x", "--tp").unwrap_err();
/// assert_eq!(e.to_string(), "--tp: entry 2 `x` is not a number");
/// ```
pub fn parse_numbers(s: &str, what: &str) -> Result<Vec<f64>> {
    let s = s.trim();
    if s.is_empty() {
        return Ok(Vec::new());
    }
    s.split(',')
        .enumerate()
        .map(|(i, x)| {
            let x = x.trim();
            let v: f64 = x.parse().map_err(|_| {
                Error::Parse(format!(
                    "{what}: entry {} `{}` is not a number",
                    i + 1,
                    short(x)
                ))
            })?;
            if v.is_finite() && v.abs() > MAX_MAGNITUDE {
                Err(Error::Parse(format!(
                    "{what}: entry {} `{}` is beyond +-1e100 (the network's arithmetic overflows)",
                    i + 1,
                    short(x)
                )))
            } else if v.is_finite() {
                Ok(v)
            } else {
                Err(Error::Parse(format!(
                    "{what}: entry {} `{}` is not finite",
                    i + 1,
                    short(x)
                )))
            }
        })
        .collect()
}

/// At most 40 characters of `s`, control characters escaped, so an error
/// that quotes what was typed stays one short line.
pub(crate) fn short(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars().take(40) {
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    if s.chars().count() > 40 {
        out.push_str("...");
    }
    out
}

impl FromStr for Skill {
    type Err = Error;

    /// `NAME=a,b,...`: a skill's name and its task parameters.
    ///
    /// ```
    /// let s: cnmp_core::Skill = "line=1,0,0".parse().unwrap();
    /// assert_eq!((s.name.as_str(), s.tp.as_slice()), ("line", &[1.0, 0.0, 0.0][..]));
    /// ```
    fn from_str(s: &str) -> Result<Self> {
        let (name, tp) = s.split_once('=').ok_or_else(|| {
            Error::Parse(format!(
                "skill `{}`: expected NAME=TP, for example up=1 or line=1,0,0",
                short(s)
            ))
        })?;
        let name = name.trim();
        if name.is_empty() {
            return Err(Error::Parse(format!(
                "skill `{}`: the name is empty",
                short(s)
            )));
        }
        let tp = parse_numbers(tp, &format!("skill {}", short(name)))?;
        Ok(Skill {
            name: name.to_string(),
            tp,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_name_the_bad_entry() {
        assert_eq!(parse_numbers("", "x").unwrap(), Vec::<f64>::new());
        assert_eq!(parse_numbers(" 1 ,-2e3", "x").unwrap(), [1.0, -2000.0]);
        let e = parse_numbers("1,,2", "--obs").unwrap_err().to_string();
        assert_eq!(e, "--obs: entry 2 `` is not a number");
        let e = parse_numbers("1,inf", "--obs").unwrap_err().to_string();
        assert_eq!(e, "--obs: entry 2 `inf` is not finite");
        let e = parse_numbers("1\n2,3", "--obs").unwrap_err().to_string();
        assert_eq!(e, "--obs: entry 1 `1\\n2` is not a number");
        let e = parse_numbers(&"x".repeat(1000), "--obs")
            .unwrap_err()
            .to_string();
        assert!(e.len() < 100, "{e}");
    }

    #[test]
    fn skills_parse() {
        let s: Skill = "line=1,0,0".parse().unwrap();
        assert_eq!(s.name, "line");
        assert_eq!(s.tp, [1.0, 0.0, 0.0]);
        for bad in ["line", "=1", "a=x", "a=1,nan"] {
            assert!(bad.parse::<Skill>().is_err(), "{bad}");
        }
    }
}
