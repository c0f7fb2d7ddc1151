//! The text form of a condition, `t=PHASE;tp=A,B,...;y=V1,V2,...` (blend's
//! `--cond`), read in two stages: the text alone ([`ConditionSpec`], its
//! `FromStr`), then against a model ([`ConditionSpec::resolve`]: the
//! number of task parameters and values, and skill names for `tp`).

use std::str::FromStr;

use crate::batch::{check_phase, Observation};
use crate::error::{Error, Result};
use crate::meta::ModelInfo;
use crate::parse::{count_mismatch, parse_numbers, short};

/// A condition as written, before a model checks it: the phase (in
/// [0, 1]), the task parameters' text (numbers or a skill's name, `None`
/// when not given) and the values.
///
/// ```
/// let c: cnmp_core::ConditionSpec = "t=0.5; tp=up; y=1,2".parse()?;
/// assert_eq!((c.t, c.tp.as_deref(), c.y.as_slice()), (0.5, Some("up"), &[1.0, 2.0][..]));
/// let e = "t=2;y=1".parse::<cnmp_core::ConditionSpec>().unwrap_err();
/// assert_eq!(e.to_string(), "condition: phase t=2 is outside [0, 1]");
/// # Ok::<(), cnmp_core::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ConditionSpec {
    /// Phase in [0, 1].
    pub t: f64,
    /// The `tp=` text, trimmed: numbers `a,b,...` or a skill's name.
    pub tp: Option<String>,
    /// The values, one per output dimension.
    pub y: Vec<f64>,
}

impl ConditionSpec {
    /// Parses `t=..;tp=..;y=..`; `what` names the input in errors (the
    /// CLI passes `--cond N`), which are one line each.
    pub fn parse_named(s: &str, what: &str) -> Result<ConditionSpec> {
        let err = |reason: String| Error::Parse(format!("{what}: {reason}"));
        let (mut t, mut tp, mut y) = (None, None, None);
        for part in s.split(';').map(str::trim).filter(|p| !p.is_empty()) {
            let (key, value) = part.split_once('=').ok_or_else(|| {
                err(format!(
                    "`{}` is not `key=value` (expected t=PHASE;tp=A,..;y=V1,..)",
                    short(part)
                ))
            })?;
            let (key, value) = (key.trim(), value.trim());
            let slot = match key {
                "t" => &mut t,
                "tp" => &mut tp,
                "y" => &mut y,
                _ => {
                    return Err(err(format!(
                        "unknown key `{}` (expected t, tp and y)",
                        short(key)
                    )))
                }
            };
            if slot.is_some() {
                return Err(err(format!("`{key}` is given twice")));
            }
            *slot = Some(value);
        }
        let t = t.ok_or_else(|| err("`t=PHASE` is missing".into()))?;
        let tv = parse_numbers(t, &format!("{what} t"))?;
        if tv.len() != 1 {
            return Err(err(format!("t needs exactly one number, got {}", tv.len())));
        }
        let t = tv[0];
        check_phase(t).map_err(|e| err(e.to_string()))?;
        let y = y.ok_or_else(|| err("`y=V1,...` is missing".into()))?;
        let y = parse_numbers(y, &format!("{what} y"))?;
        Ok(ConditionSpec {
            t,
            tp: tp.map(str::to_string),
            y,
        })
    }

    /// The observation this condition gives the model of `info` (its
    /// [`Cnmp::info`](crate::Cnmp::info)): `tp` is a skill of the model (by
    /// name) or its numbers, and the counts must match the model's task
    /// parameters and values (errors name them).
    pub fn resolve(&self, info: &ModelInfo, what: &str) -> Result<Observation> {
        let err = |reason: String| Error::Parse(format!("{what}: {reason}"));
        // The names are one per task parameter and value ([`Cnmp::with_info`](crate::Cnmp::with_info)).
        let d_tp = info.tp_names.len();
        let tp = match &self.tp {
            None if d_tp == 0 => Vec::new(),
            None => {
                return Err(err(format!(
                    "`tp=...` is missing (the model has {d_tp} task parameters: {})",
                    info.tp_names.join(", ")
                )))
            }
            Some(v) => resolve_tp(info, v, &format!("{what} tp"))?,
        };
        if let Some(m) = count_mismatch(tp.len(), "task parameters", &info.tp_names) {
            return Err(err(m));
        }
        if let Some(m) = count_mismatch(self.y.len(), "values", &info.value_names) {
            return Err(err(m));
        }
        Ok(Observation::new(self.t, tp, self.y.clone()))
    }
}

/// Task parameters as written: the name of one of the model's skills
/// (`up`) or numbers (`1` or `0,1,0`); `what` names the input in errors,
/// which list the skills when the text is neither. The count is the
/// caller's to check against the model ([`count_mismatch`]).
///
/// ```
/// let mut info = cnmp_core::ModelInfo::default();
/// info.skills.push(cnmp_core::Skill { name: "up".into(), tp: vec![1.0] });
/// assert_eq!(cnmp_core::resolve_tp(&info, "up", "--tp")?, [1.0]);
/// assert_eq!(cnmp_core::resolve_tp(&info, " 2 ", "--tp")?, [2.0]);
/// let e = cnmp_core::resolve_tp(&info, "down", "--tp").unwrap_err();
/// assert_eq!(e.to_string(), "--tp: entry 1 `down` is not a number (or a skill: up)");
/// # Ok::<(), cnmp_core::Error>(())
/// ```
pub fn resolve_tp(info: &ModelInfo, text: &str, what: &str) -> Result<Vec<f64>> {
    let text = text.trim();
    if let Some(skill) = info.skill(text) {
        return Ok(skill.tp.clone());
    }
    parse_numbers(text, what).map_err(|e| {
        let skills: Vec<&str> = info.skills.iter().map(|s| s.name.as_str()).collect();
        if skills.is_empty() {
            e
        } else {
            Error::Parse(format!("{e} (or a skill: {})", skills.join(", ")))
        }
    })
}

impl FromStr for ConditionSpec {
    type Err = Error;

    /// `t=PHASE;tp=A,..;y=V1,..`, errors naming it `condition`.
    fn from_str(s: &str) -> Result<Self> {
        ConditionSpec::parse_named(s, "condition")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_in_any_order_with_spaces() {
        let c: ConditionSpec = " y = 1 , 2 ; t=1 ;tp= 3".parse().unwrap();
        assert_eq!(c.t, 1.0);
        assert_eq!(c.tp.as_deref(), Some("3"));
        assert_eq!(c.y, [1.0, 2.0]);
        let c: ConditionSpec = "t=0;y=".parse().unwrap();
        assert_eq!((c.tp, c.y.len()), (None, 0));
    }

    #[test]
    fn each_mistake_is_one_line_naming_the_input() {
        for (bad, needle) in [
            ("", "`t=PHASE` is missing"),
            ("t=0", "`y=V1,...` is missing"),
            ("t=0;y=1;t=1", "`t` is given twice"),
            ("t=0;x=1;y=1", "unknown key `x`"),
            ("t=0;junk;y=1", "`junk` is not `key=value`"),
            ("t=;y=1", "t needs exactly one number, got 0"),
            ("t=0,1;y=1", "t needs exactly one number, got 2"),
            ("t=-0.1;y=1", "outside [0, 1]"),
            ("t=nan;y=1", "not finite"),
            ("t=0;y=1,x", "--cond 3 y: entry 2 `x` is not a number"),
            ("t=0;y=1e300", "beyond"),
        ] {
            let e = ConditionSpec::parse_named(bad, "--cond 3")
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("--cond 3"), "{bad}: {e}");
            assert!(e.contains(needle), "{bad}: `{needle}` not in {e}");
            assert_eq!(e.lines().count(), 1, "{bad}: {e}");
        }
        let long = format!("t=0;{};y=1", "\n\u{7}x".repeat(100));
        let e = long.parse::<ConditionSpec>().unwrap_err().to_string();
        assert!(e.len() < 200 && e.lines().count() == 1, "{e}");
    }
}
