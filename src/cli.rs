//! The command line (clap); no physics here.

use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// Sypka: bulk cargo flowing over working surfaces, particle by particle.
#[derive(Parser, Debug)]
#[command(name = "sypka", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Sub-commands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run a scenario and write its MCAP file.
    Run {
        /// The scenario file (RON).
        scenario: PathBuf,
        /// Output MCAP file (default: the scenario's `output.file`, relative to the current folder).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// No progress output.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Validate a scenario and print the derived numbers (time step, contact durations).
    Check {
        /// The scenario file (RON).
        scenario: PathBuf,
    },
}
