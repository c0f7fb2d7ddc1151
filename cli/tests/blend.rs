//! `cnmp blend` end to end: flags, CSV columns, the --json line and errors.
//! A small untrained network with the `updown` names stands in for a
//! trained model: these tests check the command, not the blend's quality
//! (the blend crate's tests do that against an analytic model).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use cnmp_core::{Cnmp, CnmpConfig, ModelInfo, Skill, Variant};

fn model(dir: &Path, variant: Variant) -> PathBuf {
    let config = CnmpConfig {
        variant,
        d_tp: 1,
        d_y: 1,
        encoder_hidden: vec![16],
        representation: 16,
        decoder_hidden: vec![16],
        ..Default::default()
    };
    let info = ModelInfo {
        value_names: vec!["y".into()],
        tp_names: vec!["tp".into()],
        skills: vec![
            Skill {
                name: "up".into(),
                tp: vec![1.0],
            },
            Skill {
                name: "down".into(),
                tp: vec![2.0],
            },
        ],
        ..Default::default()
    };
    let m = Cnmp::new(config, 5).unwrap().with_info(info).unwrap();
    let path = dir.join(format!("{variant}.cnmp"));
    m.save(&path).unwrap();
    path
}

fn cnmp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cnmp"))
        .args(args)
        .output()
        .unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn blend_writes_the_trajectory_the_path_and_the_json_line() {
    let dir = tempfile::tempdir().unwrap();
    for variant in Variant::ALL {
        let m = model(dir.path(), variant);
        let out = dir.path().join("blend.csv");
        let path = dir.path().join("path.csv");
        let o = cnmp(&[
            "blend",
            "--model",
            s(&m),
            "--cond",
            "t=0.0;tp=1;y=-0.05",
            "--cond",
            "t=1.0;tp=down;y=0.05",
            "--schedule",
            "sigmoid:10",
            "--steps",
            "50",
            "--out",
            s(&out),
            "--path-out",
            s(&path),
            "--json",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let stdout = String::from_utf8(o.stdout).unwrap();
        let last = stdout.lines().last().unwrap();
        let v: serde_json::Value = serde_json::from_str(last).unwrap();
        for key in [
            "condition_errors",
            "max_step",
            "baseline_condition_errors",
            "baseline_max_step",
        ] {
            assert!(v[key].is_array(), "{key} in {last}");
        }
        assert_eq!(v["condition_errors"].as_array().unwrap().len(), 2);
        assert_eq!(v["max_step"].as_array().unwrap().len(), 1);

        let csv = std::fs::read_to_string(&out).unwrap();
        let mut lines = csv.lines();
        assert_eq!(lines.next().unwrap(), "t,tp,y_mean,y_std,cond_y");
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), 50);
        assert!(rows[0].starts_with("0,1,"));
        assert!(rows[49].starts_with("1,2,"));
        // The conditions sit on their rows, the other rows leave them empty.
        assert!(rows[0].ends_with(",-0.05"), "{}", rows[0]);
        assert!(rows[49].ends_with(",0.05"), "{}", rows[49]);
        assert!(rows[1..49].iter().all(|r| r.ends_with(',')));
        let path_csv = std::fs::read_to_string(&path).unwrap();
        assert_eq!(path_csv.lines().next().unwrap(), "t,obs_t,obs_tp,obs_y");
        assert_eq!(path_csv.lines().count(), 51);
    }
}

#[test]
fn bad_conditions_are_one_line_errors_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let m = model(dir.path(), Variant::Both);
    let out = dir.path().join("b.csv");
    let run = |conds: &[&str], extra: &[&str]| {
        let mut args = vec!["blend", "--model", s(&m), "--out", s(&out)];
        for c in conds {
            args.extend(["--cond", c]);
        }
        args.extend(extra);
        let o = cnmp(&args);
        let err = String::from_utf8(o.stderr).unwrap();
        (o.status.code(), err)
    };
    let ok = "t=0;tp=1;y=0";
    let end = "t=1;tp=2;y=1";
    for (conds, extra, needle) in [
        (vec![ok], vec![], "a blend needs two or more"),
        (
            vec![ok, "t=1;tp=2;y=0,1"],
            vec![],
            "values given, the model has 1",
        ),
        (vec![ok, "t=1;tp=2,3;y=0"], vec![], "task parameters given"),
        (vec![ok, "t=1.5;tp=2;y=0"], vec![], "outside [0, 1]"),
        (vec![ok, "t=1;tp=2;y=NaN"], vec![], "not finite"),
        (vec![ok, "t=1;tp=2"], vec![], "`y=V1,...` is missing"),
        (vec![ok, "t=1;tp=2;y=0;z=3"], vec![], "unknown key `z`"),
        (vec![ok, "t=1;tp=sideways;y=0"], vec![], "skill: up, down"),
        (vec![ok, "t=0;tp=2;y=1"], vec![], "both at t=0"),
        (
            vec![ok, end],
            vec!["--schedule", "cubic"],
            "unknown schedule `cubic`",
        ),
        (vec![ok, end], vec!["--schedule", "step:2"], "step position"),
        (vec![ok, end], vec!["--search", "some"], "unknown search"),
        (vec![ok, end], vec!["--weights", "1,2"], "2 weights given"),
        (vec![ok, end], vec!["--window", "closest:3"], "--window"),
        (
            vec![ok, end],
            vec!["--path", "straight"],
            "--path: `straight` is not follow or thesis",
        ),
        (
            vec![ok, end],
            vec!["--pass-through=-1"],
            "--pass-through: -1 is not a kernel length >= 0",
        ),
    ] {
        let (code, err) = run(&conds, &extra);
        assert_eq!(code, Some(2), "{conds:?} {extra:?}: {err}");
        assert!(err.contains(needle), "{conds:?} {extra:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    }
}
