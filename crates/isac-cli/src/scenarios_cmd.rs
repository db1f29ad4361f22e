//! `isac scenarios`: the reference scenarios embedded in the binary.

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use isac_scenario::catalog::{description, embedded, names, scenario_text, EMBEDDED};
use isac_scenario::draw::{draw, DrawKind};
use std::path::PathBuf;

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
    /// Draw one random manoeuvring target into a scene and write the
    /// scenario (deterministic by seed, validated before it is written).
    Draw {
        /// Random seed.
        #[arg(long)]
        seed: u64,
        /// turns, stop-and-go, hover or fast.
        #[arg(long)]
        kind: DrawKind,
        /// Scenario file to write.
        #[arg(long)]
        out: PathBuf,
        /// Base scenario whose scene, sensor and stages the target flies in
        /// (its targets are replaced).
        #[arg(long, default_value = "paper-3uav")]
        from: String,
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
        Some(ScenariosSub::Draw {
            seed,
            kind,
            out,
            from,
        }) => {
            let base = scenario_text(&from)?;
            let text = draw(&base, &from, kind, seed)?;
            let header = format!(
                "# Drawn by `isac scenarios draw --seed {seed} --kind {} --from {from}`.\n",
                kind.as_str()
            );
            std::fs::write(&out, header + &text)
                .with_context(|| format!("cannot write {}", out.display()))?;
            println!(
                "wrote {} ({} target, seed {seed})",
                out.display(),
                kind.as_str()
            );
            Ok(())
        }
    }
}
