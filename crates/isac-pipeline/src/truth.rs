//! Ground truth on the sensor timeline (`truth.csv`).

use isac_scenario::Scenario;
use isac_types::TruthSample;
use std::io::Write;

/// Truth of every live target at the reference time of CPI `cpi`.
pub fn truth_at_cpi(s: &Scenario, cpi: u64) -> Vec<TruthSample> {
    let t = s.cpi_time_s(cpi);
    s.targets
        .iter()
        .filter_map(|tg| {
            tg.trajectory.state_at(t).map(|(p, v)| TruthSample {
                t,
                target: tg.name.clone(),
                position_m: p,
                velocity_mps: v,
            })
        })
        .collect()
}

/// Header of `truth.csv`.
pub const TRUTH_HEADER: &str = "t,target,x,y,z,vx,vy,vz";

/// Write truth rows (`t,target,x,y,z,vx,vy,vz`).
pub fn write_truth_csv<W: Write>(mut w: W, rows: &[TruthSample]) -> std::io::Result<()> {
    writeln!(w, "{TRUTH_HEADER}")?;
    for r in rows {
        let (p, v) = (r.position_m, r.velocity_mps);
        writeln!(
            w,
            "{:.3},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
            r.t, r.target, p.x, p.y, p.z, v.x, v.y, v.z
        )?;
    }
    Ok(())
}

/// Read `truth.csv` back (for replay and scoring of a recorded run).
pub fn read_truth_csv(text: &str) -> Result<Vec<TruthSample>, String> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if i == 0 {
            if line.trim() != TRUTH_HEADER {
                return Err(format!("line 1: expected header `{TRUTH_HEADER}`"));
            }
            continue;
        }
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 8 {
            return Err(format!(
                "line {}: expected 8 fields, got {}",
                i + 1,
                f.len()
            ));
        }
        let num = |j: usize| -> Result<f64, String> {
            f[j].parse::<f64>()
                .map_err(|_| format!("line {}: field {} `{}` is not a number", i + 1, j + 1, f[j]))
        };
        out.push(TruthSample {
            t: num(0)?,
            target: f[1].to_string(),
            position_m: isac_types::Vec3::new(num(2)?, num(3)?, num(4)?),
            velocity_mps: isac_types::Vec3::new(num(5)?, num(6)?, num(7)?),
        });
    }
    Ok(out)
}
