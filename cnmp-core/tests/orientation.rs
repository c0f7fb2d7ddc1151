//! Models with orientation groups: every predicted orientation is a unit
//! quaternion, the pass-through meets observed orientations as rotations,
//! the groups travel with the model file, and files without them load.

use std::path::Path;

use cnmp_core::{
    Batch, Cnmp, CnmpConfig, Container, ModelInfo, OrientationGroup, PassThrough,
    PassThroughSetting, Predictor, Quat,
};
use proptest::prelude::*;

/// A network of 2 plain dimensions and one group (x, y, qx, qy, qz, qw):
/// 5 network columns, 6 value dimensions.
fn pose_model(seed: u64) -> Cnmp {
    let c = CnmpConfig {
        d_tp: 1,
        d_y: 5,
        encoder_hidden: vec![16],
        representation: 8,
        decoder_hidden: vec![16],
        ..Default::default()
    };
    let reference = Quat::from_axis_angle([0.2, 1.0, -0.3], 0.8).unwrap();
    let info = ModelInfo {
        value_names: ["x", "y", "qx", "qy", "qz", "qw"]
            .map(String::from)
            .to_vec(),
        tp_names: vec!["tp".into()],
        orientations: vec![OrientationGroup {
            columns: [2, 3, 4, 5],
            reference: reference.xyzw(),
            // The reference along the phase: a third of a turn
            // about z away from the fixed one and back, so that the
            // network's rows are in a chart that moves with the phase.
            path: (0..5)
                .map(|k| {
                    let a = 2.0 * (std::f64::consts::PI * k as f64 / 4.0).sin();
                    (Quat::from_axis_angle([0.0, 0.0, 1.0], a).unwrap() * reference).xyzw()
                })
                .collect(),
        }],
        rho: Some(0.25),
        ..Default::default()
    };
    Cnmp::new(c, seed).unwrap().with_info(info).unwrap()
}

fn quat_of(row: &[f64]) -> Quat {
    Quat::new([row[2], row[3], row[4], row[5]]).unwrap()
}

fn norm_of(row: &[f64]) -> f64 {
    row[2..6].iter().map(|v| v * v).sum::<f64>().sqrt()
}

#[test]
fn the_model_speaks_data_rows_and_the_network_its_chart() {
    let m = pose_model(1);
    assert_eq!((m.d_data(), m.config().d_y, m.d_y()), (6, 5, 6));
    assert_eq!(m.info().pose_weight(), 0.25);
    // A batch of data rows becomes one of network columns.
    let q = Quat::from_axis_angle([1.0, 0.0, 0.0], 0.5).unwrap().xyzw();
    let mut b = Batch::new(1, 6);
    b.begin_set();
    b.observe(0.0, &[1.0], &[0.1, 0.2, q[0], q[1], q[2], q[3]])
        .unwrap();
    b.target(0.0, &[1.0], &[0.1, 0.2, -q[0], -q[1], -q[2], -q[3]])
        .unwrap();
    b.target(0.5, &[1.0], &[0.1, 0.2, q[0], q[1], q[2], q[3]])
        .unwrap();
    let net = m.to_network(&b).unwrap();
    assert_eq!(net.d_y(), 5);
    // q and -q are one rotation: one tangent vector at one phase.
    assert_eq!(net.observation_y(0), net.target_values(0));
    // The chart moves with the phase: the same rotation at phase 0.5 is
    // measured from the reference there.
    let half = Quat::new(m.info().orientations[0].path[2]).unwrap();
    let v = net.target_values(1);
    let expect = Quat::new(q).unwrap().log_at(half);
    for k in 0..3 {
        assert!((v[2 + k] - expect[k]).abs() < 1e-12, "{v:?} {expect:?}");
    }
    assert_ne!(net.observation_y(0), net.target_values(1));
    // A scaled quaternion is refused, naming the observation.
    let mut bad = Batch::new(1, 6);
    bad.begin_set();
    bad.observe(0.0, &[1.0], &[0.0, 0.0, 0.0, 0.0, 0.0, 0.3])
        .unwrap();
    bad.query(0.5, &[1.0]).unwrap();
    let e = m.predict(&bad).unwrap_err().to_string();
    assert!(e.contains("observation 1") && e.contains("norm"), "{e}");
}

#[test]
fn the_pass_through_meets_an_observed_orientation_as_a_rotation() {
    let m = pose_model(2);
    for (angle, t) in [(0.3, 0.0), (2.5, 0.4), (1.0, 1.0)] {
        let q = Quat::from_axis_angle([0.3, -0.4, 0.9], angle).unwrap();
        for sign in [1.0, -1.0] {
            let x = q.xyzw().map(|v| v * sign);
            let mut b = Batch::new(1, 6);
            b.begin_set();
            b.observe(t, &[0.5], &[0.3, -0.1, x[0], x[1], x[2], x[3]])
                .unwrap();
            for i in 0..=10 {
                b.query(i as f64 / 10.0, &[0.5]).unwrap();
            }
            b.query(t, &[0.5]).unwrap();
            let p = PassThroughSetting::Auto.predict(&m, &b).unwrap();
            let at = p.mean(11);
            assert!(quat_of(at).angle(q) < 1e-9, "{}", quat_of(at).angle(q));
            assert!((at[0] - 0.3).abs() < 1e-9 && (at[1] + 0.1).abs() < 1e-9);
            for i in 0..p.len() {
                assert!((norm_of(p.mean(i)) - 1.0).abs() < 1e-12);
                // The group's std is one angle in its four columns.
                let s = p.std(i);
                assert!(s[2] > 0.0 && s[2..6].iter().all(|v| *v == s[2]));
            }
        }
    }
    // Two observations of different orientations, both met.
    let (a, c) = (
        Quat::from_axis_angle([0.0, 0.0, 1.0], 0.2).unwrap(),
        Quat::from_axis_angle([0.0, 1.0, 0.0], 0.9).unwrap(),
    );
    let via = PassThrough::new(&m, 0.1).unwrap();
    let mut b = Batch::new(1, 6);
    b.begin_set();
    for (t, q) in [(0.1, a), (0.8, -c)] {
        let x = q.xyzw();
        b.observe(t, &[0.0], &[0.0, 0.0, x[0], x[1], x[2], x[3]])
            .unwrap();
    }
    b.query(0.1, &[0.0]).unwrap();
    b.query(0.8, &[0.0]).unwrap();
    let p = via.predict(&b).unwrap();
    assert!(quat_of(p.mean(0)).angle(a) < 1e-9);
    assert!(quat_of(p.mean(1)).angle(c) < 1e-9);
}

#[test]
fn groups_travel_with_the_file_and_old_files_load() {
    let m = pose_model(3);
    let p = Path::new("m.cnmp");
    let bytes = m.to_container().to_bytes();
    let mut c = Container::from_bytes(&bytes, p).unwrap();
    let back = Cnmp::from_container(&mut c, p).unwrap();
    assert_eq!(back, m);
    assert_eq!(back.info().orientations, m.info().orientations);
    assert_eq!(back.info().rho, Some(0.25));
    // A model without groups writes no orientation keys (as older builds).
    let plain = Cnmp::new(CnmpConfig::default(), 1).unwrap();
    let meta = &plain.to_container().metadata["cnmp"];
    assert!(!meta.contains("orientations") && !meta.contains("rho"));
    assert_eq!(plain.info().pose_weight(), 1.0);
    // A header whose groups do not fit the network is refused.
    let mut c = m.to_container();
    let mut h: serde_json::Value = serde_json::from_str(&c.metadata["cnmp"]).unwrap();
    h["info"]["orientations"][0]["columns"] = serde_json::json!([2, 3, 4, 6]);
    c.metadata.insert("cnmp".into(), h.to_string());
    let mut c = Container::from_bytes(&c.to_bytes(), p).unwrap();
    assert!(Cnmp::from_container(&mut c, p).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn every_prediction_has_unit_orientations(
        seed in 0u64..1000,
        obs in proptest::collection::vec(
            (0.0f64..1.0, -3.0f64..3.0, proptest::array::uniform4(-1.0f64..1.0)),
            1..4,
        ),
        queries in proptest::collection::vec(0.0f64..1.0, 1..8),
        through in any::<bool>(),
    ) {
        let m = pose_model(seed);
        let mut b = Batch::new(1, 6);
        b.begin_set();
        for (t, x, q) in &obs {
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            prop_assume!(n > 0.1);
            let q = q.map(|v| v / n);
            b.observe(*t, &[0.2], &[*x, -x, q[0], q[1], q[2], q[3]]).unwrap();
        }
        for t in &queries {
            b.query(*t, &[0.2]).unwrap();
        }
        let setting = if through { PassThroughSetting::Auto } else { PassThroughSetting::Off };
        let p = match setting.predict(&m, &b) {
            Ok(p) => p,
            // Observations at nearly one phase asking for different
            // positions are refused by the speed check: fine.
            Err(e) => { prop_assert!(e.to_string().contains("speed"), "{}", e); return Ok(()); }
        };
        for i in 0..p.len() {
            prop_assert!((norm_of(p.mean(i)) - 1.0).abs() < 1e-12);
            prop_assert!(p.std(i).iter().all(|s| s.is_finite() && *s > 0.0));
        }
    }
}
