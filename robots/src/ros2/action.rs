//! The FollowJointTrajectory action path: send a goal, report feedback,
//! wait for the result, cancel on request.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use futures::FutureExt;
use ros2_client::action::ActionClient;
use ros2_client::action_msgs::GoalStatusEnum;
use ros2_client::Node;

use super::msg::{self, FollowJointTrajectory};
use super::settings::Ros2Settings;
use crate::bridge::backend;
use crate::error::Result;

/// Progress of a FollowJointTrajectory goal, from the server's feedback.
#[derive(Clone, Debug, PartialEq)]
pub struct GoalFeedback {
    /// The desired point's time from the start (s).
    pub time_from_start: f64,
    /// The trajectory's duration (s).
    pub duration: f64,
    /// Largest joint position error the server reports (rad).
    pub max_error: f64,
}

pub(super) type FeedbackFn = Box<dyn FnMut(&GoalFeedback) + Send>;

/// The goal's client and what it reports to.
pub(super) struct GoalClient<'a> {
    pub(super) client: &'a ActionClient<FollowJointTrajectory>,
    pub(super) node: &'a Node,
    pub(super) settings: &'a Ros2Settings,
    pub(super) action: &'a str,
    pub(super) feedback: Option<&'a mut FeedbackFn>,
    pub(super) cancel: &'a AtomicBool,
}

impl GoalClient<'_> {
    /// What of the action server this node has not matched yet: each of
    /// the three services needs a server's request reader and response
    /// writer, the feedback and status topics a publisher. Read from
    /// ros2-client's tables of matched peers, which its spinner keeps
    /// (polled rather than awaited: a wait looks at the table once and
    /// then at events that a burst of discovery can overflow, and a poll
    /// can name what is missing).
    fn unmatched(&self) -> Vec<&'static str> {
        let (c, n) = (self.client, self.node);
        [
            (
                "goal service",
                c.goal_client().wait_for_service(n).now_or_never(),
            ),
            (
                "result service",
                c.result_client().wait_for_service(n).now_or_never(),
            ),
            (
                "cancel service",
                c.cancel_client().wait_for_service(n).now_or_never(),
            ),
            // Feedback is volatile: a reader that matches the server's
            // feedback writer after the goal starts misses what came
            // before, so match it first.
            (
                "feedback topic",
                c.feedback_subscription()
                    .wait_for_publisher(n)
                    .now_or_never(),
            ),
            (
                "status topic",
                c.status_subscription().wait_for_publisher(n).now_or_never(),
            ),
        ]
        .into_iter()
        .filter_map(|(what, ready)| ready.is_none().then_some(what))
        .collect()
    }

    /// Sends `trajectory` (`duration` s long) as a goal and waits for its
    /// result, passing feedback on and cancelling when the flag is raised
    /// or the result is late.
    pub(super) fn run(mut self, trajectory: msg::JointTrajectory, duration: f64) -> Result<()> {
        let c = self.client;
        let action = self.action;
        let s = self.settings;
        let deadline = Instant::now() + s.discovery_timeout;
        loop {
            let missing = self.unmatched();
            if missing.is_empty() {
                break;
            }
            if Instant::now() > deadline {
                return Err(backend(format!(
                    "no action server at {action} within {:.1} s (domain {}): no match for its {}",
                    s.discovery_timeout.as_secs_f64(),
                    s.domain_id,
                    missing.join(", ")
                )));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        self.cancel.store(false, Ordering::SeqCst);
        let goal = msg::FollowJointTrajectoryGoal {
            trajectory,
            ..Default::default()
        };
        let (req, goal_id) = c
            .send_goal(goal)
            .map_err(|e| backend(format!("cannot send goal to {action}: {e:?}")))?;
        let deadline = Instant::now() + s.answer_timeout;
        let answer = loop {
            match c.receive_goal_response(req) {
                Ok(Some(a)) => break a,
                Ok(None) => {}
                Err(e) => return Err(backend(format!("goal answer from {action}: {e:?}"))),
            }
            if Instant::now() > deadline {
                return Err(backend(format!(
                    "no answer to the goal from {action} within {:.1} s",
                    s.answer_timeout.as_secs_f64()
                )));
            }
            std::thread::sleep(Duration::from_millis(2));
        };
        if !answer.accepted {
            return Err(backend(format!(
                "goal rejected by {action} (a rejection carries no reason; see the driver's log)"
            )));
        }
        let req = c
            .request_result(goal_id)
            .map_err(|e| backend(format!("cannot ask {action} for the result: {e:?}")))?;
        let mut deadline = Instant::now() + Duration::from_secs_f64(duration) + s.result_margin;
        let mut cancelling = false;
        let mut timed_out = false;
        loop {
            while let Ok(Some(fb)) = c.receive_feedback(goal_id) {
                if let Some(f) = self.feedback.as_deref_mut() {
                    let max_error = fb
                        .error
                        .positions
                        .iter()
                        .fold(0.0f64, |m, e| m.max(e.abs()));
                    f(&GoalFeedback {
                        time_from_start: fb.desired.time_from_start.secs_f64(),
                        duration,
                        max_error,
                    });
                }
            }
            match c.receive_result(req) {
                Ok(Some((status, result))) => {
                    return match status {
                        GoalStatusEnum::Succeeded
                            if result.error_code == msg::FollowJointTrajectoryResult::SUCCESSFUL =>
                        {
                            Ok(())
                        }
                        GoalStatusEnum::Canceled if timed_out => Err(backend(format!(
                            "no result from {action} within {:.1} s of the trajectory's end; goal cancelled",
                            s.result_margin.as_secs_f64()
                        ))),
                        GoalStatusEnum::Canceled => {
                            Err(backend(format!("goal cancelled on {action}")))
                        }
                        st => Err(backend(format!(
                            "goal {} by {action}: error_code {} ({}){}",
                            match st {
                                GoalStatusEnum::Aborted => "aborted",
                                GoalStatusEnum::Succeeded => "failed",
                                _ => "ended",
                            },
                            result.error_code,
                            msg::FollowJointTrajectoryResult::code_name(result.error_code),
                            if result.error_string.is_empty() {
                                String::new()
                            } else {
                                format!(": {}", result.error_string)
                            }
                        ))),
                    };
                }
                Ok(None) => {}
                Err(e) => return Err(backend(format!("result from {action}: {e:?}"))),
            }
            let now = Instant::now();
            if !cancelling && (self.cancel.load(Ordering::SeqCst) || now > deadline) {
                timed_out = now > deadline;
                cancelling = true;
                c.cancel_goal(goal_id)
                    .map_err(|e| backend(format!("cannot cancel the goal on {action}: {e:?}")))?;
                deadline = now + s.answer_timeout;
            } else if cancelling && now > deadline {
                return Err(backend(if timed_out {
                    format!(
                        "no result from {action} within {:.1} s of the trajectory's end, nor an answer to the cancel",
                        s.result_margin.as_secs_f64()
                    )
                } else {
                    format!(
                        "goal cancel sent to {action}, no result within {:.1} s",
                        s.answer_timeout.as_secs_f64()
                    )
                }));
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}
