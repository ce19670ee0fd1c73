//! Native ROS 2: a ROS 2 node on DDS (ros2-client on RustDDS, pure Rust), behind roslibrust's
//! [`TopicProvider`] so the link is the same as on ROS 1 and rosbridge.
//!
//! QoS: poses, probe readings and landmarks are read best effort, volatile, keep last 10: a
//! best-effort reader matches a driver's pose topic whether it publishes with the ROS 2
//! default (reliable) or the sensor-data profile (best effort). Goals are written reliable,
//! volatile, keep last 10, which a driver's subscription of either kind accepts.
//!
//! DDS has no connection to lose: a driver that stops shows as poses that stop, as on ROS 1.

use std::any::Any;
use std::marker::PhantomData;
use std::sync::{Arc, Mutex, PoisonError};

use ros2_client::dds::{Context, ContextOptions, Node};
use ros2_client::qos::{Durability, History, QosProfile, WhenFull};
use ros2_client::{MessageTypeName, Name, NodeName, NodeOptions};
use roslibrust::{Error, Publish, RosMessageType, Subscribe, ToGlobalTopicName, TopicProvider};
use serde::de::DeserializeOwned;
use tokio::sync::mpsc;

use super::msgs::{geometry_msgs, std_msgs};
use super::ros2_msgs;

/// Readings waiting for a slow reader; beyond this the newest are dropped until it catches up.
const QUEUE: usize = 64;

const READ_QOS: QosProfile = QosProfile::subscription_default()
    .reliability_best_effort()
    .durability(Durability::Volatile)
    .history(History::KeepLast { depth: 10 });

const WRITE_QOS: QosProfile = QosProfile::publisher_default()
    .reliability_reliable(WhenFull::DEFAULT)
    .durability(Durability::Volatile)
    .history(History::KeepLast { depth: 10 });

/// Why the ROS 2 node could not be made.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct NodeError(String);

/// A ROS 2 node on DDS domain `domain_id`. Clones share it; DDS leaves the domain when the
/// last one (and the last publisher and subscriber) is dropped.
#[derive(Clone)]
pub struct Ros2Node {
    inner: Arc<Inner>,
}

struct Inner {
    node: Mutex<Node>,
    spinner: tokio::task::JoinHandle<()>,
}

impl Drop for Inner {
    fn drop(&mut self) {
        self.spinner.abort();
    }
}

impl Ros2Node {
    /// Joins DDS domain `domain_id` as node `name` (a ROS 2 base name, like `uframe_cobot_1`).
    pub fn start(domain_id: u16, name: &str) -> Result<Self, NodeError> {
        let context = Context::with_options(ContextOptions::new().domain_id(domain_id))
            .map_err(|e| NodeError(format!("cannot join DDS domain {domain_id}: {e}")))?;
        let node_name = NodeName::new("/", name)
            .map_err(|e| NodeError(format!("{name:?} is not a ROS 2 node name: {e:?}")))?;
        let mut node = context
            .new_node(
                node_name,
                NodeOptions::new()
                    .enable_rosout(false)
                    .start_parameter_services(false),
            )
            .map_err(|e| NodeError(format!("cannot create the ROS 2 node {name}: {e:?}")))?;
        // The spinner keeps the node's view of the graph; it ends when the node is dropped.
        let spinner = node
            .spinner()
            .map_err(|e| NodeError(format!("cannot start the ROS 2 node {name}: {e}")))?;
        let spinner = tokio::spawn(async move {
            if let Err(e) = spinner.spin().await {
                tracing::warn!(error = %e, "the ROS 2 node's spinner stopped");
            }
        });
        Ok(Self {
            inner: Arc::new(Inner {
                node: Mutex::new(node),
                spinner,
            }),
        })
    }

    fn topic(
        &self,
        topic: &str,
        type_name: &str,
    ) -> Result<ros2_client::dds::rustdds::Topic, Error> {
        let (namespace, base) = split_topic(topic);
        let name = Name::new(namespace, base)
            .map_err(|e| Error::InvalidName(format!("{topic}: {e:?}")))?;
        let (package, message) = type_name
            .split_once('/')
            .ok_or_else(|| Error::InvalidName(format!("message type {type_name}")))?;
        self.node()
            .create_topic(&name, MessageTypeName::new(package, message), &READ_QOS)
            .map_err(|e| other(format!("cannot create topic {topic}: {e}")))
    }

    fn node(&self) -> std::sync::MutexGuard<'_, Node> {
        self.inner
            .node
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
    }

    /// Reads `topic` in the ROS 2 layout `W` and hands each message on as `M`, converted by
    /// `into` (the ROS 1 type `C` that `M` is).
    fn subscribe_as<W, C, M>(
        &self,
        topic: &str,
        into: fn(W) -> C,
    ) -> Result<Ros2Subscriber<M>, Error>
    where
        W: DeserializeOwned + Send + Sync + 'static,
        C: Any + Send,
        M: RosMessageType,
    {
        let dds_topic = self.topic(topic, M::DESCRIPTION.ros_type_name)?;
        let subscription = self
            .node()
            .create_subscription::<W>(&dds_topic, Some(READ_QOS))
            .map_err(|e| other(format!("cannot subscribe to {topic}: {e}")))?;
        let (queue, messages) = mpsc::channel(QUEUE);
        let topic = topic.to_owned();
        let pump = tokio::spawn(async move {
            loop {
                let read = match subscription.async_take().await {
                    Ok((msg, _)) => as_same::<C, M>(into(msg)),
                    Err(e) => Err(Error::SerializationError(format!(
                        "a message on {topic} does not read as {}: {e}",
                        M::DESCRIPTION.ros_type_name
                    ))),
                };
                if let Err(mpsc::error::TrySendError::Closed(_)) = queue.try_send(read) {
                    return;
                }
            }
        });
        Ok(Ros2Subscriber {
            messages,
            pump,
            _node: self.clone(),
        })
    }
}

/// `/arm/tcp_pose` → (`/arm`, `tcp_pose`).
fn split_topic(topic: &str) -> (&str, &str) {
    match topic.rsplit_once('/') {
        Some(("", base)) => ("/", base),
        Some((namespace, base)) => (namespace, base),
        None => ("/", topic),
    }
}

/// `value` as `M`, which the caller has checked is the type `C`.
fn as_same<C: Any, M: Any>(value: C) -> Result<M, Error> {
    (Box::new(value) as Box<dyn Any>)
        .downcast::<M>()
        .map(|boxed| *boxed)
        .map_err(|_| other("mismatched ROS 2 message layout".into()))
}

/// A failure of the DDS side, as roslibrust's error.
fn other(message: String) -> Error {
    Error::IoError(std::io::Error::other(message))
}

fn is<M: Any, C: Any>() -> bool {
    std::any::TypeId::of::<M>() == std::any::TypeId::of::<C>()
}

fn no_layout<M: RosMessageType>() -> Error {
    other(format!(
        "uframe's ROS 2 backend has no ROS 2 layout for {}",
        M::DESCRIPTION.ros_type_name
    ))
}

impl TopicProvider for Ros2Node {
    type Publisher<T: RosMessageType> = Ros2Publisher<T>;
    type Subscriber<T: RosMessageType> = Ros2Subscriber<T>;

    async fn advertise<T: RosMessageType>(
        &self,
        topic: impl ToGlobalTopicName,
    ) -> Result<Ros2Publisher<T>, Error> {
        let topic = String::from(topic.to_global_name()?);
        if !is::<T, geometry_msgs::PoseStamped>() {
            return Err(no_layout::<T>());
        }
        let dds_topic = self.topic(&topic, T::DESCRIPTION.ros_type_name)?;
        let publisher = self
            .node()
            .create_publisher::<ros2_msgs::PoseStamped>(&dds_topic, Some(WRITE_QOS))
            .map_err(|e| other(format!("cannot advertise {topic}: {e}")))?;
        Ok(Ros2Publisher {
            publisher,
            _node: self.clone(),
            _type: PhantomData,
        })
    }

    async fn subscribe<T: RosMessageType>(
        &self,
        topic: impl ToGlobalTopicName,
    ) -> Result<Ros2Subscriber<T>, Error> {
        let topic = String::from(topic.to_global_name()?);
        if is::<T, geometry_msgs::PoseStamped>() {
            self.subscribe_as::<ros2_msgs::PoseStamped, geometry_msgs::PoseStamped, T>(
                &topic,
                geometry_msgs::PoseStamped::from,
            )
        } else if is::<T, std_msgs::Float64>() {
            self.subscribe_as::<std_msgs::Float64, std_msgs::Float64, T>(&topic, |msg| msg)
        } else {
            Err(no_layout::<T>())
        }
    }
}

/// Publishes motion goals (`geometry_msgs/msg/PoseStamped`) on one topic.
pub struct Ros2Publisher<T> {
    publisher: ros2_client::dds::Publisher<ros2_msgs::PoseStamped>,
    _node: Ros2Node,
    _type: PhantomData<fn(T)>,
}

impl<T: RosMessageType> Publish<T> for Ros2Publisher<T> {
    async fn publish(&self, data: &T) -> Result<(), Error> {
        let goal = (data as &dyn Any)
            .downcast_ref::<geometry_msgs::PoseStamped>()
            .ok_or_else(no_layout::<T>)?;
        self.publisher
            .async_publish(ros2_msgs::PoseStamped::from(goal))
            .await
            .map_err(|e| other(format!("publishing a goal: {e}")))
    }
}

/// The messages of one topic; the DDS reader goes when it is dropped.
pub struct Ros2Subscriber<T> {
    messages: mpsc::Receiver<Result<T, Error>>,
    pump: tokio::task::JoinHandle<()>,
    _node: Ros2Node,
}

impl<T> Drop for Ros2Subscriber<T> {
    fn drop(&mut self) {
        self.pump.abort();
    }
}

impl<T: RosMessageType> Subscribe<T> for Ros2Subscriber<T> {
    async fn next(&mut self) -> Result<T, Error> {
        match self.messages.recv().await {
            Some(read) => read,
            None => std::future::pending().await,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topics_split_into_namespace_and_base_name() {
        assert_eq!(split_topic("/arm/tcp_pose"), ("/arm", "tcp_pose"));
        assert_eq!(split_topic("/cell/arm/goal"), ("/cell/arm", "goal"));
        assert_eq!(split_topic("/probe"), ("/", "probe"));
    }
}
