//! The frame pool: `frame_workers` threads of its own, started with the
//! server, computing `/api/frame/{cpi}`; a bounded queue in front of them.
//!
//! The threads are the pool's, not the runtime's blocking pool: tokio starts
//! a fresh blocking thread whenever a job arrives before the previous job's
//! thread has gone idle, so a burst of quick frames there grew the process
//! by up to its blocking cap. Here the thread count is fixed when the server
//! starts, and a burst of requests only fills the queue.

use crate::accept::ServerLimits;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};

/// One frame computation, run on a pool thread.
type Job = Box<dyn FnOnce() + Send + 'static>;

/// Name of the pool's threads.
pub const FRAME_THREAD_NAME: &str = "isac-frame";

/// The fixed pool computing frames, with its bounded queue.
pub(crate) struct FramePool {
    jobs: SyncSender<Job>,
    admitted: Arc<AtomicUsize>,
    limit: usize,
}

/// A place in the pool (computing or queued); freed on drop, which is when
/// its job has finished (or was never queued).
pub(crate) struct Ticket(Arc<AtomicUsize>);

impl Drop for Ticket {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

impl FramePool {
    /// Start `frame_workers` threads; they end when the pool is dropped
    /// (the queue's sender closes) and the job in hand is done.
    pub(crate) fn new(l: &ServerLimits) -> std::io::Result<FramePool> {
        let limit = l.frame_workers + l.frame_queue;
        let (tx, rx) = sync_channel::<Job>(limit);
        let rx = Arc::new(Mutex::new(rx));
        for i in 0..l.frame_workers {
            let rx = rx.clone();
            std::thread::Builder::new()
                .name(format!("{FRAME_THREAD_NAME}-{i}"))
                .spawn(move || work(&rx))?;
        }
        Ok(FramePool {
            jobs: tx,
            admitted: Arc::new(AtomicUsize::new(0)),
            limit,
        })
    }

    /// Queue `job` (it receives its ticket and drops it when done), or hand
    /// `job` back unrun as `Err` when the pool and its queue are full.
    pub(crate) fn submit<F>(&self, job: F) -> Result<(), F>
    where
        F: FnOnce(Ticket) + Send + 'static,
    {
        if self.admitted.fetch_add(1, Ordering::SeqCst) >= self.limit {
            self.admitted.fetch_sub(1, Ordering::SeqCst);
            return Err(job);
        }
        let ticket = Ticket(self.admitted.clone());
        // The channel holds `limit` jobs and at most `limit` tickets exist,
        // so an admitted job always fits, and the workers outlive the pool's
        // sender. Were it refused anyway, the job is dropped unrun: its
        // ticket frees its place and its reply channel closes, which the
        // caller answers as an error.
        if let Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) =
            self.jobs.try_send(Box::new(move || job(ticket)))
        {
            tracing::error!("dashboard: frame pool refused an admitted job");
        }
        Ok(())
    }

    /// Frame requests computing or queued now.
    pub(crate) fn in_flight(&self) -> usize {
        self.admitted.load(Ordering::SeqCst)
    }
}

/// A worker: run jobs until the queue closes. A job that panics ends only
/// itself (its reply channel closes); the worker takes the next.
fn work(rx: &Mutex<Receiver<Job>>) {
    loop {
        let job = {
            let rx = rx.lock().unwrap_or_else(|p| p.into_inner());
            match rx.recv() {
                Ok(job) => job,
                Err(_) => return,
            }
        };
        if std::panic::catch_unwind(std::panic::AssertUnwindSafe(job)).is_err() {
            tracing::error!("dashboard: a frame computation panicked");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc::channel;
    use std::time::Duration;

    fn limits(workers: usize, queue: usize) -> ServerLimits {
        ServerLimits {
            frame_workers: workers,
            frame_queue: queue,
            ..ServerLimits::default()
        }
    }

    #[test]
    fn jobs_beyond_the_workers_and_queue_are_handed_back() {
        let pool = FramePool::new(&limits(1, 2)).unwrap();
        let (gate_tx, gate_rx) = channel::<()>();
        let gate = Arc::new(Mutex::new(gate_rx));
        // One job computing (held on the gate) and two queued fill it.
        for _ in 0..3 {
            let g = gate.clone();
            assert!(pool
                .submit(move |_t| {
                    let _ = g.lock().unwrap().recv();
                })
                .is_ok());
        }
        assert_eq!(pool.in_flight(), 3);
        assert!(pool.submit(|_t| {}).is_err(), "a fourth job fits nowhere");
        assert_eq!(pool.in_flight(), 3, "the refused job holds no place");
        for _ in 0..3 {
            gate_tx.send(()).unwrap();
        }
        let (done_tx, done_rx) = channel();
        // Submitted once a place is free; it runs after the three.
        let mut job = Some(move |_t| done_tx.send(()).unwrap());
        for _ in 0..200 {
            match pool.submit(job.take().unwrap()) {
                Ok(()) => break,
                Err(j) => {
                    job = Some(j);
                    std::thread::sleep(Duration::from_millis(5));
                }
            }
        }
        assert!(job.is_none(), "a place was never freed");
        done_rx.recv_timeout(Duration::from_secs(10)).unwrap();
    }

    #[test]
    fn a_panicking_job_leaves_its_worker_serving() {
        let pool = FramePool::new(&limits(1, 1)).unwrap();
        let (tx, rx) = channel::<u8>();
        let tx2 = tx.clone();
        pool.submit(move |_t| {
            let _keep = tx2;
            panic!("frame failed");
        })
        .ok()
        .unwrap();
        pool.submit(move |t| {
            drop(t);
            tx.send(7).unwrap()
        })
        .ok()
        .unwrap();
        assert_eq!(rx.recv_timeout(Duration::from_secs(10)).unwrap(), 7);
        // The panicking job's place was freed as it unwound, the second's
        // before it answered.
        assert_eq!(pool.in_flight(), 0);
    }
}
