//! The results of a run as the front ends give them: the JSON summary
//! (`cnmp bench lasa --json`, `cnmp bench few-demos --json` and the dict
//! `cnmp.bench.lasa` / `cnmp.bench.few_demos` return in Python are this one
//! value) and each fold's progress line ([`fmt::Display`] of a fold).

use std::fmt;

use serde_json::{json, Map, Value};

use crate::few_demos::{self, FewConfig, FewFold, FewSummary};
use crate::lasa::{self, FoldResult, Summary, PROTOCOLS};

/// The JSON summary of a LASA run: the overall means (per protocol, the
/// model alone, ProMP, coverage, ratios, smoothness, via-point errors,
/// the number of folds), `per_shape` (the same per shape named in
/// `shapes`, in that order), `per_fold` (each fold's scores, in the order
/// of `results`), `steps_per_fold` and `seconds_per_fold`.
pub fn lasa_json(shapes: &[String], results: &[FoldResult]) -> Value {
    let mut per_shape = Map::new();
    for name in shapes {
        let sum = lasa::summarise(results.iter().filter(|r| &r.shape == name));
        per_shape.insert(name.clone(), summary_json(&sum, false));
    }
    let mut v = summary_json(&lasa::summarise(results), true);
    if let Some(o) = v.as_object_mut() {
        o.insert("per_shape".into(), Value::Object(per_shape));
        o.insert(
            "per_fold".into(),
            Value::Array(results.iter().map(lasa_fold_json).collect()),
        );
        o.insert(
            "steps_per_fold".into(),
            json!(mean(results.iter().map(|r| r.steps as f64))),
        );
        o.insert(
            "seconds_per_fold".into(),
            json!(mean(results.iter().map(|r| r.seconds))),
        );
    }
    v
}

/// The JSON summary of a few-demos run: the overall summary, `per_set`
/// (per set named in `sets`, in that order), `per_fold` (every fold),
/// the `margin` and `pass_through` of `config`, and `seconds_per_fold`.
pub fn few_demos_json(sets: &[String], results: &[FewFold], config: &FewConfig) -> Value {
    let per_set: Map<String, Value> = sets
        .iter()
        .map(|name| {
            let sum = few_demos::summarise(results.iter().filter(|r| &r.set == name));
            (name.clone(), few_summary_json(&sum))
        })
        .collect();
    let mut v = few_summary_json(&few_demos::summarise(results));
    if let Some(o) = v.as_object_mut() {
        o.insert("per_set".into(), Value::Object(per_set));
        o.insert(
            "per_fold".into(),
            Value::Array(results.iter().map(fold_json).collect()),
        );
        o.insert("margin".into(), json!(config.margin));
        o.insert(
            "pass_through".into(),
            json!(config.pass_through.to_string()),
        );
        o.insert(
            "seconds_per_fold".into(),
            json!(mean(results.iter().map(|r| r.seconds))),
        );
    }
    v
}

/// The mean of `values` (0 for none).
fn mean(values: impl ExactSizeIterator<Item = f64>) -> f64 {
    let n = values.len().max(1) as f64;
    values.sum::<f64>() / n
}

/// `{"start": .., "start_mid": .., "three": ..}` of one value per protocol.
fn per_protocol(values: &[f64]) -> Value {
    Value::Object(
        PROTOCOLS
            .iter()
            .zip(values)
            .map(|(p, v)| (p.name.to_string(), json!(v)))
            .collect(),
    )
}

fn summary_json(s: &Summary, overall: bool) -> Value {
    let mut o = Map::new();
    for (p, r) in PROTOCOLS.iter().zip(&s.rmse) {
        o.insert(p.name.into(), json!(r));
    }
    o.insert("mean_demo".into(), json!(s.mean_demo));
    o.insert("via_error_max".into(), json!(s.via_error_max));
    let mut raw = Map::new();
    for (p, r) in PROTOCOLS.iter().zip(&s.raw_rmse) {
        raw.insert(p.name.into(), json!(r));
    }
    raw.insert("via_error_max".into(), json!(s.raw_via_error_max));
    o.insert("model_alone".into(), Value::Object(raw));
    o.insert("promp".into(), per_protocol(&s.promp));
    o.insert("coverage_2std".into(), per_protocol(&s.coverage_2std));
    o.insert("ratio_to_promp".into(), per_protocol(&s.ratio_to_promp));
    let mut smooth = Map::new();
    for (p, m) in PROTOCOLS.iter().zip(&s.smoothness_max) {
        smooth.insert(p.name.into(), json!(m));
    }
    o.insert("smoothness_max".into(), Value::Object(smooth));
    if overall {
        o.insert("via_error_mean".into(), json!(s.via_error_mean));
        o.insert("folds".into(), json!(s.folds));
    }
    Value::Object(o)
}

/// One LASA fold: `shape`, `held_out`, the RMSE per protocol, the largest
/// via-point error, the same for the model alone, the ProMP's RMSEs, the
/// 2-std coverage, the mean demo's RMSE, the steps and seconds trained.
fn lasa_fold_json(f: &FoldResult) -> Value {
    let rmse = |s: &[lasa::ProtocolScore]| -> Vec<f64> { s.iter().map(|s| s.rmse).collect() };
    let mut o = Map::new();
    o.insert("shape".into(), json!(f.shape));
    o.insert("held_out".into(), json!(f.held_out));
    for (p, s) in PROTOCOLS.iter().zip(&f.scores) {
        o.insert(p.name.into(), json!(s.rmse));
    }
    o.insert("via_error_max".into(), json!(via_max(&f.scores)));
    let mut raw = Map::new();
    for (p, s) in PROTOCOLS.iter().zip(&f.raw) {
        raw.insert(p.name.into(), json!(s.rmse));
    }
    raw.insert("via_error_max".into(), json!(via_max(&f.raw)));
    o.insert("model_alone".into(), Value::Object(raw));
    o.insert("promp".into(), per_protocol(&rmse(&f.promp)));
    let coverage: Vec<f64> = f.scores.iter().map(|s| s.coverage_2std).collect();
    o.insert("coverage_2std".into(), per_protocol(&coverage));
    o.insert("mean_demo".into(), json!(f.mean_demo));
    o.insert("steps".into(), json!(f.steps));
    o.insert("seconds".into(), json!(f.seconds));
    Value::Object(o)
}

fn few_summary_json(s: &FewSummary) -> Value {
    json!({
        "folds": s.folds,
        "cnmp": s.rmse,
        "model_alone": s.raw_rmse,
        "mean_demo": s.mean_demo,
        "promp": s.promp,
        "start_error_max": s.start_error_max,
        "model_alone_start_error_max": s.raw_start_error_max,
        "promp_start_error_max": s.promp_start_error_max,
        "worst_ratio_to_mean_demo": s.worst_ratio_to_mean_demo,
        "worst_ratio_to_promp": s.worst_ratio_to_promp,
        "folds_beating_both": s.folds_beating_both,
        "target_met": s.target_met,
    })
}

fn fold_json(f: &FewFold) -> Value {
    let mut o = Map::new();
    o.insert("set".into(), json!(f.set));
    o.insert("held_out".into(), json!(f.held_out));
    o.insert("cnmp".into(), json!(f.rmse));
    o.insert("start_error".into(), json!(f.start_error));
    o.insert("pass_through".into(), json!(f.length));
    o.insert("model_alone".into(), json!(f.raw_rmse));
    o.insert("model_alone_start_error".into(), json!(f.raw_start_error));
    o.insert("mean_demo".into(), json!(f.mean_demo));
    o.insert("promp".into(), json!(f.promp));
    o.insert("promp_start_error".into(), json!(f.promp_start_error));
    o.insert("shift".into(), json!(f.shift));
    o.insert("target_met".into(), json!(f.target_met()));
    o.insert("steps".into(), json!(f.steps));
    o.insert("seconds".into(), json!(f.seconds));
    Value::Object(o)
}

/// `a / b / c` of one value per protocol, three decimals.
fn rmses(scores: &[lasa::ProtocolScore]) -> String {
    let s: Vec<String> = scores.iter().map(|s| format!("{:.3}", s.rmse)).collect();
    s.join(" / ")
}

fn via_max(scores: &[lasa::ProtocolScore]) -> f64 {
    scores.iter().map(|s| s.via_error).fold(0.0, f64::max)
}

impl fmt::Display for FoldResult {
    /// The fold's progress line (after `[k/n] `): its RMSEs per protocol,
    /// the model alone, the ProMP, the mean demo, the via-point errors and
    /// the steps trained.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} demo {}: {} (model alone {}, via max {:.3}), ProMP {}, mean demo {:.3}, via max {:.3}, {} steps",
            self.shape,
            self.held_out,
            rmses(&self.scores),
            rmses(&self.raw),
            via_max(&self.raw),
            rmses(&self.promp),
            self.mean_demo,
            via_max(&self.scores),
            self.steps
        )
    }
}

/// A pass-through length as the reports write it (`off` for none).
pub fn length_words(l: Option<f64>) -> String {
    l.map_or_else(|| "off".to_string(), |l| format!("{l:.3}"))
}

impl fmt::Display for FewFold {
    /// The fold's progress line (after `[k/n] `): the CNMP's RMSE and start
    /// error, the model alone, the mean demo, the ProMP and the steps.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} demo {}: CNMP {:.4} (start error {:.1e}, length {}), model alone {:.4}, mean demo {:.4}, ProMP {:.4}, {} steps",
            self.set,
            self.held_out,
            self.rmse,
            self.start_error,
            length_words(self.length),
            self.raw_rmse,
            self.mean_demo,
            self.promp,
            self.steps
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::few_demos::{run_fold, synthetic};
    use cnmp_train::TrainConfig;

    #[test]
    fn a_fold_crosses_processes_exactly_and_reports_as_before() {
        let config = FewConfig {
            train: TrainConfig {
                steps: 20,
                validate_every: 20,
                ..TrainConfig::default()
            },
            folds: crate::FoldConfig {
                time_budget_per_fold: None,
                ..crate::FoldConfig::default()
            },
            ..FewConfig::default()
        };
        let (fold, _) = run_fold(&synthetic(0), 1, &config).unwrap();
        let text = serde_json::to_string(&fold).unwrap();
        let back: FewFold = serde_json::from_str(&text).unwrap();
        assert_eq!(back, fold);
        assert_eq!(back.rmse.to_bits(), fold.rmse.to_bits());
        let v = few_demos_json(
            &["synthetic-7d".into()],
            std::slice::from_ref(&fold),
            &config,
        );
        assert_eq!(v["folds"], json!(1));
        assert_eq!(v["per_fold"][0]["cnmp"], json!(fold.rmse));
        assert_eq!(v["per_set"]["synthetic-7d"]["folds"], json!(1));
        assert_eq!(v["pass_through"], json!("auto"));
        let line = fold.to_string();
        assert!(line.starts_with("synthetic-7d demo 1: CNMP "), "{line}");
        assert!(line.ends_with(" 20 steps"), "{line}");
    }
}
