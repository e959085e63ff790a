//! The `touchless` command line: each subcommand in its own module, `main` only wires them.

pub mod info;
pub mod synth;

use clap::{Parser, Subcommand};

/// touchless: turns a depth camera into a multi-touch surface in the air.
#[derive(Debug, Parser)]
#[command(name = "touchless", version, about, long_about = None, arg_required_else_help = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scripted hand sequence to depth frames with exact ground truth.
    Synth(synth::SynthArgs),
    /// Validate a depth sequence (any supported format) and print a summary.
    Info(info::InfoArgs),
}

pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Synth(a) => synth::run(a),
        Command::Info(a) => info::run(a),
    }
}
