//! `babble config show NAME` and `babble config check FILE`.

use std::path::PathBuf;

use babble_lab::configs;
use clap::Subcommand;

use crate::exit::UsageError;

/// Config subcommands.
#[derive(Debug, Subcommand)]
pub enum ConfigCommand {
    /// Print the default (thesis) config of NAME as TOML; `list` names them all.
    Show {
        /// Config name (e.g. `babbling`) or `list`.
        name: String,
    },
    /// Validate a config file: parse it (unknown fields are errors) and check its values.
    Check {
        /// The TOML file.
        file: PathBuf,
        /// Config kind; defaults to the file's stem, or its part before the first `_`
        /// (`configs/babbling.toml` is `babbling`, `configs/sim_crank.toml` is `sim`).
        #[arg(long)]
        kind: Option<String>,
    },
}

/// Runs a config subcommand.
pub fn run(cmd: ConfigCommand) -> anyhow::Result<()> {
    match cmd {
        ConfigCommand::Show { name } if name == "list" => {
            for k in configs::KINDS {
                println!("{:<16} {}", k.name, k.about);
            }
            println!();
            println!("joint_model (babbling configs, `--joint-model`): the reading of §2.3.1's c and d");
            for m in babble_sim::JointModel::NAMED {
                let (c, d) = m.factors();
                let default = if m == babble_sim::JointModel::default() { ", default" } else { "" };
                println!("  {:<14} c x {c}, d x {d}{default}", m.name());
            }
            Ok(())
        }
        ConfigCommand::Show { name } => {
            print!("{}", configs::find(&name)?.default_toml());
            Ok(())
        }
        ConfigCommand::Check { file, kind } => check(&file, kind.as_deref()),
    }
}

fn check(file: &std::path::Path, kind: Option<&str>) -> anyhow::Result<()> {
    let kind = match kind {
        Some(name) => configs::find(name)?,
        None => configs::kind_of_path(file)?,
    };
    let text = std::fs::read_to_string(file)
        .map_err(|e| UsageError(format!("{}: cannot read: {e}", file.display())))?;
    kind.check(&text, &file.display().to_string())?;
    println!("{}: valid `{}` config", file.display(), kind.name);
    Ok(())
}
