//! Any text as blend's `--cond` (`t=..;tp=..;y=..`): the text alone
//! (`ConditionSpec::from_str`), then, when it parses, against a model of
//! two task parameters and two values with skills `a` and `b`.
#![no_main]

use std::sync::OnceLock;

use cnmp_core::{Cnmp, CnmpConfig, ConditionSpec, ModelInfo, Skill};
use libfuzzer_sys::fuzz_target;

fn model() -> &'static Cnmp {
    static MODEL: OnceLock<Cnmp> = OnceLock::new();
    MODEL.get_or_init(|| {
        let config = CnmpConfig {
            d_tp: 2,
            d_y: 2,
            encoder_hidden: vec![4],
            representation: 4,
            decoder_hidden: vec![4],
            ..Default::default()
        };
        let skill = |name: &str, tp: [f64; 2]| Skill {
            name: name.into(),
            tp: tp.to_vec(),
        };
        let info = ModelInfo {
            value_names: vec!["x".into(), "y".into()],
            tp_names: vec!["p".into(), "q".into()],
            skills: vec![skill("a", [0.0, 1.0]), skill("b", [1.0, 0.0])],
            ..Default::default()
        };
        Cnmp::new(config, 0)
            .and_then(|m| m.with_info(info))
            .expect("a valid network")
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(s) = std::str::from_utf8(data) else {
        return;
    };
    match s.parse::<ConditionSpec>() {
        Ok(c) => {
            assert!((0.0..=1.0).contains(&c.t));
            assert!(c.y.iter().all(|v| v.is_finite()));
            if let Ok(o) = c.resolve(model().info(), "--cond 1") {
                assert_eq!((o.tp.len(), o.y.len()), (2, 2));
            }
        }
        Err(e) => assert_eq!(e.to_string().lines().count(), 1, "{e}"),
    }
});
