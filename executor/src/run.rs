//! The control loop: an executor driving a [`JointStream`] on a clock.

use std::time::{Duration, Instant};

use cnmp_core::Predictor;
use robots::JointStream;

use crate::error::{Error, Fault, FaultReason, Result};
use crate::executor::Executor;

/// The time of a control loop: when each tick starts.
pub trait Clock {
    /// Waits until `deadline` (s, the clock's time) and returns the time
    /// the tick starts (later than `deadline` when the loop is late).
    fn wait_until(&mut self, deadline: f64) -> f64;
}

/// Real time from its creation: [`Clock::wait_until`] sleeps until the
/// deadline, so that a tick whose work overran its period starts late.
#[derive(Clone, Copy, Debug)]
pub struct WallClock {
    origin: Instant,
}

impl Default for WallClock {
    fn default() -> Self {
        WallClock {
            origin: Instant::now(),
        }
    }
}

impl WallClock {
    /// The seconds since the clock was made.
    pub fn now(&self) -> f64 {
        self.origin.elapsed().as_secs_f64()
    }
}

/// The last stretch of a wait is spent yielding instead of sleeping: a
/// sleep may end a scheduler tick late.
const SPIN: f64 = 0.5e-3;

impl Clock for WallClock {
    fn wait_until(&mut self, deadline: f64) -> f64 {
        let ahead = deadline - self.now();
        if ahead > SPIN {
            std::thread::sleep(Duration::from_secs_f64(ahead - SPIN));
        }
        while self.now() < deadline {
            std::thread::yield_now();
        }
        self.now()
    }
}

/// Simulated time: each tick starts exactly at its deadline, however long
/// the work took (runs as fast as the computer allows, and the same every
/// time). For a simulated arm; a real one needs a [`WallClock`].
#[derive(Clone, Copy, Debug, Default)]
pub struct SimClock {
    time: f64,
}

impl Clock for SimClock {
    fn wait_until(&mut self, deadline: f64) -> f64 {
        self.time = self.time.max(deadline);
        self.time
    }
}

/// A backend failure at the executor's tick, as a fault.
fn backend<P: Predictor>(exec: &Executor<P>, e: robots::Error) -> Error {
    Fault {
        tick: exec.tick(),
        time: exec.setpoint().time,
        joint: None,
        // The reason alone: the fault's text says "robot backend" once.
        reason: FaultReason::Backend(match e {
            robots::Error::Backend { reason } => reason,
            e => e.to_string(),
        }),
    }
    .into()
}

/// Runs `exec` on `stream` until the end or a fault: reads the first state
/// (waiting up to `missing_ticks` periods for one), starts, then per period
/// reads, steps and writes. A fault (or a backend failure) stops the
/// stream ([`JointStream::stop`]) and is returned; the executor's log holds
/// everything up to it. A refused setpoint is never written.
pub fn run<P: Predictor, S: JointStream + ?Sized>(
    exec: &mut Executor<P>,
    stream: &mut S,
    clock: &mut dyn Clock,
) -> Result<()> {
    if stream.joint_names() != exec.joint_names() {
        return Err(Error::InvalidSetting {
            name: "robot",
            reason: format!(
                "the stream's joints [{}] are not the executor's [{}]",
                stream.joint_names().join(", "),
                exec.joint_names().join(", ")
            ),
        });
    }
    let result = drive(exec, stream, clock);
    if result.is_err() {
        // The stop is what stops the arm; its own failure cannot add to
        // the fault being reported.
        let _ = stream.stop();
    }
    result
}

fn drive<P: Predictor, S: JointStream + ?Sized>(
    exec: &mut Executor<P>,
    stream: &mut S,
    clock: &mut dyn Clock,
) -> Result<()> {
    let period = exec.settings().period();
    let mut deadline = clock.wait_until(0.0);
    let mut state = None;
    for _ in 0..exec.settings().config().missing_ticks {
        state = stream.read(deadline).map_err(|e| backend(exec, e))?;
        if state.is_some() {
            break;
        }
        deadline = clock.wait_until(deadline + period);
    }
    let Some(first) = state else {
        return Err(Fault {
            tick: 0,
            time: deadline,
            joint: None,
            reason: FaultReason::Missing {
                ticks: exec.settings().config().missing_ticks,
            },
        }
        .into());
    };
    let setpoint = exec.start(deadline, &first.positions)?.clone();
    stream.write(&setpoint).map_err(|e| backend(exec, e))?;
    while !exec.is_done() {
        deadline += period;
        let now = clock.wait_until(deadline);
        if now > deadline + period {
            // A missed period: the schedule starts again from now.
            deadline = now;
        }
        let state = stream.read(now).map_err(|e| backend(exec, e))?;
        let setpoint = exec.step_at(now, state.as_ref().map(|s| (s.time, &s.positions[..])))?;
        let setpoint = setpoint.clone();
        stream.write(&setpoint).map_err(|e| backend(exec, e))?;
    }
    Ok(())
}
