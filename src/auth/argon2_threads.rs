//! The threads argon2 runs on: one per core, started once and kept for the life of the
//! process. Each hash or check takes 19 MiB for tens of milliseconds; on tokio's blocking pool
//! a flood of sign-ins spread that over dozens of short-lived threads, and the allocator's
//! per-thread arenas kept the memory after the flood (1000 failed sign-ins left the server at
//! 700 MB). On a fixed few threads the flood waits its turn and the memory stays bounded.

use std::panic::AssertUnwindSafe;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

type Job = Box<dyn FnOnce() + Send>;

/// No argon2 thread could be started (or all are gone): nothing can be hashed or checked.
#[derive(Debug, thiserror::Error)]
#[error("no thread is left to hash or check a password")]
pub struct NoArgon2Thread;

/// Runs `work` on one of the argon2 threads and waits for its result without blocking the
/// async runtime.
pub async fn on_argon2_thread<T: Send + 'static>(
    work: impl FnOnce() -> T + Send + 'static,
) -> Result<T, NoArgon2Thread> {
    let (answer, answered) = tokio::sync::oneshot::channel();
    let job: Job = Box::new(move || {
        let _ = answer.send(work());
    });
    jobs()
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
        .send(job)
        .map_err(|_| NoArgon2Thread)?;
    answered.await.map_err(|_| NoArgon2Thread)
}

fn jobs() -> &'static Mutex<Sender<Job>> {
    static JOBS: OnceLock<Mutex<Sender<Job>>> = OnceLock::new();
    JOBS.get_or_init(|| {
        let (sender, receiver) = channel::<Job>();
        let receiver = Arc::new(Mutex::new(receiver));
        let threads = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
        for n in 0..threads {
            let receiver = receiver.clone();
            let started = std::thread::Builder::new()
                .name(format!("argon2-{n}"))
                .spawn(move || work_off(&receiver));
            if let Err(e) = started {
                tracing::warn!(error = %e, "an argon2 thread did not start");
            }
        }
        Mutex::new(sender)
    })
}

/// Runs jobs until the sender is gone; a job that panics loses its answer, not the thread.
fn work_off(receiver: &Mutex<Receiver<Job>>) {
    loop {
        let next = receiver
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .recv();
        let Ok(job) = next else { return };
        let _ = std::panic::catch_unwind(AssertUnwindSafe(job));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn work_runs_on_a_named_argon2_thread() {
        let name = on_argon2_thread(|| std::thread::current().name().map(str::to_owned))
            .await
            .unwrap();
        assert!(name.unwrap().starts_with("argon2-"));
    }

    #[tokio::test]
    async fn a_job_that_panics_leaves_the_threads_working() {
        let lost = on_argon2_thread(|| panic!("a bad job")).await;
        assert!(lost.is_err());
        assert_eq!(on_argon2_thread(|| 2 + 2).await.unwrap(), 4);
    }
}
