//! Print `isac_channel::bench` for a scenario as JSON and as a table.
//!
//! `cargo run --release -p isac-channel --example bench_channel -- scenarios/paper-3uav.toml 50`

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .unwrap_or_else(|| "scenarios/paper-3uav.toml".into());
    let iterations: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(50);
    let s = isac_scenario::Scenario::load(&path, &isac_scenario::Overrides::default())?;
    let r = isac_channel::bench(&s.channel_settings(), iterations)?;
    print!("{}", isac_channel::render_bench(&r));
    println!("{}", serde_json::to_string_pretty(&r)?);
    Ok(())
}
