//! A node that publishes CDR bytes as they are: on any topic, with any type name and QoS, what
//! `replay` needs to stand in for the recorded node. The bytes are sent unchanged (ros2-client
//! writes its own little-endian encapsulation header in place of theirs).

use super::{RosError, dds, split_name};
use crate::msgs::cdr;
use crate::msgs::streams::OfferedQos;
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher,
};
use serde::ser::{SerializeTuple, Serializer};
use std::thread::JoinHandle;

/// A CDR body, serialised byte for byte (a tuple of `u8`: no length, no padding).
#[derive(Debug)]
struct RawBody(Vec<u8>);

impl serde::Serialize for RawBody {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(self.0.len())?;
        for b in &self.0 {
            t.serialize_element(b)?;
        }
        t.end()
    }
}

/// A publisher of raw CDR on one topic.
pub struct RawPublisher {
    publisher: Publisher<RawBody>,
}

impl RawPublisher {
    /// Publishes `data`: little-endian CDR with its encapsulation header.
    pub fn publish(&self, data: &[u8]) -> Result<(), RosError> {
        let body = cdr::body(data).map_err(RosError::Cdr)?;
        self.publisher
            .publish(RawBody(body.to_vec()))
            .map_err(dds("publish"))
    }
}

/// A ROS node with raw publishers (no `/rosout`), spun on a thread of its own once started.
pub struct RawNode {
    name: String,
    // Dropped in this order: the node, then its context (kept only to outlive the node).
    node: Node,
    _context: Context,
    spinner: Option<JoinHandle<()>>,
}

impl RawNode {
    /// A node named `full_name` (`/ns/name`) on DDS domain `domain_id`.
    pub fn new(full_name: &str, domain_id: u16) -> Result<Self, RosError> {
        let (ns, base) = split_name(full_name);
        let context = Context::with_options(ContextOptions::new().domain_id(domain_id))
            .map_err(dds("create participant"))?;
        let node_name = NodeName::new(&ns, &base).map_err(|e| RosError::Name {
            name: full_name.to_owned(),
            reason: format!("{e:?}"),
        })?;
        let node = context
            .new_node(node_name, NodeOptions::new().enable_rosout(false))
            .map_err(dds("create node"))?;
        Ok(Self {
            name: full_name.to_owned(),
            node,
            _context: context,
            spinner: None,
        })
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// A publisher on `topic` (fully qualified) of type `package/msg/type_name` with `qos`.
    pub fn publisher(
        &mut self,
        topic: &str,
        package: &str,
        type_name: &str,
        qos: OfferedQos,
    ) -> Result<RawPublisher, RosError> {
        let qos = super::qos::of(qos);
        let (t_ns, t_base) = split_name(topic);
        let name = Name::new(&t_ns, &t_base).map_err(|e| RosError::Name {
            name: topic.to_owned(),
            reason: format!("{e:?}"),
        })?;
        let t = self
            .node
            .create_topic(&name, MessageTypeName::new(package, type_name), &qos)
            .map_err(dds("create topic"))?;
        let publisher = self
            .node
            .create_publisher::<RawBody>(&t, Some(qos))
            .map_err(dds("create publisher"))?;
        Ok(RawPublisher { publisher })
    }

    /// Starts discovery (the spinner), after the publishers are made.
    pub fn start(&mut self) -> Result<(), RosError> {
        if self.spinner.is_some() {
            return Ok(());
        }
        let spinner = self.node.spinner().map_err(dds("create spinner"))?;
        let thread = std::thread::Builder::new()
            .name("flapwing-raw-ros".into())
            .spawn(move || {
                if let Err(e) = futures::executor::block_on(spinner.spin()) {
                    log::warn!("spinner stopped: {e}");
                }
            })
            .map_err(|e| RosError::Thread(format!("raw node spinner: {e}")))?;
        self.spinner = Some(thread);
        Ok(())
    }
}

/// Stops the spinner; then the node leaves the domain, then the participant.
impl Drop for RawNode {
    fn drop(&mut self) {
        self.node.stop_spinner();
        if let Some(t) = self.spinner.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs as m;

    #[test]
    fn a_raw_body_serialises_to_itself() {
        let state = m::WingState {
            stroke: 0.25,
            ..m::WingState::default()
        };
        let data = cdr::encode(&state).expect("cdr");
        let body = cdr::body(&data).expect("body").to_vec();
        let again = cdr_encoding::to_vec::<_, byteorder::LittleEndian>(&RawBody(body.clone()))
            .expect("raw");
        assert_eq!(again, body);
    }
}
