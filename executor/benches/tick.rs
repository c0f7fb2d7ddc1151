//! One control tick of the closed-loop executor, beside re-predicting the
//! whole trajectory every tick, for a 7-joint model of the default width
//! (encoder and decoder 128, 128; representation 128) on one core.
//!
//! The model is trained here (seeded, a fixed number of steps) on demos of
//! Baxter's left arm reaching one goal from different starts; the arm is
//! the simulated one (`SimStream`, 30 ms first-order lag, so that the
//! measured state is off the plan and every tick re-conditions) at 1 kHz.
//!
//! - `tick/closed_loop`: one tick as `executor::run` does it: read the
//!   measured state, `Executor::step` (re-condition on it, predict the next
//!   setpoint and its velocity, limit, check), write the setpoint.
//! - `tick/repredict_trajectory`: read the measured state and predict the
//!   whole motion conditioned on the start, the goal and that state, on the
//!   executor's plan grid (`NOMINAL_GRID + 1` phases); only the prediction,
//!   no limiting or checking (a lower bound of such a tick).
//!
//! Besides criterion's estimates (of the mean over many ticks) the bench
//! times every tick and prints the distribution of single ticks (p50, p90,
//! p99, p99.9, largest) after each benchmark.
//!
//! `cargo bench -p executor --bench tick` (`TICK_RELU=1` for the thesis's
//! ReLU network instead of the smooth default, `TICK_F32=1` for the model
//! in f32; `TICK_DUMP=FILE` writes
//! every timed closed-loop tick as `tick phase nanoseconds`, to see where
//! in a motion the slow ones fall)
#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::time::{Duration, Instant};

use cnmp_core::{AnyCnmp, Batch, Prediction, Predictor};
use cnmp_train::{phase_of, train, Dataset, Demo, TrainConfig};
use criterion::{criterion_group, criterion_main, Criterion};
use executor::{Conditions, ExecConfig, ExecSettings, Executor, NOMINAL_GRID};
use robots::{Arm, JointStream, SafetyCheck, Side, SimStream};

/// Duration of the motion (s).
const DURATION: f64 = 4.0;
/// The control rate (Hz): the 1 kHz controller the tick must fit.
const RATE: f64 = 1000.0;
/// The simulated arm's lag (s).
const LAG: f64 = 0.03;

/// Demos of Baxter's left arm: one goal from ten starts about its neutral
/// pose (minimum jerk plus a bump, as the built-in `reach` set).
fn baxter_reach(arm: &Arm) -> Dataset {
    let home = arm.home();
    let goal: Vec<f64> = [0.5, 0.3, 0.4, 0.5, -0.4, -0.3, 0.6]
        .iter()
        .zip(home)
        .map(|(d, h)| h + d)
        .collect();
    let bump = [0.15, -0.1, 0.2, 0.1, -0.15, 0.1, 0.05];
    let rows = 200;
    let t: Vec<f64> = (0..rows)
        .map(|i| DURATION * i as f64 / (rows - 1) as f64)
        .collect();
    let min_jerk = |x: f64| x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
    let demos = (0..10)
        .map(|k| {
            let start: Vec<f64> = (0..7)
                .map(|j| home[j] + 0.2 * (1.7 * k as f64 + 2.3 * j as f64 + 0.5).sin())
                .collect();
            let mut values = Vec::with_capacity(rows * 7);
            for &ti in &t {
                let x = ti / DURATION;
                for j in 0..7 {
                    values.push(
                        start[j]
                            + (goal[j] - start[j]) * min_jerk(x)
                            + bump[j] * (std::f64::consts::PI * x).sin(),
                    );
                }
            }
            Demo::new(
                format!("reach {k}"),
                phase_of(&t).expect("increasing times"),
                values,
            )
        })
        .collect();
    Dataset {
        value_names: arm.joint_names().to_vec(),
        demos,
        ..Default::default()
    }
}

/// What every run of the benchmark shares.
struct Setup {
    arm: Arm,
    model: AnyCnmp,
    settings: ExecSettings,
    start: Vec<f64>,
    goal: Vec<f64>,
}

impl Setup {
    fn new() -> Setup {
        let arm = Arm::baxter(Side::Left);
        let data = baxter_reach(&arm);
        let steps = 2000;
        let config = TrainConfig {
            steps,
            validate_every: steps,
            seed: 1,
            // `TICK_RELU=1`: the thesis's ReLU network (PyTorch's
            // initialisation) instead of the smooth default, to compare.
            net: if std::env::var_os("TICK_RELU").is_some() {
                cnmp_core::CnmpConfig {
                    activation: cnmp_core::Activation::Relu,
                    phase_scale: None,
                    ..TrainConfig::default().net
                }
            } else {
                TrainConfig::default().net
            },
            ..TrainConfig::default()
        };
        let model = train(&data, &config, &mut |_| {}).expect("training").model;
        let c = model.config();
        assert_eq!(
            (
                c.d_y,
                &c.encoder_hidden[..],
                c.representation,
                &c.decoder_hidden[..]
            ),
            (7, &[128, 128][..], 128, &[128, 128][..]),
            "a 7-joint model of the default width"
        );
        let d = &data.demos[0];
        let goal = d.row(d.len() - 1).to_vec();
        let start = d.row(0).iter().map(|q| q + 0.05).collect();
        let settings = ExecConfig {
            duration: DURATION,
            rate: RATE,
            pass_through: model.info().pass_through_length(),
            ..ExecConfig::default()
        }
        .check()
        .expect("valid settings");
        // `TICK_F32=1`: the same model in f32 (Cnmp::cast).
        let model = if std::env::var_os("TICK_F32").is_some() {
            AnyCnmp::from(model.cast::<f32>())
        } else {
            AnyCnmp::from(model)
        };
        Setup {
            arm,
            model,
            settings,
            start,
            goal,
        }
    }

    fn sim(&self) -> SimStream {
        SimStream::new(self.arm.clone(), &self.start, LAG).expect("a simulated arm")
    }
}

/// One run of the executor on the simulated arm, tick by tick.
struct Run<'a> {
    exec: Executor<&'a AnyCnmp>,
    sim: SimStream,
    time: f64,
}

impl<'a> Run<'a> {
    /// A started run (the start's plan is not timed).
    fn new(s: &'a Setup) -> Run<'a> {
        let check = SafetyCheck::new(&s.arm);
        let mut exec = Executor::new(
            &s.model,
            check,
            Conditions::default().with_goal(s.goal.clone()),
            s.settings.clone(),
        )
        .expect("an executor");
        let mut sim = s.sim();
        let state = sim.read(0.0).expect("read").expect("a state");
        let first = exec.start(0.0, &state.positions).expect("the start");
        sim.write(first).expect("write");
        Run {
            exec,
            sim,
            time: 0.0,
        }
    }

    /// One tick: read, step, write.
    fn tick(&mut self) {
        self.time += 1.0 / RATE;
        let state = self.sim.read(self.time).expect("read");
        let setpoint = self
            .exec
            .step(self.time, state.as_ref().map(|s| &s.positions[..]))
            .expect("a tick");
        self.sim.write(setpoint).expect("write");
    }
}

/// Percentiles of single ticks (ns), printed under the benchmark's name.
fn report(name: &str, ticks: &mut [u64]) {
    ticks.sort_unstable();
    let at = |q: f64| ticks[((ticks.len() - 1) as f64 * q).round() as usize] as f64 / 1e3;
    println!(
        "{name}: {} single ticks: p50 {:.1} us, p90 {:.1} us, p99 {:.1} us, p99.9 {:.1} us, largest {:.1} us",
        ticks.len(),
        at(0.5),
        at(0.9),
        at(0.99),
        at(0.999),
        at(1.0)
    );
}

fn tick(c: &mut Criterion) {
    let s = Setup::new();
    let mut g = c.benchmark_group("tick");
    g.measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_secs(1));

    let mut ticks: Vec<u64> = Vec::new();
    let mut dump: Vec<(usize, f64, u64)> = Vec::new();
    let mut run = Run::new(&s);
    g.bench_function("closed_loop", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                if run.exec.is_done() {
                    run = Run::new(&s);
                }
                let t0 = Instant::now();
                run.tick();
                let dt = t0.elapsed();
                total += dt;
                ticks.push(dt.as_nanos() as u64);
                dump.push((run.exec.tick(), run.exec.phase(), dt.as_nanos() as u64));
            }
            total
        })
    });
    if let Some(p) = std::env::var_os("TICK_DUMP") {
        let mut s = String::new();
        for (t, p, d) in &dump {
            s += &format!("{t} {p} {d}\n");
        }
        std::fs::write(p, s).unwrap();
    }
    report("tick/closed_loop", &mut ticks);

    // The whole motion on the plan grid, conditioned on the start, the goal
    // and the measured state at the phase of the tick.
    let phases: Vec<f64> = (0..=NOMINAL_GRID)
        .map(|i| i as f64 / NOMINAL_GRID as f64)
        .collect();
    let mut batch = Batch::new(0, 7);
    let mut pred = Prediction::default();
    let mut sim = s.sim();
    let mut k = 0usize;
    let run_ticks = (DURATION * RATE) as usize;
    let mut ticks: Vec<u64> = Vec::new();
    g.bench_function("repredict_trajectory", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                if k == run_ticks {
                    k = 0;
                    sim = s.sim();
                }
                k += 1;
                let time = k as f64 / RATE;
                let phase = time / DURATION;
                let t0 = Instant::now();
                let state = sim.read(time).expect("read").expect("a state");
                batch.clear();
                batch.begin_set();
                let obs = [(0.0, &s.start[..]), (1.0, &s.goal[..])];
                for (t, y) in obs.into_iter().chain([(phase, &state.positions[..])]) {
                    batch.observe(t, &[], y).expect("an observation");
                }
                for &t in &phases {
                    batch.query(t, &[]).expect("a query");
                }
                s.model
                    .predict_into(&batch, &mut pred)
                    .expect("a prediction");
                let dt = t0.elapsed();
                std::hint::black_box(pred.mean(0));
                total += dt;
                ticks.push(dt.as_nanos() as u64);
            }
            total
        })
    });
    report("tick/repredict_trajectory", &mut ticks);
    g.finish();
}

criterion_group!(benches, tick);
criterion_main!(benches);
