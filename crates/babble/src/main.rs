//! `babble`: the command-line front end. Parses arguments (clap), turns them into validated
//! configs, runs the library code, shows progress and maps errors to exit codes:
//! 0 success, 1 runtime failure, 2 usage or configuration error.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cmd;
mod exit;
mod progress;

/// Robot body models learned by motor babbling (Takahashi's thesis), reproduced in Rust.
#[derive(Debug, Parser)]
#[command(name = "babble", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Time library kernels on this machine (e.g. `bench mtrnn`).
    #[command(subcommand)]
    Bench(cmd::bench::BenchCommand),
    /// Print a default config or validate a config file.
    #[command(subcommand)]
    Config(cmd::config::ConfigCommand),
    /// Rigid-body dynamics of a serial arm as a JSON-lines filter (stdin → stdout).
    Dynamics(cmd::dynamics::DynamicsArgs),
    /// Record a motor-babbling dataset of the 7-DOF arm as npz (thesis §2.3.2).
    Babble(cmd::babble::BabbleArgs),
    /// Run one scripted episode of the 7-DOF arm (crank, door, drawer or none) and record it.
    Sim(cmd::sim::SimArgs),
    /// Draw an episode recorded by `babble sim` as an animated GIF or a PNG strip.
    Render(cmd::render::RenderArgs),
    /// Train an MTRNN on a dataset (npz), from scratch or fine-tuning a pre-trained model.
    Train(cmd::train::TrainArgs),
    /// Reproduce thesis figures: resumable, parallel, ending in a report.
    Reproduce(cmd::reproduce::ReproduceArgs),
    /// Write one `run-cell` command per independent run, plus a Slurm or shell job script.
    Plan(cmd::reproduce::PlanArgs),
    /// Run one cell of a planned run.
    RunCell(cmd::reproduce::RunCellArgs),
    /// Merge a planned run's cells into summaries and the report.
    Reduce(cmd::reproduce::ReduceArgs),
    /// The full-size runs on record (docs/runs) reduced with the current rules: the verdict
    /// summary of docs/results.md (`--write docs/results.md`).
    Record(cmd::reproduce::RecordArgs),
    /// The tabletop world of chapter 3: babbling dataset and episode pictures.
    #[command(subcommand)]
    Table(cmd::table::TableCommand),
    /// Image features: train the deep autoencoder (Hessian-free or Adam) and encode images.
    #[command(subcommand)]
    Features(cmd::features::FeaturesCommand),
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Bench(c) => cmd::bench::run(c),
        Command::Config(c) => cmd::config::run(c),
        Command::Dynamics(a) => cmd::dynamics::run(a),
        Command::Babble(a) => cmd::babble::run(a),
        Command::Sim(a) => cmd::sim::run(a),
        Command::Render(a) => cmd::render::run(a),
        Command::Train(a) => cmd::train::run(a),
        Command::Reproduce(a) => cmd::reproduce::run(a),
        Command::Plan(a) => cmd::reproduce::plan(a),
        Command::RunCell(a) => cmd::reproduce::run_cell(a),
        Command::Reduce(a) => cmd::reproduce::reduce(a),
        Command::Record(a) => cmd::reproduce::record(a),
        Command::Table(c) => cmd::table::run(c),
        Command::Features(c) => cmd::features::run(c),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => exit::report(&err),
    }
}
