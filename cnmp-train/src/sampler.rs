//! Training batches: condition sets and targets drawn from the demos, and
//! synthetic demos mixed from them.

use std::collections::BTreeMap;

use cnmp_core::Batch;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::dataset::{Dataset, Demo};
use crate::error::Result;

/// Synthetic demonstrations drawn while training, so that a model learned
/// from a few demos of a skill generalises between (and a little beyond)
/// them instead of memorising each one.
///
/// A synthetic demo is a weighted sum of the demos of one skill (demos with
/// the same skill name and task parameters), all resampled to a common
/// phase grid; the weights sum to one, so a point the demos share (such as
/// a common end point) stays where it is. Skills with a single demo are
/// never mixed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Augment {
    /// Train on the demos as they are.
    #[default]
    None,
    /// Convex combinations, weights ~ Dirichlet(1, ..., 1): new demos
    /// inside the hull of the demonstrated ones.
    Convex {
        /// Share of the tasks of a batch that are synthetic.
        fraction: f64,
    },
    /// Affine combinations around the mean demo, `mean + sum_i c_i (demo_i -
    /// mean)` with `c_i ~ N(0, scale^2 / (n - 1))`: draws from a Gaussian
    /// with the demos' own covariance (times `scale^2`), which reaches a
    /// little past the demonstrated ones.
    Gaussian {
        /// Share of the tasks of a batch that are synthetic.
        fraction: f64,
        /// Spread relative to the demos' own.
        scale: f64,
    },
}

impl Augment {
    fn fraction(&self) -> f64 {
        match *self {
            Augment::None => 0.0,
            Augment::Convex { fraction } | Augment::Gaussian { fraction, .. } => fraction,
        }
    }

    /// Checks the settings, naming the one that is wrong.
    pub(crate) fn check(&self) -> std::result::Result<(), String> {
        let f = self.fraction();
        if !(0.0..=1.0).contains(&f) {
            return Err(format!("fraction {f} is not in [0, 1]"));
        }
        if let Augment::Gaussian { scale, .. } = *self {
            if !(scale >= 0.0 && scale.is_finite()) {
                return Err(format!("scale {scale} is not a finite number >= 0"));
            }
        }
        Ok(())
    }
}

impl std::fmt::Display for Augment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Augment::None => write!(f, "none"),
            Augment::Convex { fraction } => write!(f, "convex:{fraction}"),
            Augment::Gaussian { fraction, scale } => write!(f, "gaussian:{fraction}:{scale}"),
        }
    }
}

impl std::str::FromStr for Augment {
    type Err = crate::Error;

    /// Parses `none`, `convex[:FRACTION]` or `gaussian[:FRACTION[:SCALE]]`
    /// (defaults: fraction 0.5, scale 1); the error names the setting
    /// `augment`.
    fn from_str(s: &str) -> Result<Self> {
        parse_augment(s).map_err(|reason| crate::Error::InvalidSetting {
            name: "augment",
            reason,
        })
    }
}

fn parse_augment(s: &str) -> std::result::Result<Augment, String> {
    let mut parts = s.split(':');
    let kind = parts.next().unwrap_or_default();
    let mut num = |what: &str, default: f64| -> std::result::Result<f64, String> {
        match parts.next() {
            None => Ok(default),
            Some(p) => p
                .parse()
                .map_err(|_| format!("`{p}` ({what}) is not a number")),
        }
    };
    let a = match kind {
        "none" => Augment::None,
        "convex" => Augment::Convex {
            fraction: num("fraction", 0.5)?,
        },
        "gaussian" => Augment::Gaussian {
            fraction: num("fraction", 0.5)?,
            scale: num("scale", 1.0)?,
        },
        _ => {
            return Err(format!(
                "`{s}` is not none, convex[:FRACTION] or gaussian[:FRACTION[:SCALE]]"
            ))
        }
    };
    if parts.next().is_some() {
        return Err(format!("`{s}` has too many fields"));
    }
    a.check()?;
    Ok(a)
}

/// The demos of one skill on a common phase grid.
#[derive(Debug)]
struct Group {
    tp: Vec<f64>,
    /// `grid` phases, evenly spaced over [0, 1].
    grid: usize,
    /// `members x grid x d_y`.
    values: Vec<f64>,
    members: usize,
}

impl Group {
    fn value(&self, member: usize, i: usize, d_y: usize) -> &[f64] {
        let o = (member * self.grid + i) * d_y;
        &self.values[o..o + d_y]
    }
}

/// Draws training batches: each task is a training demo (or a synthetic one,
/// see [`Augment`]) with n ~ U{1..obs_max} observation points and `targets`
/// other points.
#[derive(Debug)]
pub struct Sampler<'a> {
    dataset: &'a Dataset,
    demos: Vec<usize>,
    groups: Vec<Group>,
    augment: Augment,
    perm: Vec<usize>,
    weights: Vec<f64>,
    obs: Vec<f64>,
    mix: Vec<f64>,
    noise: Vec<f64>,
    batch_size: usize,
    obs_max: usize,
    targets: usize,
    start_obs: f64,
}

impl<'a> Sampler<'a> {
    /// A sampler over the training demos of `dataset`.
    pub fn new(dataset: &'a Dataset, batch_size: usize, obs_max: usize, targets: usize) -> Self {
        let demos: Vec<usize> = dataset
            .demos
            .iter()
            .enumerate()
            .filter(|(_, d)| !d.validation)
            .map(|(i, _)| i)
            .collect();
        Sampler {
            dataset,
            demos,
            groups: Vec::new(),
            augment: Augment::None,
            perm: Vec::new(),
            weights: Vec::new(),
            obs: Vec::new(),
            mix: Vec::new(),
            noise: Vec::new(),
            batch_size,
            obs_max,
            targets,
            start_obs: 0.0,
        }
    }

    /// Mixes synthetic demos into the batches.
    pub fn with_augment(mut self, augment: Augment) -> Self {
        self.augment = augment;
        self.groups = if augment.fraction() > 0.0 {
            groups(self.dataset, &self.demos)
        } else {
            Vec::new()
        };
        self
    }

    /// Adds independent Gaussian noise of standard deviation `std[k]` to
    /// value `k` of every observation (never to the targets): the model
    /// learns what to expect from observations that are a little off, as a
    /// user's via-points are, instead of trusting each one exactly. Empty
    /// or all zeros: no noise.
    pub fn with_obs_noise(mut self, std: Vec<f64>) -> Self {
        self.noise = if std.iter().any(|&s| s > 0.0) {
            std
        } else {
            Vec::new()
        };
        self
    }

    /// With probability `p`, a task's first observation is its demo's first
    /// row (phase 0). 0: observations are a uniform sample (no extra draw).
    pub fn with_start_obs(mut self, p: f64) -> Self {
        self.start_obs = p;
        self
    }

    /// Fills `batch` with a fresh sample.
    pub fn sample(&mut self, rng: &mut impl Rng, batch: &mut Batch) -> Result<()> {
        batch.clear();
        let fraction = self.augment.fraction();
        for _ in 0..self.batch_size {
            if !self.groups.is_empty() && fraction > 0.0 && rng.random::<f64>() < fraction {
                self.sample_mixed(rng, batch)?;
                continue;
            }
            let demo = &self.dataset.demos[self.demos[rng.random_range(0..self.demos.len())]];
            let (n, m) = self.draw_points(rng, demo.len());
            batch.begin_set();
            for &i in &self.perm[..n] {
                observe(
                    rng,
                    batch,
                    &self.noise,
                    &mut self.obs,
                    demo.phase[i],
                    &demo.tp,
                    demo.row(i),
                )?;
            }
            for &i in &self.perm[n..n + m] {
                batch.target(demo.phase[i], &demo.tp, demo.row(i))?;
            }
        }
        Ok(())
    }

    /// Draws how many observations and targets a task of `len` rows gets,
    /// and which rows: the first n + m entries of `perm`.
    fn draw_points(&mut self, rng: &mut impl Rng, len: usize) -> (usize, usize) {
        let n = rng.random_range(1..=self.obs_max.min(len - 1));
        let m = self.targets.min(len - n);
        // Partial Fisher-Yates from the identity: the first n + m entries
        // are a uniform sample that depends on the RNG alone (so a resumed
        // run draws what an uninterrupted one would).
        self.perm.clear();
        self.perm.extend(0..len);
        for i in 0..n + m {
            let j = rng.random_range(i..len);
            self.perm.swap(i, j);
        }
        if self.start_obs > 0.0 && rng.random::<f64>() < self.start_obs {
            let at = self.perm.iter().position(|&i| i == 0).unwrap_or(0);
            self.perm.swap(0, at);
        }
        (n, m)
    }

    fn sample_mixed(&mut self, rng: &mut impl Rng, batch: &mut Batch) -> Result<()> {
        let d_y = self.dataset.d_y();
        let g = rng.random_range(0..self.groups.len());
        let members = self.groups[g].members;
        self.weights.clear();
        match self.augment {
            Augment::None => unreachable!("mixing is off without augmentation"),
            Augment::Convex { .. } => {
                // Dirichlet(1, ..., 1): normalised unit exponentials.
                self.weights
                    .extend((0..members).map(|_| -(1.0 - rng.random::<f64>()).ln()));
                let sum: f64 = self.weights.iter().sum();
                self.weights.iter_mut().for_each(|w| *w /= sum);
            }
            Augment::Gaussian { scale, .. } => {
                let s = scale / ((members - 1) as f64).sqrt();
                let base = 1.0 / members as f64;
                self.weights
                    .extend((0..members).map(|_| s * standard_normal(rng)));
                let mean = self.weights.iter().sum::<f64>() / members as f64;
                // c_i - mean(c) keeps the sum of the weights at one.
                for w in &mut self.weights {
                    *w = base + *w - mean;
                }
            }
        }
        let grid = self.groups[g].grid;
        let (n, m) = self.draw_points(rng, grid);
        let step = 1.0 / (grid - 1) as f64;
        let Sampler {
            groups,
            weights,
            perm,
            noise,
            obs,
            mix,
            ..
        } = self;
        let group = &groups[g];
        batch.begin_set();
        for (k, &i) in perm[..n + m].iter().enumerate() {
            mix.clear();
            mix.resize(d_y, 0.0);
            for (member, &w) in weights.iter().enumerate() {
                for (o, v) in mix.iter_mut().zip(group.value(member, i, d_y)) {
                    *o += w * v;
                }
            }
            let t = i as f64 * step;
            if k < n {
                observe(rng, batch, noise, obs, t, &group.tp, mix)?;
            } else {
                batch.target(t, &group.tp, mix)?;
            }
        }
        Ok(())
    }
}

/// Observes `y` at `t`, plus independent noise of standard deviation
/// `noise[k]` on value `k` when `noise` is not empty (`buf` holds the noisy
/// values).
fn observe(
    rng: &mut impl Rng,
    batch: &mut Batch,
    noise: &[f64],
    buf: &mut Vec<f64>,
    t: f64,
    tp: &[f64],
    y: &[f64],
) -> Result<()> {
    if noise.is_empty() {
        return Ok(batch.observe(t, tp, y)?);
    }
    buf.clear();
    buf.extend(
        y.iter()
            .zip(noise)
            .map(|(v, s)| v + s * standard_normal(rng)),
    );
    Ok(batch.observe(t, tp, buf)?)
}

/// A draw from N(0, 1) (Box-Muller).
fn standard_normal(rng: &mut impl Rng) -> f64 {
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The skills with at least two training demos, each on a grid as fine as
/// its longest demo.
fn groups(dataset: &Dataset, demos: &[usize]) -> Vec<Group> {
    let mut by_skill: BTreeMap<(Option<&str>, Vec<u64>), Vec<&Demo>> = BTreeMap::new();
    for &i in demos {
        let d = &dataset.demos[i];
        let key = (
            d.skill.as_deref(),
            d.tp.iter().map(|v| v.to_bits()).collect(),
        );
        by_skill.entry(key).or_default().push(d);
    }
    let d_y = dataset.d_y();
    by_skill
        .into_values()
        .filter(|m| m.len() >= 2)
        .map(|members| {
            let grid = members.iter().map(|d| d.len()).max().unwrap_or(2).max(2);
            let mut values = Vec::with_capacity(members.len() * grid * d_y);
            for d in &members {
                for i in 0..grid {
                    values.extend(d.at(i as f64 / (grid - 1) as f64));
                }
            }
            Group {
                tp: members[0].tp.clone(),
                grid,
                values,
                members: members.len(),
            }
        })
        .collect()
}
