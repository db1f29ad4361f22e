//! SIGINT and SIGTERM for a run: the first one raises the run's stop flag
//! (the engine then ends its source and the stages drain, so the run
//! directory is still written, marked interrupted); the exit code then says
//! which signal it was (130 / 143).

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::{Arc, Once};
use std::time::Duration;

/// The last signal received (0: none).
static RECEIVED: AtomicI32 = AtomicI32::new(0);
static INSTALL: Once = Once::new();

extern "C" fn on_signal(sig: libc::c_int) {
    // Only an atomic store: async-signal-safe.
    RECEIVED.store(sig, Ordering::SeqCst);
}

fn install() {
    INSTALL.call_once(|| {
        // SAFETY: the handler only stores into an atomic.
        unsafe {
            libc::signal(
                libc::SIGINT,
                on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t,
            );
            libc::signal(
                libc::SIGTERM,
                on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t,
            );
        }
    });
}

/// A stop flag raised when SIGINT or SIGTERM arrives (handlers installed on
/// the first call; a watcher thread polls every 20 ms).
pub fn stop_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    on_signal_do(move || f.store(true, Ordering::SeqCst));
    flag
}

/// Run `action` once, on a watcher thread, when SIGINT or SIGTERM arrives
/// (handlers installed on the first call; polled every 20 ms).
pub fn on_signal_do(action: impl FnOnce() + Send + 'static) {
    install();
    let _ = std::thread::Builder::new()
        .name("isac-signals".into())
        .spawn(move || {
            while RECEIVED.load(Ordering::SeqCst) == 0 {
                std::thread::sleep(Duration::from_millis(20));
            }
            tracing::warn!("signal received: stopping the source, draining the stages");
            action();
        });
}

/// The exit code a received signal asks for (130 SIGINT, 143 SIGTERM).
pub fn exit_code() -> Option<u8> {
    match RECEIVED.load(Ordering::SeqCst) {
        0 => None,
        s => Some(128u8.saturating_add(s as u8)),
    }
}
