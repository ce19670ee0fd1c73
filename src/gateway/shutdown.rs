//! The server's stop signal, for responses that would otherwise never end: a live stream
//! (server-sent events) is open for as long as its capture screen is, and graceful shutdown
//! waits for every response to finish. Each stream ends when the signal is given.

use futures::{Stream, StreamExt};
use tokio::sync::watch;

/// Gives the stop signal (held by the running server).
pub struct ShutdownTrigger(watch::Sender<bool>);

/// Waits for the stop signal; cheap to clone, one per stream.
#[derive(Clone)]
pub struct Shutdown(watch::Receiver<bool>);

/// A new signal, not given yet.
pub fn shutdown_signal() -> (ShutdownTrigger, Shutdown) {
    let (sender, receiver) = watch::channel(false);
    (ShutdownTrigger(sender), Shutdown(receiver))
}

impl ShutdownTrigger {
    /// Tells every stream and the listener to stop.
    pub fn trigger(&self) {
        self.0.send_replace(true);
    }
}

impl Shutdown {
    /// Resolves once the signal is given (or its trigger is gone: nobody can give it any more,
    /// so the server is going away).
    pub async fn signalled(mut self) {
        let _ = self.0.wait_for(|stopping| *stopping).await;
    }

    /// `stream` until the signal is given, then its end.
    pub fn ends<S: Stream>(&self, stream: S) -> impl Stream<Item = S::Item> + use<S> {
        stream.take_until(Box::pin(self.clone().signalled()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn a_stream_ends_when_the_signal_is_given() {
        let (trigger, shutdown) = shutdown_signal();
        let mut stream = Box::pin(shutdown.ends(futures::stream::pending::<()>()));
        trigger.trigger();
        assert_eq!(stream.next().await, None);
    }

    #[tokio::test]
    async fn a_dropped_trigger_counts_as_the_signal() {
        let (trigger, shutdown) = shutdown_signal();
        drop(trigger);
        shutdown.signalled().await;
    }
}
