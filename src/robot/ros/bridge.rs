//! uframe's own rosbridge v2 client: one websocket, the topic operations the backend needs
//! (subscribe, advertise, publish), behind roslibrust's [`TopicProvider`] so the link is the
//! same as on native ROS 1.
//!
//! Its own rather than roslibrust's because the backend must know what roslibrust's keeps to
//! itself: when the websocket closes ([`BridgeClient::lost`], so the robot says so instead of
//! blaming the driver), and which message was unreadable and why (a `null` where a number
//! belongs is refused with its reason, not dropped with a log line uframe never sees). It
//! does not reconnect by itself: the link rebuilds the connection, with its backoff.

use std::collections::HashMap;
use std::marker::PhantomData;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use futures::{SinkExt, StreamExt};
use roslibrust::{Error, Publish, RosMessageType, Subscribe, ToGlobalTopicName, TopicProvider};
use serde_json::{Value, json};
use tokio::sync::{mpsc, watch};
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::error::{Error as WsError, ProtocolError};

use super::dialect::{self, RosVersion};

/// Messages waiting for a slow reader; beyond this the oldest are dropped (only the latest
/// reading matters).
const QUEUE: usize = 64;

type Subscriptions = Mutex<HashMap<String, Vec<(u64, mpsc::Sender<Value>)>>>;

/// A connection to a rosbridge server. Clones share it; it closes when the last one (and the
/// last publisher and subscriber made from it) is dropped.
#[derive(Clone)]
pub struct BridgeClient {
    inner: Arc<Inner>,
}

struct Inner {
    version: RosVersion,
    outgoing: mpsc::UnboundedSender<Message>,
    subscriptions: Arc<Subscriptions>,
    next_id: AtomicU64,
    closed: watch::Receiver<Option<String>>,
    reader: tokio::task::JoinHandle<()>,
}

impl Drop for Inner {
    fn drop(&mut self) {
        self.reader.abort();
    }
}

impl BridgeClient {
    /// Opens the websocket to the rosbridge server at `url`, which fronts ROS `version`.
    pub async fn connect(url: &str, version: RosVersion) -> Result<Self, WsError> {
        let (socket, _) = tokio_tungstenite::connect_async(url).await?;
        let (mut sink, mut stream) = socket.split();
        let (outgoing, mut queued) = mpsc::unbounded_channel::<Message>();
        let (closed_tx, closed) = watch::channel(None);
        let closed_tx = Arc::new(closed_tx);
        let subscriptions: Arc<Subscriptions> = Arc::default();

        let writer_closed = closed_tx.clone();
        let writer_url = format!("the rosbridge server at {url}");
        tokio::spawn(async move {
            while let Some(message) = queued.recv().await {
                if let Err(e) = sink.send(message).await {
                    writer_closed.send_if_modified(|closed| {
                        close_once(closed, format!("the websocket to {writer_url} failed: {e}"))
                    });
                    return;
                }
            }
            // Every handle is gone: say goodbye.
            let _ = sink.send(Message::Close(None)).await;
        });

        let reader_subscriptions = subscriptions.clone();
        let reader_url = format!("the rosbridge server at {url}");
        let reader = tokio::spawn(async move {
            let why = loop {
                match stream.next().await {
                    Some(Ok(Message::Text(text))) => {
                        dispatch(&reader_url, &reader_subscriptions, &text);
                    }
                    Some(Ok(Message::Close(frame))) => {
                        let said = frame
                            .map(|f| format!(" ({})", f.reason))
                            .filter(|s| s != " ()")
                            .unwrap_or_default();
                        break format!("{reader_url} closed the websocket{said}");
                    }
                    Some(Ok(_)) => {}
                    Some(Err(WsError::Protocol(ProtocolError::ResetWithoutClosingHandshake))) => {
                        break format!(
                            "{reader_url} dropped the websocket without closing it (the server \
                             stopped, or the network to it is down)"
                        );
                    }
                    Some(Err(e)) => break format!("the websocket to {reader_url} failed: {e}"),
                    None => break format!("the websocket to {reader_url} closed"),
                }
            };
            closed_tx.send_if_modified(|closed| close_once(closed, why));
        });

        Ok(Self {
            inner: Arc::new(Inner {
                version,
                outgoing,
                subscriptions,
                next_id: AtomicU64::new(1),
                closed,
                reader,
            }),
        })
    }

    /// Why the websocket is closed; `None` while it is open.
    pub fn lost(&self) -> Option<String> {
        self.inner.closed.borrow().clone()
    }

    fn send(&self, op: Value) -> Result<(), Error> {
        if self.lost().is_some() {
            return Err(Error::Disconnected);
        }
        self.inner
            .outgoing
            .send(Message::Text(op.to_string()))
            .map_err(|_| Error::Disconnected)
    }

    fn type_name<T: RosMessageType>(&self) -> String {
        dialect::type_name(T::DESCRIPTION.ros_type_name, self.inner.version)
    }
}

fn close_once(closed: &mut Option<String>, why: String) -> bool {
    let first = closed.is_none();
    if first {
        *closed = Some(why);
    }
    first
}

/// Hands a message from the server to the subscribers of its topic; says what the server
/// reports (an unknown type, a topic it cannot subscribe to) in uframe's log.
fn dispatch(server: &str, subscriptions: &Subscriptions, text: &str) {
    let Ok(mut op) = serde_json::from_str::<Value>(text) else {
        tracing::warn!(%server, "it sent something that is not JSON; ignored");
        return;
    };
    match op["op"].as_str() {
        Some("publish") => {
            let (Some(topic), Some(msg)) = (
                op["topic"].as_str().map(str::to_owned),
                op.get_mut("msg").map(Value::take),
            ) else {
                tracing::warn!(%server, "it published without a topic or a msg; ignored");
                return;
            };
            let subscriptions = subscriptions.lock().unwrap_or_else(PoisonError::into_inner);
            for (_, queue) in subscriptions.get(&topic).into_iter().flatten() {
                // A full queue means a slow reader: it gets the newer messages later.
                let _ = queue.try_send(msg.clone());
            }
        }
        Some("status") => {
            tracing::warn!(%server, level = %op["level"], msg = %op["msg"], "status from the rosbridge server");
        }
        _ => {}
    }
}

impl TopicProvider for BridgeClient {
    type Publisher<T: RosMessageType> = BridgePublisher<T>;
    type Subscriber<T: RosMessageType> = BridgeSubscriber<T>;

    async fn advertise<T: RosMessageType>(
        &self,
        topic: impl ToGlobalTopicName,
    ) -> Result<BridgePublisher<T>, Error> {
        let topic = String::from(topic.to_global_name()?);
        let type_name = self.type_name::<T>();
        self.send(json!({"op": "advertise", "topic": topic, "type": type_name}))?;
        Ok(BridgePublisher {
            client: self.clone(),
            topic,
            type_name,
            _type: PhantomData,
        })
    }

    async fn subscribe<T: RosMessageType>(
        &self,
        topic: impl ToGlobalTopicName,
    ) -> Result<BridgeSubscriber<T>, Error> {
        let topic = String::from(topic.to_global_name()?);
        let id = self.inner.next_id.fetch_add(1, Ordering::Relaxed);
        let (queue, messages) = mpsc::channel(QUEUE);
        self.inner
            .subscriptions
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .entry(topic.clone())
            .or_default()
            .push((id, queue));
        let subscriber = BridgeSubscriber {
            client: self.clone(),
            topic,
            id,
            messages,
            _type: PhantomData,
        };
        self.send(json!({
            "op": "subscribe", "topic": subscriber.topic, "type": self.type_name::<T>(),
        }))?;
        Ok(subscriber)
    }
}

/// Publishes on one topic; unadvertises it when dropped.
pub struct BridgePublisher<T> {
    client: BridgeClient,
    topic: String,
    type_name: String,
    _type: PhantomData<fn(T)>,
}

impl<T: RosMessageType> Publish<T> for BridgePublisher<T> {
    async fn publish(&self, data: &T) -> Result<(), Error> {
        let msg =
            serde_json::to_value(data).map_err(|e| Error::SerializationError(e.to_string()))?;
        self.client.send(json!({
            "op": "publish",
            "topic": self.topic,
            "type": self.type_name,
            "msg": dialect::outgoing(msg, self.client.inner.version),
        }))
    }
}

impl<T> Drop for BridgePublisher<T> {
    fn drop(&mut self) {
        let _ = self
            .client
            .send(json!({"op": "unadvertise", "topic": self.topic}));
    }
}

/// The messages of one topic; unsubscribes when dropped.
pub struct BridgeSubscriber<T> {
    client: BridgeClient,
    topic: String,
    id: u64,
    messages: mpsc::Receiver<Value>,
    _type: PhantomData<fn() -> T>,
}

impl<T: RosMessageType> Subscribe<T> for BridgeSubscriber<T> {
    /// The next message; a [`Error::SerializationError`] with the reason for one that cannot
    /// be read. Once the websocket has closed it waits for ever: the link sees
    /// [`BridgeClient::lost`] and drops the connection.
    async fn next(&mut self) -> Result<T, Error> {
        let Some(msg) = self.messages.recv().await else {
            return std::future::pending().await;
        };
        let msg =
            dialect::incoming(msg, self.client.inner.version).map_err(Error::SerializationError)?;
        serde_json::from_value(msg).map_err(|e| {
            Error::SerializationError(format!(
                "the message is not a {}: {e}",
                self.client.type_name::<T>()
            ))
        })
    }
}

impl<T> Drop for BridgeSubscriber<T> {
    fn drop(&mut self) {
        let last = {
            let mut subscriptions = self
                .client
                .inner
                .subscriptions
                .lock()
                .unwrap_or_else(PoisonError::into_inner);
            let ours = subscriptions.get_mut(&self.topic);
            let left = ours.map(|subs| {
                subs.retain(|(id, _)| *id != self.id);
                subs.len()
            });
            if left == Some(0) {
                subscriptions.remove(&self.topic);
            }
            left == Some(0)
        };
        if last {
            let _ = self
                .client
                .send(json!({"op": "unsubscribe", "topic": self.topic}));
        }
    }
}
