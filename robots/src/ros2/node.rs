//! The DDS participant and its background spinner.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use ros2_client::rustdds::{
    DataReaderStatus, DomainParticipantBuilder, RTPSEntity, StatusEvented, TopicKind,
};
use ros2_client::{Context, Node};

use super::settings::default_qos;
use crate::bridge::backend;
use crate::error::Result;

/// A ROS 2 context (one DDS participant) on `domain_id`; with
/// `localhost_only` it uses the loopback interface alone and finds peers by
/// unicast on 127.0.0.1 (as `ROS_LOCALHOST_ONLY=1` does in ROS 2).
pub fn context(domain_id: u16, localhost_only: bool) -> Result<Context> {
    let mut builder = DomainParticipantBuilder::new(domain_id);
    if localhost_only {
        builder = builder.with_only_networks([std::net::Ipv4Addr::LOCALHOST]);
    }
    let participant = builder
        .build()
        .map_err(|e| backend(format!("cannot start DDS on domain {domain_id}: {e:?}")))?;
    Context::from_domain_participant(participant)
        .map_err(|e| backend(format!("cannot start ROS 2 context: {e:?}")))
}

/// Runs `node`'s spinner (ROS graph discovery, parameter services) on a
/// thread of its own until [`Node::stop_spinner`]; peers' matching (waiting
/// for a subscriber or a server) needs it.
pub fn spin_in_background(node: &mut Node) -> Result<()> {
    let spinner = node
        .spinner()
        .map_err(|e| backend(format!("cannot start ROS 2 node: {e:?}")))?;
    std::thread::Builder::new()
        .name("ros2-spinner".into())
        .spawn(move || {
            let _ = futures::executor::block_on(spinner.spin());
        })
        .map_err(|e| backend(format!("cannot start ROS 2 spinner: {e}")))?;
    Ok(())
}

/// Waits until the DDS discovery of `context` has taken every endpoint made
/// in it before this call, so that each is announced to peers.
///
/// RustDDS 0.14.3 tells its discovery thread of each new endpoint (and of
/// its topic) through one queue of 64 commands, and when that queue is full
/// it **drops** the endpoint's announcement with no more than a log line
/// (`dp_event_loop.rs`, "Failed to inform Discovery about the new
/// endpoint"): no peer ever matches that endpoint. The queue fills when the
/// discovery thread is held up (it waits on the event loop while the event
/// loop makes a burst of endpoints): a participant's own built-in endpoints
/// (about 20 commands), a node with its parameter services (about 32) and
/// an action client with its joint-state reader (about 18) make more than
/// 64. Measured: 5 of 76 bridge starts under load lost the action client's
/// readers this way, and a controller that never matches them sends no
/// joint state and no answer (docs/RESULTS.md, "ROS 2 endpoints lost at
/// start").
///
/// The barrier: a reader and a writer of a topic of their own. Discovery
/// matches the two when it takes the reader's command, which is queued
/// after every command before it (one first-in first-out queue), so once
/// the reader reports the match, every endpoint made before has been
/// announced. Called after each group of endpoints (fewer than 40
/// commands, the barrier's four included), the queue never fills.
pub fn wait_until_announced(context: &Context, timeout: Duration) -> Result<()> {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let dp = context.domain_participant();
    let failed = |what: &str, e: &dyn std::fmt::Debug| {
        backend(format!("cannot make the discovery barrier's {what}: {e:?}"))
    };
    let name = format!(
        "cnmp_discovery_barrier_{:?}_{}",
        dp.guid().prefix,
        NEXT.fetch_add(1, Ordering::Relaxed)
    );
    let qos = default_qos(1);
    let topic = dp
        .create_topic(
            name,
            "cnmp::DiscoveryBarrier".into(),
            &qos,
            TopicKind::NoKey,
        )
        .map_err(|e| failed("topic", &e))?;
    let writer = dp
        .create_publisher(&qos)
        .and_then(|p| p.create_datawriter_no_key_cdr::<u8>(&topic, Some(qos.clone())))
        .map_err(|e| failed("writer", &e))?;
    let reader = dp
        .create_subscriber(&qos)
        .and_then(|s| s.create_datareader_no_key_cdr::<u8>(&topic, Some(qos.clone())))
        .map_err(|e| failed("reader", &e))?;
    let deadline = Instant::now() + timeout;
    loop {
        while let Some(status) = reader.try_recv_status() {
            if let DataReaderStatus::SubscriptionMatched { writer: w, .. } = status {
                if w == writer.guid() {
                    return Ok(());
                }
            }
        }
        if Instant::now() > deadline {
            return Err(backend(format!(
                "DDS discovery did not take this node's endpoints within {:.1} s",
                timeout.as_secs_f64()
            )));
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}
