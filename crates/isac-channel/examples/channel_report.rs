//! Print the link budget and the paths at one instant (what `isac link-budget`
//! and `isac paths` will print).
//!
//! `cargo run -p isac-channel --example channel_report -- scenarios/paper-3uav.toml 20.0`

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .unwrap_or_else(|| "scenarios/paper-3uav.toml".into());
    let t_s: f64 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(0.0);
    let s = isac_scenario::Scenario::load(&path, &isac_scenario::Overrides::default())?;
    print!(
        "{}",
        isac_channel::render_link_budget(&isac_channel::link_budget(
            &s.channel_settings(),
            &s.budget_detector()
        )?)
    );
    println!();
    print!(
        "{}",
        isac_channel::render_paths(&isac_channel::paths_at(&s.channel_settings(), t_s)?)
    );
    Ok(())
}
