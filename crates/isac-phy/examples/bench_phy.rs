//! `cargo run --release -p isac-phy --example bench_phy -- scenarios/paper-3uav.toml 50`:
//! the PHY benchmark on the built-in test signal (the middle CPI's targets), as JSON.

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .map(String::as_str)
        .unwrap_or("scenarios/paper-3uav.toml");
    let iterations = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(50);
    let scenario = match isac_scenario::Scenario::load(path, &isac_scenario::Overrides::default()) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let cpi = scenario.cpi_count / 2;
    let targets = scenario.phy_test_targets(cpi);
    match isac_phy::bench(
        &scenario.name,
        &scenario.phy_settings(),
        cpi,
        &targets,
        iterations,
    ) {
        Ok(b) => println!(
            "{}",
            serde_json::to_string_pretty(&b).expect("serializable")
        ),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
