//! The dashboard in a real browser: `isac run --dashboard` on a free
//! loopback port, Debian's headless chromium loads the page during the run,
//! and the DOM shows the confirmed tracks of every CPI as the run recorded
//! them (the most at once, the CPI they were first reached, the distinct
//! ids), and a screenshot is kept under target/test-artifacts/. Needs
//! `chromium`: fails in CI without it, skips locally with the reason.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn chromium() -> Option<PathBuf> {
    for name in ["chromium", "chromium-browser"] {
        for dir in std::env::var("PATH").unwrap_or_default().split(':') {
            let p = Path::new(dir).join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

fn artifacts() -> PathBuf {
    let target = std::env::var("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|_| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target"));
    let d = target.join("test-artifacts");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Kill (by its own id) a child still running when the test ends.
struct Reap(Child);

impl Drop for Reap {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}

/// Run chromium with `args` on `url`, at most `limit`; its stdout.
fn browse(chrome: &Path, args: &[&str], url: &str, limit: Duration) -> String {
    let profile = tempfile::tempdir().unwrap();
    let child = Command::new(chrome)
        .args([
            "--headless",
            "--disable-gpu",
            "--no-sandbox",
            "--no-first-run",
            "--disable-dev-shm-usage",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(args)
        .arg(url)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("chromium starts");
    let mut child = Reap(child);
    let mut out = child.0.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut out, &mut s).ok();
        s
    });
    let t0 = Instant::now();
    loop {
        if child.0.try_wait().unwrap().is_some() {
            break;
        }
        assert!(
            t0.elapsed() < limit,
            "chromium did not finish in {limit:?} (args {args:?})"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    reader.join().unwrap()
}

/// The text of the element with `id` in a dumped DOM.
fn text_of(dom: &str, id: &str) -> Option<String> {
    let at = dom.find(&format!("id=\"{id}\""))?;
    let open = at + dom[at..].find('>')? + 1;
    let close = open + dom[open..].find('<')?;
    Some(dom[open..close].to_string())
}

#[test]
fn the_page_of_a_live_run_shows_its_tracks_cpi_by_cpi() {
    let Some(chrome) = chromium() else {
        if std::env::var_os("CI").is_some() {
            panic!("chromium is not installed: CI must run the browser test (.ci/run installs it)");
        }
        eprintln!("SKIP the_page_of_a_live_run_shows_its_tracks_cpi_by_cpi: no chromium on PATH (apt-get install chromium)");
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let scenario = format!(
        "{}/../../scenarios/paper-3uav.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let child = Command::new(env!("CARGO_BIN_EXE_isac"))
        .args(["run", &scenario, "--out"])
        .arg(tmp.path().join("run"))
        .args([
            "--dashboard",
            "127.0.0.1:0",
            "--dashboard-wait",
            "--dashboard-hold",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut isac = Reap(child);
    let mut lines = BufReader::new(isac.0.stderr.take().unwrap()).lines();
    let url = loop {
        let l = lines
            .next()
            .expect("isac printed its dashboard address")
            .unwrap();
        if let Some(rest) = l.strip_prefix("dashboard: http://") {
            break format!("http://{}", rest.split_whitespace().next().unwrap());
        }
    };
    // Keep draining stderr so the run never blocks on a full pipe.
    let drain = std::thread::spawn(move || lines.map_while(Result::ok).collect::<Vec<_>>());

    // The page connects (the run starts then), receives every CPI and the
    // end of the run, which closes its event stream; then virtual time runs.
    let dom = browse(
        &chrome,
        &["--virtual-time-budget=4000", "--dump-dom"],
        &url,
        Duration::from_secs(240),
    );
    // What the run itself recorded, CPI by CPI.
    let run_dir = tmp.path().join("run");
    let csv = std::fs::read_to_string(run_dir.join("metrics_per_cpi.csv")).unwrap();
    let confirmed: Vec<usize> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(4).unwrap().parse().unwrap())
        .collect();
    let run_max = *confirmed.iter().max().unwrap();
    let run_first = confirmed.iter().position(|&c| c == run_max).unwrap();
    let ids: std::collections::BTreeSet<String> =
        std::fs::read_to_string(run_dir.join("tracks.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .filter(|l| l.split(',').nth(8) == Some("confirmed"))
            .map(|l| l.split(',').nth(1).unwrap().to_string())
            .collect();
    assert!(run_max >= 1, "the run confirmed no track");

    // The page saw every CPI as it was done: the most confirmed tracks its
    // table held at once, and the CPI where it first held them, are the run's.
    let max_confirmed: usize = text_of(&dom, "max-confirmed")
        .expect("the page has its track counters")
        .parse()
        .unwrap();
    assert_eq!(
        max_confirmed, run_max,
        "the track table showed {max_confirmed} confirmed tracks at most; the run had {run_max}"
    );
    let at = dom.find("id=\"max-confirmed\"").unwrap();
    let tag = &dom[dom[..at].rfind('<').unwrap()..at + dom[at..].find('>').unwrap()];
    let cpi: usize = tag
        .split("data-cpi=\"")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no data-cpi in {tag}"));
    assert_eq!(cpi, run_first, "first CPI with {run_max} confirmed tracks");
    let seen: usize = text_of(&dom, "seen-count").unwrap().parse().unwrap();
    assert_eq!(
        seen,
        ids.len(),
        "distinct confirmed track ids: page {seen}, run {ids:?}"
    );
    assert_eq!(text_of(&dom, "status").as_deref(), Some("run complete"));
    // Every CPI's metric row reached the page, the last one included
    // (it comes with the final frame), CPIs numbered from 0 as in the files.
    let attr = |id: &str, name: &str| -> Option<String> {
        let at = dom.find(&format!("id=\"{id}\""))?;
        let tag = &dom[dom[..at].rfind('<')?..at + dom[at..].find('>')?];
        Some(
            tag.split(&format!("{name}=\""))
                .nth(1)?
                .split('"')
                .next()?
                .to_string(),
        )
    };
    let rows: usize = attr("metrics", "data-rows")
        .expect("the metrics canvas counts its rows")
        .parse()
        .unwrap();
    assert_eq!(
        rows,
        confirmed.len(),
        "metric rows on the page against the run's"
    );
    let last = confirmed.len() - 1;
    assert_eq!(attr("metrics", "data-last-cpi"), Some(last.to_string()));
    let header = text_of(&dom, "cpi").unwrap();
    assert!(
        header.starts_with(&format!("CPI {last} of 0-{last}")),
        "{header}"
    );
    // `isac run` is not paced: the header does not claim a live run.
    assert_eq!(
        text_of(&dom, "mode").as_deref(),
        Some("batch run, finished")
    );
    assert!(dom.contains("class=\"track\""), "track rows in the table");

    // A screenshot of the page (the run is over; the page stays up with --dashboard-hold).
    let shot = artifacts().join("dashboard.png");
    let _ = std::fs::remove_file(&shot);
    browse(
        &chrome,
        &[
            "--virtual-time-budget=4000",
            "--window-size=1600,1000",
            &format!("--screenshot={}", shot.display()),
        ],
        &url,
        Duration::from_secs(240),
    );
    let png = std::fs::read(&shot).expect("chromium wrote the screenshot");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(png.len() > 20_000, "screenshot of {} bytes", png.len());

    // Ctrl-C ends the held dashboard; the run directory is complete.
    // SAFETY: kill(2) on our own child's pid with SIGINT.
    unsafe {
        libc::kill(isac.0.id() as i32, libc::SIGINT);
    }
    let status = isac.0.wait().unwrap();
    let log = drain.join().unwrap();
    assert!(status.success(), "isac exited {status}: {log:?}");
    assert!(tmp.path().join("run/summary.json").is_file());
    eprintln!("screenshot: {}", shot.display());
}
