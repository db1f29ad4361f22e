//! `isac c2`: the SAPIENT mock fusion node (serve until SIGINT / SIGTERM),
//! or `isac c2 --check FILE` to re-validate a recorded `sapient.capture`.
//!
//! Exit status when serving: 0 after a clean stop with nothing lost; on
//! SIGINT 130 and on SIGTERM 143, with the capture, JSONL and summary still
//! written (the files are flushed after every frame); non-zero (an error)
//! when a capture or JSONL write failed. `--check` fails on any validation
//! error, an empty file or a frame cut short (naming its byte offset).

use anyhow::{Context, Result};
use isac_sapient::{check_capture, run_until_signal, FusionConfig, FusionSummary};
use std::path::PathBuf;

/// `println!` that ignores a closed stdout.
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// Arguments of `isac c2`.
#[derive(Debug, clap::Args)]
pub struct C2Args {
    /// Address to listen on for edge nodes (ASMs).
    #[arg(long, default_value = "127.0.0.1:9100")]
    listen: String,
    /// Write the exact received bytes here (e.g. sapient.capture).
    #[arg(long)]
    capture: Option<PathBuf>,
    /// Write one decoded JSON line per frame here (e.g. sapient.jsonl).
    #[arg(long)]
    jsonl: Option<PathBuf>,
    /// Write the summary as JSON here when the node stops (also on a signal).
    #[arg(long, value_name = "FILE")]
    summary: Option<PathBuf>,
    /// Largest accepted frame payload, bytes.
    #[arg(long, default_value_t = 1 << 20)]
    max_frame: usize,
    /// Close a connection silent this long between frames, s.
    #[arg(long, default_value_t = FusionConfig::default().idle_timeout_s)]
    idle_timeout_s: f64,
    /// Close a connection whose frame takes longer than this from its first
    /// byte to its last, s.
    #[arg(long, default_value_t = FusionConfig::default().frame_timeout_s)]
    frame_timeout_s: f64,
    /// Simultaneous connections (at the cap the oldest unregistered one is
    /// evicted; if all have registered, the new one is refused).
    #[arg(long, default_value_t = FusionConfig::default().max_connections)]
    max_connections: usize,
    /// Re-validate this capture file instead of listening.
    #[arg(long, value_name = "FILE")]
    check: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

/// Run `isac c2`.
pub fn c2(rt: &isac_runtime::rt::Handle, a: C2Args) -> Result<()> {
    if let Some(path) = &a.check {
        let summary = check_capture(path, a.max_frame)
            .with_context(|| format!("reading {}", path.display()))?;
        report(&a, &summary)?;
        if summary.validation_error_count > 0 {
            let first = summary
                .validation_errors
                .iter()
                .find(|e| e.error.starts_with("framing") || e.error.starts_with("capture"))
                .or(summary.validation_errors.first())
                .map(|e| format!(" (first: {})", e.error))
                .unwrap_or_default();
            anyhow::bail!(
                "{}: {} validation errors{first}",
                path.display(),
                summary.validation_error_count
            );
        }
        return Ok(());
    }
    let cfg = FusionConfig {
        max_frame: a.max_frame,
        capture: a.capture.clone(),
        jsonl: a.jsonl.clone(),
        idle_timeout_s: a.idle_timeout_s,
        frame_timeout_s: a.frame_timeout_s,
        max_connections: a.max_connections,
        ..FusionConfig::default()
    };
    cfg.validate()
        .map_err(|e| anyhow::anyhow!("isac c2: {e}"))?;
    let (summary, signal) = run_until_signal(rt, &a.listen, cfg, |addr| {
        eprintln!("fusion node listening on {addr} (Ctrl-C or SIGTERM to stop)")
    })
    .with_context(|| format!("fusion node on {}", a.listen))?;
    report(&a, &summary)?;
    if summary.write_errors > 0 {
        anyhow::bail!(
            "{} capture/JSONL write errors; the recording is incomplete (first: {})",
            summary.write_errors,
            summary.first_write_error.as_deref().unwrap_or("?")
        );
    }
    use std::io::Write as _;
    let _ = std::io::stdout().flush();
    eprintln!("fusion node stopped by {signal:?}; capture and summary written");
    std::process::exit(signal.exit_code());
}

/// Print the summary and write it to `--summary` if asked.
fn report(a: &C2Args, s: &FusionSummary) -> Result<()> {
    if let Some(p) = &a.summary {
        let text = serde_json::to_string_pretty(s)? + "\n";
        std::fs::write(p, text).with_context(|| format!("{}: cannot write", p.display()))?;
    }
    if a.json {
        outln!("{}", serde_json::to_string_pretty(s)?);
    } else {
        print_summary(s);
    }
    Ok(())
}

fn print_summary(s: &FusionSummary) {
    outln!(
        "frames {} ({} bytes), connections {} (refused {}, evicted {})",
        s.frames,
        s.bytes,
        s.connections,
        s.refused_connections,
        s.evicted_connections
    );
    for (ty, n) in &s.messages_by_type {
        outln!("  {ty:<18} {n}");
    }
    outln!(
        "registrations accepted {} rejected {}; nodes {}; distinct object ids {}",
        s.registrations_accepted,
        s.registrations_rejected,
        s.node_ids.len(),
        s.distinct_object_ids
    );
    if s.closed_count > 0 {
        let kinds: Vec<String> = s
            .closed_by_kind
            .iter()
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        outln!(
            "connections closed abnormally: {} ({})",
            s.closed_count,
            kinds.join(", ")
        );
    }
    for c in &s.closed {
        outln!("  closed: {c}");
    }
    outln!("write errors: {}", s.write_errors);
    outln!("validation errors: {}", s.validation_error_count);
    for e in s.validation_errors.iter().take(50) {
        outln!(
            "  frame {:?} conn {} {}: {}",
            e.frame,
            e.conn,
            e.message_type.as_deref().unwrap_or("?"),
            e.error
        );
    }
}
