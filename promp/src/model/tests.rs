//! Tests of the ProMP model against `movement_primitives`.

use super::*;
use approx::assert_abs_diff_eq;

/// Three demos of a 2-D motion, two of 11 steps and one of 9, with
/// values computed by `movement_primitives` 0.9.1 (NumPy 2.4) from:
///
/// ```python
/// Ts, Ys = [], []
/// for k, n in enumerate([11, 11, 9]):
///     t = np.linspace(0, 1, n)
///     Ts.append(t)
///     Ys.append(np.stack([np.sin(2*t)*(1+0.1*k) + 0.05*k,
///                         np.cos(3*t)*(1-0.1*k) + 0.02*k*k], 1))
/// p = ProMP(n_dims=2, n_weights_per_dim=5)
/// p.imitate(Ts, Ys)
/// q = p.condition_position(np.array([0.1, 1.0]),
///         y_cov=np.array([[0.01, 0.002], [0.002, 0.02]]), t=0.0, t_max=1.0)
/// q = q.condition_position(np.array([0.9, -0.5]), y_cov=0.01*np.eye(2),
///         t=0.6, t_max=1.0)
/// T = np.array([0, .25, .5, .75, 1.0])
/// q.mean_trajectory(T), q.var_trajectory(T)
/// ```
fn tiny() -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let mut ts = Vec::new();
    let mut ys = Vec::new();
    for (k, n) in [11usize, 11, 9].into_iter().enumerate() {
        let k = k as f64;
        let t: Vec<f64> = (0..n).map(|j| j as f64 / (n - 1) as f64).collect();
        let y = t
            .iter()
            .flat_map(|t| {
                [
                    (2.0 * t).sin() * (1.0 + 0.1 * k) + 0.05 * k,
                    (3.0 * t).cos() * (1.0 - 0.1 * k) + 0.02 * k * k,
                ]
            })
            .collect();
        ts.push(t);
        ys.push(y);
    }
    (ts, ys)
}

/// The demos of [`tiny`], borrowed.
fn demos<'a>(ts: &'a [Vec<f64>], ys: &'a [Vec<f64>]) -> Vec<Trajectory<'a>> {
    ts.iter()
        .zip(ys)
        .map(|(t, y)| Trajectory::new(t, y))
        .collect()
}

const WEIGHT_MEAN: [f64; 10] = [
    -5.582448182482833e-05,
    0.6005615245751424,
    0.9961493157236704,
    1.1809871617896197,
    1.0393890345080248,
    0.9595843203018667,
    0.7343527283075805,
    0.10059038208323967,
    -0.5669660613472661,
    -0.8905822111561311,
];
const NOISE_VARIANCE: f64 = 3.47707113727455e-05;
const COV_ROW0: [f64; 3] = [
    0.0011527455861671853,
    0.0028032052293825763,
    0.003768109382927728,
];
const COND_MEAN: [f64; 10] = [
    0.01131171088696442,
    0.9957666655071213,
    0.48208374936948717,
    0.728093820204658,
    0.8408686407063443,
    0.06194139230175418,
    0.998562544780487,
    -0.6413867395290729,
    0.9114524366095397,
    -1.0006532666467987,
];
const COND_VAR: [f64; 10] = [
    0.0005196635558651797,
    0.0008975679365706228,
    0.0022643425320688433,
    0.00032288729363091657,
    0.004176694135725888,
    0.0003234481063289157,
    0.005271925120615483,
    0.0024365892436383845,
    0.004512053201786527,
    0.004432047797869989,
];

#[test]
fn fit_condition_and_trajectories_match_the_python_package() {
    let (ts, ys) = tiny();
    let demos = demos(&ts, &ys);
    let config = ProMpConfig {
        weights_per_dim: 5,
        ..ProMpConfig::default()
    };
    let p = ProMp::fit(2, &demos, &config).unwrap();
    for (a, b) in p.weight_mean().iter().zip(WEIGHT_MEAN) {
        assert_abs_diff_eq!(*a, b, epsilon = 1e-9);
    }
    assert_abs_diff_eq!(p.noise_variance(), NOISE_VARIANCE, epsilon = 1e-12);
    for (a, b) in p.weight_cov().iter().zip(COV_ROW0) {
        assert_abs_diff_eq!(*a, b, epsilon = 1e-9);
    }
    let q = p
        .condition_position(&[0.1, 1.0], &[0.01, 0.002, 0.002, 0.02], 0.0, 1.0)
        .unwrap()
        .condition_position(&[0.9, -0.5], &[0.01, 0.0, 0.0, 0.01], 0.6, 1.0)
        .unwrap();
    let at = [0.0, 0.25, 0.5, 0.75, 1.0];
    for (a, b) in q.mean_trajectory(&at).unwrap().iter().zip(COND_MEAN) {
        assert_abs_diff_eq!(*a, b, epsilon = 1e-9);
    }
    for (a, b) in q.var_trajectory(&at).unwrap().iter().zip(COND_VAR) {
        assert_abs_diff_eq!(*a, b, epsilon = 1e-9);
    }
}

#[test]
fn bad_settings_and_inputs_are_named() {
    let bad = ProMpConfig {
        overlap: 1.0,
        ..ProMpConfig::default()
    };
    assert!(matches!(
        ProMp::new(1, &bad),
        Err(Error::InvalidSetting {
            name: "overlap",
            ..
        })
    ));
    let p = ProMp::new(2, &ProMpConfig::default()).unwrap();
    assert_eq!(p.n_weights(), 20);
    assert!(matches!(
        p.condition_position(&[0.0], &[1.0], 0.0, 1.0),
        Err(Error::DimensionMismatch {
            expected: 2,
            found: 1,
            ..
        })
    ));
    assert!(p.mean_trajectory(&[f64::NAN]).is_err());
    let t0 = [0.0, 0.0];
    let y0 = [0.0; 4];
    assert!(ProMp::fit(2, &[Trajectory::new(&t0, &y0)], &ProMpConfig::default()).is_err());
    let t = [0.0, 1.0];
    let y = [0.0, 1.0, 2.0];
    assert!(matches!(
        ProMp::fit(2, &[Trajectory::new(&t, &y)], &ProMpConfig::default()),
        Err(Error::DimensionMismatch {
            expected: 4,
            found: 3,
            ..
        })
    ));
    assert!(ProMp::fit(2, &[], &ProMpConfig::default()).is_err());
}

#[test]
fn a_tight_via_point_is_met() {
    let (ts, ys) = tiny();
    let demos = demos(&ts, &ys);
    let p = ProMp::fit(2, &demos, &ProMpConfig::default()).unwrap();
    let q = p
        .condition_position(&[0.3, 0.2], &[1e-9, 0.0, 0.0, 1e-9], 0.4, 1.0)
        .unwrap();
    let m = q.mean_trajectory(&[0.4, 1.0]).unwrap();
    assert_abs_diff_eq!(m[0], 0.3, epsilon = 1e-5);
    assert_abs_diff_eq!(m[1], 0.2, epsilon = 1e-5);
    let v = q.var_trajectory(&[0.4, 1.0]).unwrap();
    assert!(v[0] < 1e-8 && v[1] < 1e-8, "{v:?}");
}
