//! The sampler's synthetic demos: mixed only within a skill, convex ones
//! stay in the demos' hull, Gaussian ones spread like the demos, and the
//! weights sum to one (a point all demos share stays put).

use cnmp_core::Batch;
use cnmp_train::{Augment, Dataset, Demo, Sampler};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Two skills, each with three demos. Demo `c` of skill `s` is the line
/// from `10 s + c` at phase 0 to 100 at phase 1 (a shared end point), with
/// a different number of rows per demo.
fn data() -> Dataset {
    let mut demos = Vec::new();
    for (s, tp) in [(0usize, 0.0), (1, 1.0)] {
        for c in 0..3 {
            let rows = 40 + 7 * c;
            let phase: Vec<f64> = (0..rows).map(|i| i as f64 / (rows - 1) as f64).collect();
            let start = 10.0 * s as f64 + c as f64;
            let values = phase.iter().map(|p| start + (100.0 - start) * p).collect();
            demos.push(Demo {
                name: format!("s{s}c{c}"),
                phase,
                values,
                tp: vec![tp],
                skill: Some(format!("skill{s}")),
                validation: false,
            });
        }
    }
    Dataset {
        value_names: vec!["y".into()],
        tp_names: vec!["tp".into()],
        demos,
        ..Default::default()
    }
}

/// `n` batches of the sampler (8 tasks of up to 3 observations and 10
/// targets), seeded with `seed`, with `start_obs` set when given.
fn batches(augment: Augment, start_obs: Option<f64>, seed: u64, n: usize) -> Vec<Batch> {
    let data = data();
    let mut sampler = Sampler::new(&data, 8, 3, 10).with_augment(augment);
    if let Some(p) = start_obs {
        sampler = sampler.with_start_obs(p);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut batch = Batch::new(1, 1);
    (0..n)
        .map(|_| {
            sampler.sample(&mut rng, &mut batch).unwrap();
            batch.clone()
        })
        .collect()
}

/// Every (t, tp, y) the sampler produced over many batches.
fn draw(augment: Augment, n: usize) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::new();
    for batch in batches(augment, None, 4, n) {
        for q in 0..batch.n_queries() {
            out.push((
                batch.query_t(q),
                batch.query_tp(q)[0],
                batch.target_values(q)[0],
            ));
        }
        for o in 0..batch.n_observations() {
            out.push((
                batch.observation_t(o),
                batch.observation_tp(o)[0],
                batch.observation_y(o)[0],
            ));
        }
    }
    out
}

/// The start value implied by a point on a line to 100.
fn start_of(t: f64, y: f64) -> Option<f64> {
    (t < 0.9).then(|| (y - 100.0 * t) / (1.0 - t))
}

#[test]
fn convex_mixes_stay_in_the_hull_of_their_skill() {
    let pts = draw(Augment::Convex { fraction: 1.0 }, 300);
    let mut inside = 0;
    for (t, tp, y) in pts {
        let Some(s) = start_of(t, y) else { continue };
        let lo = 10.0 * tp;
        assert!(
            s > lo - 1e-6 && s < lo + 2.0 + 1e-6,
            "tp {tp}: start {s} is outside [{lo}, {}]",
            lo + 2.0
        );
        // Strictly inside: a mix, not one of the demos.
        if s > lo + 1e-3 && (s - lo - 1.0).abs() > 1e-3 && s < lo + 2.0 - 1e-3 {
            inside += 1;
        }
    }
    assert!(inside > 1000, "{inside} mixed points");
}

#[test]
fn gaussian_mixes_spread_like_the_demos_and_keep_shared_points() {
    let pts = draw(
        Augment::Gaussian {
            fraction: 1.0,
            scale: 1.0,
        },
        400,
    );
    let starts: Vec<f64> = pts
        .iter()
        .filter(|p| p.1 == 0.0)
        .filter_map(|&(t, _, y)| start_of(t, y))
        .collect();
    let n = starts.len() as f64;
    let mean = starts.iter().sum::<f64>() / n;
    let var = starts.iter().map(|s| (s - mean) * (s - mean)).sum::<f64>() / n;
    // The demos' starts 0, 1, 2: mean 1, sample variance 1.
    assert!((mean - 1.0).abs() < 0.1, "mean {mean}");
    assert!((var - 1.0).abs() < 0.2, "variance {var}");
    assert!(
        starts.iter().any(|&s| !(-0.01..=2.01).contains(&s)),
        "never past the demos"
    );
    // The weights sum to one: every line still ends at 100.
    for &(t, _, y) in &pts {
        if t == 1.0 {
            assert!((y - 100.0).abs() < 1e-9, "end {y}");
        }
    }
}

#[test]
fn no_augmentation_draws_the_demos_rows() {
    let data = data();
    let pts = draw(Augment::None, 50);
    for (t, tp, y) in pts {
        let found = data.demos.iter().any(|d| {
            d.tp[0] == tp
                && d.phase
                    .iter()
                    .zip(&d.values)
                    .any(|(p, v)| *p == t && *v == y)
        });
        assert!(found, "({t}, {tp}, {y}) is no demo row");
    }
}

#[test]
fn augment_parses_and_rejects() {
    assert_eq!("none".parse::<Augment>().unwrap(), Augment::None);
    assert_eq!(
        "convex:0.3".parse::<Augment>().unwrap(),
        Augment::Convex { fraction: 0.3 }
    );
    assert_eq!(
        "gaussian".parse::<Augment>().unwrap(),
        Augment::Gaussian {
            fraction: 0.5,
            scale: 1.0
        }
    );
    let g = Augment::Gaussian {
        fraction: 0.8,
        scale: 1.5,
    };
    assert_eq!(g.to_string().parse::<Augment>().unwrap(), g);
    for bad in [
        "convex:2",
        "gaussian:0.5:-1",
        "mix",
        "convex:x",
        "convex:0.1:2",
    ] {
        assert!(bad.parse::<Augment>().is_err(), "{bad} accepted");
    }
}

/// Per condition set: the phases of its observations, then of its targets.
fn set_phases(augment: Augment, start_obs: Option<f64>, n: usize) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut out = Vec::new();
    for batch in batches(augment, start_obs, 9, n) {
        for s in 0..batch.n_sets() {
            out.push((
                batch
                    .observation_range(s)
                    .map(|o| batch.observation_t(o))
                    .collect(),
                batch.query_range(s).map(|q| batch.query_t(q)).collect(),
            ));
        }
    }
    out
}

#[test]
fn start_obs_observes_the_start_first_as_often_as_asked() {
    let gaussian = Augment::Gaussian {
        fraction: 0.5,
        scale: 1.0,
    };
    for augment in [Augment::None, gaussian] {
        // Always: every set's first observation is phase 0, and no other
        // point of the set repeats it.
        for (obs, targets) in set_phases(augment, Some(1.0), 100) {
            assert_eq!(obs[0], 0.0, "{augment}: {obs:?}");
            let zeros = obs.iter().chain(&targets).filter(|&&t| t == 0.0).count();
            assert_eq!(zeros, 1, "{augment}: phase 0 twice in {obs:?} {targets:?}");
        }
        // Half the time: about half the sets (a uniform draw adds ~1/45).
        let sets = set_phases(augment, Some(0.5), 400);
        let first = sets.iter().filter(|(o, _)| o[0] == 0.0).count() as f64 / sets.len() as f64;
        assert!((0.46..0.56).contains(&first), "{augment}: {first}");
        // Never: the draws are those of a sampler without the setting.
        assert_eq!(
            set_phases(augment, Some(0.0), 50),
            set_phases(augment, None, 50)
        );
        let never = set_phases(augment, None, 400);
        let first = never.iter().filter(|(o, _)| o[0] == 0.0).count() as f64 / never.len() as f64;
        assert!(first < 0.06, "{augment}: {first}");
    }
}
