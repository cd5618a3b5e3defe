//! A bounded pool of planning threads: `workers` threads and at most `queue` waiting jobs.
//!
//! Planning is CPU-bound and runs for milliseconds to seconds, so it stays off the async
//! runtime. tokio's blocking pool grows to hundreds of threads and queues without limit;
//! here a full queue is refused at once so the caller can answer RESOURCE_EXHAUSTED instead
//! of adding latency without bound.
//!
//! **Advanced API**: reached through [`crate::service::ServiceState`], public for the service
//! tests.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use thiserror::Error;

type Job = Box<dyn FnOnce() + Send + 'static>;

/// The pool refused a job.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum PoolError {
    /// Every worker is busy and the queue is full.
    #[error("all {workers} planning workers are busy and {queue} plans are waiting")]
    Full {
        /// Worker threads.
        workers: usize,
        /// Queue capacity.
        queue: usize,
    },
    /// The pool is shutting down.
    #[error("the planning pool is shut down")]
    Closed,
    /// The job ended without a value (it panicked).
    #[error("the worker failed")]
    Lost,
}

/// Counters shared with the workers.
#[derive(Debug, Default)]
struct Load {
    /// Jobs accepted and not yet started.
    queued: AtomicUsize,
    /// Jobs running.
    busy: AtomicUsize,
}

/// A fixed set of worker threads fed by a bounded queue.
#[derive(Debug)]
pub struct WorkerPool {
    sender: Mutex<Option<SyncSender<Job>>>,
    threads: Mutex<Vec<JoinHandle<()>>>,
    load: Arc<Load>,
    workers: usize,
    queue: usize,
}

impl WorkerPool {
    /// Starts `workers` (>= 1) threads with room for `queue` waiting jobs.
    pub fn new(workers: usize, queue: usize) -> Self {
        Self::named("trackplan-plan", workers, queue)
    }

    /// [`Self::new`] with threads named `{name}-{i}`.
    pub fn named(name: &str, workers: usize, queue: usize) -> Self {
        let workers = workers.max(1);
        let (sender, receiver) = sync_channel::<Job>(queue);
        let receiver = Arc::new(Mutex::new(receiver));
        let load = Arc::new(Load::default());
        let threads = (0..workers)
            .map(|i| {
                let receiver = receiver.clone();
                let load = load.clone();
                std::thread::Builder::new()
                    .name(format!("{name}-{i}"))
                    .spawn(move || work(&receiver, &load))
                    .expect("spawning a planning thread")
            })
            .collect();
        Self {
            sender: Mutex::new(Some(sender)),
            threads: Mutex::new(threads),
            load,
            workers,
            queue,
        }
    }

    /// Queues `job`, or refuses it at once when the queue is full.
    pub fn try_submit(&self, job: impl FnOnce() + Send + 'static) -> Result<(), PoolError> {
        let guard = self.sender.lock().unwrap_or_else(|e| e.into_inner());
        let sender = guard.as_ref().ok_or(PoolError::Closed)?;
        // Count first so a worker that starts the job at once never sees `queued` at zero.
        self.load.queued.fetch_add(1, Ordering::SeqCst);
        match sender.try_send(Box::new(job)) {
            Ok(()) => Ok(()),
            Err(e) => {
                self.load.queued.fetch_sub(1, Ordering::SeqCst);
                Err(match e {
                    TrySendError::Full(_) => PoolError::Full {
                        workers: self.workers,
                        queue: self.queue,
                    },
                    TrySendError::Disconnected(_) => PoolError::Closed,
                })
            }
        }
    }

    /// Worker threads.
    pub fn workers(&self) -> usize {
        self.workers
    }

    /// Queue capacity.
    pub fn queue_capacity(&self) -> usize {
        self.queue
    }

    /// Jobs waiting for a worker now.
    pub fn queued(&self) -> usize {
        self.load.queued.load(Ordering::SeqCst)
    }

    /// Jobs running now.
    pub fn busy(&self) -> usize {
        self.load.busy.load(Ordering::SeqCst)
    }

    /// Runs `job` on the pool and waits for its value without blocking the async runtime;
    /// refused at once when the queue is full. [`PoolError::Lost`] when the job panicked.
    pub async fn run<T: Send + 'static>(
        &self,
        job: impl FnOnce() -> T + Send + 'static,
    ) -> Result<T, PoolError> {
        let (tx, rx) = tokio::sync::oneshot::channel();
        self.try_submit(move || {
            let _ = tx.send(job());
        })?;
        rx.await.map_err(|_| PoolError::Lost)
    }

    /// Stops accepting jobs, lets the queued and running ones finish, and joins the threads.
    pub fn shutdown(&self) {
        self.sender.lock().unwrap_or_else(|e| e.into_inner()).take();
        let threads = std::mem::take(&mut *self.threads.lock().unwrap_or_else(|e| e.into_inner()));
        for t in threads {
            let _ = t.join();
        }
    }
}

impl Drop for WorkerPool {
    fn drop(&mut self) {
        self.shutdown();
    }
}

fn work(receiver: &Mutex<Receiver<Job>>, load: &Load) {
    loop {
        // Hold the lock only while taking a job, so the others can take the next one.
        let job = match receiver.lock().unwrap_or_else(|e| e.into_inner()).recv() {
            Ok(job) => job,
            Err(_) => return,
        };
        load.busy.fetch_add(1, Ordering::SeqCst);
        load.queued.fetch_sub(1, Ordering::SeqCst);
        // A panicking job must not take the worker with it; its caller sees the result
        // channel closed and answers INTERNAL.
        let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(job));
        load.busy.fetch_sub(1, Ordering::SeqCst);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc::channel;
    use std::time::Duration;

    #[test]
    fn a_full_queue_refuses_at_once_and_frees_up_when_work_ends() {
        let pool = WorkerPool::new(1, 1);
        let (release_tx, release_rx) = channel::<()>();
        let release_rx = Arc::new(Mutex::new(release_rx));
        let (started_tx, started_rx) = channel::<()>();
        let rx = release_rx.clone();
        pool.try_submit(move || {
            started_tx.send(()).unwrap();
            rx.lock().unwrap().recv().unwrap();
        })
        .unwrap();
        started_rx.recv_timeout(Duration::from_secs(5)).unwrap();
        // One waiting job fits; the next is refused.
        let rx = release_rx.clone();
        pool.try_submit(move || rx.lock().unwrap().recv().unwrap())
            .unwrap();
        assert_eq!(pool.busy(), 1);
        assert_eq!(pool.queued(), 1);
        assert_eq!(
            pool.try_submit(|| {}),
            Err(PoolError::Full {
                workers: 1,
                queue: 1
            })
        );
        release_tx.send(()).unwrap();
        release_tx.send(()).unwrap();
        pool.shutdown();
        assert_eq!(pool.busy(), 0);
        assert_eq!(pool.try_submit(|| {}), Err(PoolError::Closed));
    }

    #[test]
    fn a_panicking_job_leaves_the_worker_alive() {
        let pool = WorkerPool::new(1, 4);
        pool.try_submit(|| panic!("job failure")).unwrap();
        let (tx, rx) = channel();
        pool.try_submit(move || tx.send(42).unwrap()).unwrap();
        assert_eq!(rx.recv_timeout(Duration::from_secs(5)), Ok(42));
    }
}
