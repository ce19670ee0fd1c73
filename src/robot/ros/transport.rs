//! The ways to reach a ROS robot. Each gives a roslibrust [`TopicProvider`], and the link
//! (`link.rs`) is written once against that trait; tests plug in roslibrust's mock.

use std::future::Future;

use roslibrust::TopicProvider;

use super::bridge::BridgeClient;
use super::config::{RosConfig, RosTransport};
use super::dds::{NodeError, Ros2Node};
use super::dialect::RosVersion;

/// Something that can open a connection to the ROS graph.
pub trait Transport: Send + Sync + 'static {
    /// The node handle. The link keeps it for as long as the connection lives: dropping the
    /// last handle shuts the ROS node down.
    type Ros: TopicProvider + Send + Sync + 'static;

    /// Connects once. The caller bounds it with the configured timeout.
    fn connect(&self) -> impl Future<Output = Result<Self::Ros, ConnectError>> + Send;

    /// Why a connection that was made is gone, when the transport can tell (a closed
    /// websocket); `None` while it is up or when only the silence of the poses can show it.
    fn lost(_ros: &Self::Ros) -> Option<String> {
        None
    }
}

/// Why a connection to the ROS graph was not made; the robot shows it as its reason.
#[derive(Debug, thiserror::Error)]
pub enum ConnectError {
    #[error("the ROS master at {master_uri} refused the node: {source}")]
    MasterRefused {
        master_uri: String,
        source: roslibrust::ros1::NodeError,
    },
    #[error("ROS 2: {source}")]
    Dds { source: NodeError },
    #[error("the rosbridge server at {url}: {source}")]
    Bridge {
        url: String,
        source: tokio_tungstenite::tungstenite::Error,
    },
}

/// Native ROS 1: registers a node with the ROS master and talks TCPROS to the publishers.
pub struct Ros1 {
    pub master_uri: String,
    pub node_name: String,
}

impl Transport for Ros1 {
    type Ros = roslibrust::ros1::NodeHandle;

    async fn connect(&self) -> Result<Self::Ros, ConnectError> {
        roslibrust::ros1::NodeHandle::new(&self.master_uri, &self.node_name)
            .await
            .map_err(|source| ConnectError::MasterRefused {
                master_uri: self.master_uri.clone(),
                source,
            })
    }
}

/// rosbridge v2 over a websocket, to a server in front of ROS `version`.
pub struct Rosbridge {
    pub url: String,
    pub version: RosVersion,
}

impl Transport for Rosbridge {
    type Ros = BridgeClient;

    async fn connect(&self) -> Result<Self::Ros, ConnectError> {
        BridgeClient::connect(&self.url, self.version)
            .await
            .map_err(|source| ConnectError::Bridge {
                url: self.url.clone(),
                source,
            })
    }

    fn lost(ros: &BridgeClient) -> Option<String> {
        ros.lost()
    }
}

/// Native ROS 2: a node of its own on DDS domain `domain_id`.
pub struct Ros2 {
    pub domain_id: u16,
    pub node_name: String,
}

impl Transport for Ros2 {
    type Ros = Ros2Node;

    async fn connect(&self) -> Result<Self::Ros, ConnectError> {
        Ros2Node::start(self.domain_id, self.node_name.trim_start_matches('/'))
            .map_err(|source| ConnectError::Dds { source })
    }
}

/// The ROS node name of robot `robot`: `uframe_` and the name with anything ROS does not allow
/// in a name replaced by `_`.
pub fn node_name(robot: &str) -> String {
    let cleaned: String = robot
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    format!("/uframe_{cleaned}")
}

/// Which transport a configuration asks for.
pub enum Configured {
    Ros1(Ros1),
    Ros2(Ros2),
    Rosbridge(Rosbridge),
}

impl Configured {
    pub fn from_config(config: &RosConfig) -> Self {
        match &config.transport {
            RosTransport::Ros1 { master_uri } => Self::Ros1(Ros1 {
                master_uri: master_uri.clone(),
                node_name: node_name(&config.name),
            }),
            RosTransport::Ros2 { domain_id } => Self::Ros2(Ros2 {
                domain_id: *domain_id,
                node_name: node_name(&config.name),
            }),
            RosTransport::Rosbridge { url, version } => Self::Rosbridge(Rosbridge {
                url: url.clone(),
                version: *version,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_names_are_valid_ros_names() {
        assert_eq!(node_name("sawyer-1"), "/uframe_sawyer_1");
        assert_eq!(node_name("cell 4.b"), "/uframe_cell_4_b");
    }
}
