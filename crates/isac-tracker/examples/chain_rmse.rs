//! Track accuracy of `isac run` output in measurement space, beside the
//! paper's single-target reference (8.7 m, 0.44 m/s, 7.0 deg, 2.6 ids).
//!
//! `cargo run --release -p isac-tracker --example chain_rmse -- SCENARIO.toml RUN_DIR...`
//!
//! Per run directory it reads `truth.csv` and `tracks.jsonl`. In every frame
//! each present target takes the nearest (horizontal) confirmed track within
//! 20 m (the scorer's gate), one track per target, nearest pairs first.
//! Both states are mapped through the scenario's bistatic geometry to
//! (total range, range rate, cone azimuth); the errors give per-target RMSE.
//! Identifiers: distinct confirmed track ids so attributed to the target.

use isac_scenario::Scenario;
use isac_types::{BistaticGeometry, TrackRecord, TrackStatus, Vec3};
use std::collections::{BTreeMap, BTreeSet};
use std::fs;

const GATE_M: f64 = 20.0;

type Truth = BTreeMap<i64, Vec<(String, Vec3, Vec3)>>;

fn key(t: f64) -> i64 {
    (t * 1e6).round() as i64
}

fn read_truth(path: &str) -> Result<Truth, String> {
    let text = fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut out = Truth::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() < 8 {
            return Err(format!("{path}:{}: expected 8 columns", i + 1));
        }
        let n = |k: usize| {
            f[k].parse::<f64>()
                .map_err(|e| format!("{path}:{}: column {k}: {e}", i + 1))
        };
        let (p, v) = (
            Vec3::new(n(2)?, n(3)?, n(4)?),
            Vec3::new(n(5)?, n(6)?, n(7)?),
        );
        out.entry(key(n(0)?))
            .or_default()
            .push((f[1].to_string(), p, v));
    }
    Ok(out)
}

fn read_tracks(path: &str) -> Result<BTreeMap<i64, Vec<TrackRecord>>, String> {
    let text = fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut out: BTreeMap<i64, Vec<TrackRecord>> = BTreeMap::new();
    for (i, line) in text.lines().enumerate() {
        let r: TrackRecord =
            serde_json::from_str(line).map_err(|e| format!("{path}:{}: {e}", i + 1))?;
        if r.status == TrackStatus::Confirmed {
            out.entry(key(r.t)).or_default().push(r);
        }
    }
    Ok(out)
}

#[derive(Default)]
struct Acc {
    n: usize,
    range2: f64,
    rate2: f64,
    az2: f64,
    ids: BTreeSet<u64>,
}

fn score(g: &BistaticGeometry, dir: &str) -> Result<BTreeMap<String, Acc>, String> {
    let truth = read_truth(&format!("{dir}/truth.csv"))?;
    let tracks = read_tracks(&format!("{dir}/tracks.jsonl"))?;
    let mut acc: BTreeMap<String, Acc> = BTreeMap::new();
    for (k, targets) in &truth {
        let recs = tracks.get(k).map(Vec::as_slice).unwrap_or(&[]);
        let mut pairs = Vec::new();
        for (i, (_, p, _)) in targets.iter().enumerate() {
            for (j, r) in recs.iter().enumerate() {
                let d = (r.state[0] - p.x).hypot(r.state[1] - p.y);
                if d <= GATE_M {
                    pairs.push((d, i, j));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (mut ti, mut tj) = (BTreeSet::new(), BTreeSet::new());
        for (_, i, j) in pairs {
            if ti.contains(&i) || tj.contains(&j) {
                continue;
            }
            ti.insert(i);
            tj.insert(j);
            let (name, p, v) = &targets[i];
            let s = &recs[j].state;
            let mt = g.measure(*p, *v);
            let me = g.measure(Vec3::new(s[0], s[1], s[2]), Vec3::new(s[3], s[4], s[5]));
            let a = acc.entry(name.clone()).or_default();
            a.n += 1;
            a.range2 += (me.total_range_m - mt.total_range_m).powi(2);
            a.rate2 += (me.range_rate_mps - mt.range_rate_mps).powi(2);
            a.az2 += (me.azimuth_rad - mt.azimuth_rad).to_degrees().powi(2);
            a.ids.insert(recs[j].id);
        }
        for (name, _, _) in targets {
            acc.entry(name.clone()).or_default();
        }
    }
    Ok(acc)
}

fn rmse(sum2: f64, n: usize) -> f64 {
    (sum2 / n.max(1) as f64).sqrt()
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        return Err("usage: chain_rmse SCENARIO.toml RUN_DIR...".into());
    }
    let s = Scenario::load(&args[0], &isac_scenario::Overrides::default())
        .map_err(|e| e.to_string())?;
    let g = s.geometry();
    let mut total: BTreeMap<String, (Acc, Vec<usize>)> = BTreeMap::new();
    println!("run target frames ids range_rmse_m rate_rmse_mps az_rmse_deg");
    for dir in &args[1..] {
        for (name, a) in score(&g, dir)? {
            println!(
                "{dir} {name} {} {} {:.2} {:.3} {:.2}",
                a.n,
                a.ids.len(),
                rmse(a.range2, a.n),
                rmse(a.rate2, a.n),
                rmse(a.az2, a.n)
            );
            let t = total.entry(name).or_default();
            t.0.n += a.n;
            t.0.range2 += a.range2;
            t.0.rate2 += a.rate2;
            t.0.az2 += a.az2;
            t.1.push(a.ids.len());
        }
    }
    println!(
        "pooled over {} runs (paper single target: 8.7 m, 0.44 m/s, 7.0 deg, 2.6 ids):",
        args.len() - 1
    );
    for (name, (a, ids)) in &total {
        let mean_ids = ids.iter().sum::<usize>() as f64 / ids.len().max(1) as f64;
        let one = ids.iter().filter(|n| **n == 1).count();
        println!(
            "{name}: frames {} ids mean {mean_ids:.2} (one id on {one}/{}), range {:.2} m, rate {:.3} m/s, az {:.2} deg",
            a.n,
            ids.len(),
            rmse(a.range2, a.n),
            rmse(a.rate2, a.n),
            rmse(a.az2, a.n)
        );
    }
    Ok(())
}
