//! What both ROS 2 backends make: the node, the joint-state reader that
//! feeds a [`StateFeed`], and topic writers that wait for their subscriber.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ros2_client::rustdds::no_key::DataWriter;
use ros2_client::rustdds::serialization::CDRSerializerAdapter;
use ros2_client::rustdds::{DataWriterStatus, QosPolicies, StatusEvented};
use ros2_client::{Context, MessageTypeName, Node, NodeName, NodeOptions};
use serde::Serialize;

use super::msg;
use super::node::{context, spin_in_background, wait_until_announced};
use super::settings::{default_qos, topic_name, Ros2Settings};
use crate::bridge::{backend, StateFeed, StateMsg};
use crate::error::{Error, Result};

/// A plain DDS writer of ROS 2 message `M` (same topic, type and QoS as a
/// ROS 2 publisher), which can wait for its subscribers' acknowledgments.
pub(super) type Writer<M> = DataWriter<M, CDRSerializerAdapter<M>>;

/// The context and the node of `settings` (domain, name, namespace), its
/// spinner running, every endpoint of both announced (the caller makes its
/// own and then calls [`wait_until_announced`]).
pub(super) fn start_node(settings: &Ros2Settings) -> Result<(Context, Node)> {
    settings.validate()?;
    let context = context(settings.domain_id, settings.localhost_only)?;
    wait_until_announced(&context, settings.discovery_timeout)?;
    let node_name = NodeName::new(&settings.namespace, &settings.node_name).map_err(|e| {
        Error::InvalidSetting {
            name: "node_name",
            reason: e.to_string(),
        }
    })?;
    let mut node = context
        .new_node(node_name, NodeOptions::new().enable_rosout(false))
        .map_err(|e| backend(format!("cannot start ROS 2 node: {e:?}")))?;
    spin_in_background(&mut node)?;
    wait_until_announced(&context, settings.discovery_timeout)?;
    Ok((context, node))
}

/// The thread that takes every joint state of the subscription and pushes
/// it into the feed; stopped and joined when dropped.
pub(super) struct StateReader {
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Drop for StateReader {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.thread.take() {
            let _ = h.join();
        }
    }
}

/// Subscribes `node` to `settings.state_topic` with the reader QoS `qos`
/// and pushes every message into `feed` from a thread of its own.
pub(super) fn read_states(
    node: &mut Node,
    settings: &Ros2Settings,
    feed: StateFeed,
    qos: QosPolicies,
) -> Result<StateReader> {
    let name = &settings.state_topic;
    let topic = node
        .create_topic(
            &topic_name(name)?,
            MessageTypeName::new("sensor_msgs", "JointState"),
            &default_qos(10),
        )
        .map_err(|e| backend(format!("cannot create topic {name}: {e:?}")))?;
    let sub = node
        .create_subscription::<msg::JointState>(&topic, Some(qos))
        .map_err(|e| backend(format!("cannot subscribe to {name}: {e:?}")))?;
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let thread = std::thread::Builder::new()
        .name("ros2-joint-states".into())
        .spawn(move || {
            while !flag.load(Ordering::Relaxed) {
                let mut got = false;
                while let Ok(Some((m, _info))) = sub.take() {
                    got = true;
                    feed.push(StateMsg {
                        stamp_ns: m.header.stamp.nanos(),
                        names: &m.name,
                        positions: &m.position,
                        velocities: &m.velocity,
                    });
                }
                if !got {
                    std::thread::sleep(Duration::from_micros(500));
                }
            }
        })
        .map_err(|e| backend(format!("cannot start joint-state reader: {e}")))?;
    Ok(StateReader {
        stop,
        thread: Some(thread),
    })
}

/// A writer of `M` on topic `name` (type `type_name`), ROS 2 default QoS.
pub(super) fn writer<M: Serialize>(
    context: &Context,
    node: &Node,
    name: &str,
    type_name: MessageTypeName,
) -> Result<Writer<M>> {
    let qos = default_qos(10);
    let topic = node
        .create_topic(&topic_name(name)?, type_name, &qos)
        .map_err(|e| backend(format!("cannot create topic {name}: {e:?}")))?;
    context
        .domain_participant()
        .create_publisher(&qos)
        .and_then(|p| p.create_datawriter_no_key_cdr(&topic, Some(qos)))
        .map_err(|e| backend(format!("cannot publish {name}: {e:?}")))
}

/// Waits up to the discovery timeout until a subscriber of `topic` has
/// matched `w` both ways, so that what is written next reaches it.
pub(super) fn wait_for_subscriber<M: Serialize>(
    w: &Writer<M>,
    topic: &str,
    settings: &Ros2Settings,
) -> Result<()> {
    let deadline = Instant::now() + settings.discovery_timeout;
    let mut matched = 0i32;
    while matched <= 0 {
        while let Some(st) = w.try_recv_status() {
            if let DataWriterStatus::PublicationMatched { current, .. } = st {
                matched = current.count();
            }
        }
        if matched > 0 {
            break;
        }
        if Instant::now() > deadline {
            return Err(backend(format!(
                "no subscriber on {topic} within {:.1} s (domain {})",
                settings.discovery_timeout.as_secs_f64(),
                settings.domain_id
            )));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    // The subscriber must have matched this writer too (not only this
    // writer the subscriber), or it drops what is written before and
    // acknowledges it all the same, as a volatile reader does. A reader
    // proxy starts with nothing acknowledged (RustDDS counts it in the
    // acknowledgment frontier before it reports the match); its first
    // ACKNACK, sent once the reader knows the writer, moves that on: wait
    // for it.
    //
    // Known limit (RustDDS 0.14.3 with Cyclone DDS): that first ACKNACK
    // may be Cyclone's pre-emptive one, sent before it has seen a
    // heartbeat of this writer, and RustDDS answers it with none. A
    // volatile Cyclone reader takes the first heartbeat it sees as the
    // start of the stream: were that one to announce the trajectory
    // before its DATA came (a periodic heartbeat taking the DATA's place
    // in RustDDS's event loop, or the DATA lost), the reader would skip
    // it and acknowledge it. docs/RESULTS.md, "ROS 2 soak under load".
    let left = deadline.saturating_duration_since(Instant::now());
    if !matches!(w.wait_for_acknowledgments(left), Ok(true)) {
        return Err(backend(format!(
            "the subscriber on {topic} never acknowledged this writer within {:.1} s",
            settings.discovery_timeout.as_secs_f64()
        )));
    }
    Ok(())
}
