//! The application's one tokio runtime.
//!
//! Every service (E2 node and xApp, SAPIENT ASM and fusion node, the
//! dashboard) spawns its tasks onto a [`Handle`] it is given; none builds a
//! runtime of its own. The runtime is built once per process, on the first
//! call to [`AppRuntime::get`] (the CLI makes that call at the top of
//! `main`), with [`WORKER_THREADS`] named workers, and lives until the
//! process ends.
//!
//! The services' synchronous wrappers block the calling thread on the
//! runtime ([`block_on`]); that is only allowed from a plain thread. From
//! inside the runtime it returns [`RuntimeError::InsideRuntime`] instead
//! of panicking.

use crate::RuntimeError;
use std::future::Future;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};
pub use tokio::runtime::Handle;

/// Worker threads of the application runtime: the services are I/O bound
/// and the chain's stages run on threads of their own.
pub const WORKER_THREADS: usize = 2;

/// Upper bound of the runtime's blocking-thread pool (`spawn_blocking`
/// work; the dashboard's frame pool has fixed threads of its own).
pub const MAX_BLOCKING_THREADS: usize = 8;

/// Name of the runtime's threads (workers and blocking pool).
pub const THREAD_NAME: &str = "isac-rt";

static BUILT: AtomicUsize = AtomicUsize::new(0);
static APP: OnceLock<AppRuntime> = OnceLock::new();
static BUILDING: Mutex<()> = Mutex::new(());

/// The process's one multi-thread tokio runtime.
#[derive(Debug)]
pub struct AppRuntime {
    rt: tokio::runtime::Runtime,
}

impl AppRuntime {
    /// The process's runtime, built on the first call (later calls return
    /// the same one).
    pub fn get() -> Result<&'static AppRuntime, RuntimeError> {
        if let Some(app) = APP.get() {
            return Ok(app);
        }
        let _building = BUILDING.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(app) = APP.get() {
            return Ok(app);
        }
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(WORKER_THREADS)
            .max_blocking_threads(MAX_BLOCKING_THREADS)
            .thread_name(THREAD_NAME)
            .enable_all()
            .build()
            .map_err(|e| RuntimeError::io("build the tokio runtime", e))?;
        BUILT.fetch_add(1, Ordering::SeqCst);
        Ok(APP.get_or_init(|| AppRuntime { rt }))
    }

    /// A handle to spawn onto (cheap to clone).
    pub fn handle(&self) -> &Handle {
        self.rt.handle()
    }
}

/// A handle of the process's runtime ([`AppRuntime::get`]).
pub fn handle() -> Result<Handle, RuntimeError> {
    Ok(AppRuntime::get()?.handle().clone())
}

/// How many tokio runtimes this process has built through this module (one
/// once anything has asked for it; never more).
pub fn runtimes_built() -> usize {
    BUILT.load(Ordering::SeqCst)
}

/// Whether the calling thread is inside a tokio runtime.
pub fn inside_runtime() -> bool {
    Handle::try_current().is_ok()
}

/// [`RuntimeError::InsideRuntime`] naming `what` when called from inside a
/// runtime, for a synchronous wrapper to check before it blocks.
pub fn ensure_outside(what: &str) -> Result<(), RuntimeError> {
    if inside_runtime() {
        return Err(RuntimeError::InsideRuntime { what: what.into() });
    }
    Ok(())
}

/// Run `fut` on `handle`, blocking the calling thread until it completes.
/// From inside a runtime (where tokio would panic) it returns
/// [`RuntimeError::InsideRuntime`] naming `what` and `fut` is not run.
pub fn block_on<F: Future>(handle: &Handle, what: &str, fut: F) -> Result<F::Output, RuntimeError> {
    ensure_outside(what)?;
    Ok(handle.block_on(fut))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn one_runtime_however_often_it_is_asked_for() {
        let threads: Vec<_> = (0..4).map(|_| std::thread::spawn(handle)).collect();
        for t in threads {
            t.join().expect("thread").expect("runtime");
        }
        let a = AppRuntime::get().expect("runtime") as *const AppRuntime;
        let b = AppRuntime::get().expect("runtime") as *const AppRuntime;
        assert_eq!(a, b);
        assert_eq!(runtimes_built(), 1);
    }

    #[test]
    fn blocking_from_a_plain_thread_runs_the_future_on_the_runtime() {
        let h = handle().expect("runtime");
        let name = block_on(&h, "test", async {
            tokio::spawn(async { std::thread::current().name().map(str::to_owned) })
                .await
                .expect("task")
        })
        .expect("outside the runtime");
        assert_eq!(name.as_deref(), Some(THREAD_NAME));
        let slept = block_on(&h, "test", async {
            tokio::time::sleep(Duration::from_millis(1)).await;
            true
        })
        .expect("timers are enabled");
        assert!(slept);
    }

    #[test]
    fn blocking_from_inside_the_runtime_is_an_error_not_a_panic() {
        let h = handle().expect("runtime");
        let inner = h.clone();
        let r = block_on(&h, "outer", async move {
            tokio::spawn(async move { block_on(&inner, "inner call", async { 1 }) })
                .await
                .expect("task did not panic")
        })
        .expect("outer is on a plain thread");
        let e = r.expect_err("nested block_on refused");
        assert!(matches!(e, RuntimeError::InsideRuntime { ref what } if what == "inner call"));
        assert!(e.to_string().contains("inner call"), "{e}");
        assert!(ensure_outside("x").is_ok());
    }
}
