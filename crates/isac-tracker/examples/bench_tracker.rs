//! Tracker step time per CPI, 3 UAVs and a 50-target swarm, GNN / PDA / JPDA.
//! `cargo run --release -p isac-tracker --example bench_tracker` prints JSON.

fn main() {
    let report = isac_tracker::bench(&isac_tracker::BenchConfig::default());
    match serde_json::to_string_pretty(&report) {
        Ok(s) => println!("{s}"),
        Err(e) => eprintln!("cannot serialize: {e}"),
    }
}
