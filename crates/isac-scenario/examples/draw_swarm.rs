//! Draw a swarm scene from the design envelope (the Monte Carlo's rule in
//! `design_mc`: uniform heading, altitude 15..120 m AGL, speed 1.5..3.5 m/s,
//! the full chord of the scene through a uniform point, all from t = 0) on
//! the gNB, UE, waveform and channel of a base scenario. Each target patrols
//! its chord back and forth, so a longer `scene.duration_s` stays busy.
//!
//! `cargo run -p isac-scenario --example draw_swarm -- scenarios/paper-3uav.toml 50 50 > scenarios/swarm-50.toml`
//! (base, number of targets, seed).

use isac_scenario::design_mc::{draw_trajectory, Envelope};
use isac_scenario::Scenario;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [base, n, seed] = args.as_slice() else {
        return Err("usage: draw_swarm BASE.toml TARGETS SEED".into());
    };
    let n: usize = n.parse().map_err(|e| format!("TARGETS: {e}"))?;
    let seed: u64 = seed.parse().map_err(|e| format!("SEED: {e}"))?;
    let text = std::fs::read_to_string(base)?;
    let s = Scenario::from_toml_str(&text, base, &isac_scenario::Overrides::default())?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let env = Envelope::default();
    let patrol_s = 600.0;
    println!("# swarm-{n}: {n} UAVs drawn from the design envelope (uniform heading, altitude");
    println!("# 15..120 m AGL, speed 1.5..3.5 m/s, RCS -20..-8 dBsm, full chords of the scene),");
    println!("# each patrolling its chord, on the gNB / UE / waveform / channel of {base}.");
    println!("# Generated: cargo run -p isac-scenario --example draw_swarm -- {base} {n} {seed}");
    println!("name = \"swarm-{n}\"");
    println!("description = \"{n} UAVs on drawn transits in several headings (scale test)\"");
    println!();
    // The base file from [scene] up to its targets, minus its per-target realism.
    let start = text.find("[scene]").ok_or("base has no [scene]")?;
    let end = text.find("[[targets]]").unwrap_or(text.len());
    let mut skip = false;
    for line in text[start..end].lines() {
        let l = line.trim();
        if l.starts_with('[') {
            skip = l == "[channel.realism.sphere_radius_m]";
        }
        if skip || l.starts_with('#') {
            continue;
        }
        println!("{line}");
        if l == "[scene]" {
            println!("duration_s = 40.0");
        }
    }
    let mut targets = Vec::new();
    for k in 0..n {
        let tr = draw_trajectory(&s, &env, &mut rng);
        let rcs: f64 = rng.gen_range(-20.0..-8.0);
        let radius: f64 = rng.gen_range(1.5..3.0);
        let (a, v) = tr
            .state_at(tr.start_time_s)
            .ok_or("drawn transit is empty")?;
        let (b, _) = tr
            .state_at(tr.end_time_s())
            .ok_or("drawn transit is empty")?;
        let speed_mps = v.norm();
        let legs = (patrol_s * speed_mps / tr.length_m()).ceil() as usize;
        let mut wp = Vec::with_capacity(legs + 1);
        for j in 0..=legs {
            let p = if j % 2 == 0 { a } else { b };
            // Two decimals, kept inside the boundary after rounding.
            let x = p.x.clamp(s.scene.x_min_m + 0.01, s.scene.x_max_m - 0.01);
            let y = p.y.clamp(s.scene.y_min_m + 0.01, s.scene.y_max_m - 0.01);
            wp.push(format!("[{x:.2}, {y:.2}, {:.2}]", p.z));
        }
        targets.push((format!("U{k:02}"), rcs, speed_mps, wp, radius));
    }
    println!("[channel.realism.sphere_radius_m]");
    for (name, _, _, _, r) in &targets {
        println!("{name} = {r:.2}");
    }
    for (name, rcs, v, wp, _) in &targets {
        println!();
        println!("[[targets]]");
        println!("name = \"{name}\"");
        println!("rcs_dbsm = {rcs:.1}");
        println!("speed_mps = {v:.2}");
        println!("waypoints_m = [{}]", wp.join(", "));
    }
    Ok(())
}
