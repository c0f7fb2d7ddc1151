//! The DDS participant and its background spinner.

use ros2_client::rustdds::DomainParticipantBuilder;
use ros2_client::{Context, Node};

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
