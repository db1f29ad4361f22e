//! `isac scenarios`: the reference scenarios embedded in the binary.

use anyhow::{bail, Result};
use clap::{Args, Subcommand};
use isac_scenario::catalog::{description, embedded, names, EMBEDDED};

/// `isac scenarios` arguments.
#[derive(Debug, Args)]
pub struct ScenariosArgs {
    #[command(subcommand)]
    pub sub: Option<ScenariosSub>,
}

/// `isac scenarios` subcommands.
#[derive(Debug, Subcommand)]
pub enum ScenariosSub {
    /// Print one embedded scenario's TOML (to start your own: `isac scenarios show paper-3uav > mine.toml`).
    Show {
        /// Scenario name, e.g. paper-3uav.
        name: String,
    },
}

pub fn scenarios(a: ScenariosArgs) -> Result<()> {
    match a.sub {
        None => {
            for e in EMBEDDED {
                println!("{:<28} {}", e.name, description(e));
            }
            println!("\nrun one with `isac run NAME`; print one with `isac scenarios show NAME`");
            Ok(())
        }
        Some(ScenariosSub::Show { name }) => match embedded(&name) {
            Some(e) => {
                print!("{}", e.toml);
                Ok(())
            }
            None => bail!(
                "`{name}` is not an embedded scenario; they are: {}",
                names().join(", ")
            ),
        },
    }
}
