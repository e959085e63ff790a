//! The `touchless` command line: each subcommand in its own module, `main` only wires them.

/// `println!` for a command's report on stdout. A reader that has gone (`touchless eval ... |
/// head`) ends the command quietly, as for any Unix tool, instead of a panic.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout(), $($arg)*) {
            $crate::cli::stdout_failed(e);
        }
    }};
}

/// Where `outln!` lands when stdout cannot be written: a closed pipe ends the process
/// with success (the reader has what it wanted); any other error is reported.
pub fn stdout_failed(e: std::io::Error) -> ! {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        std::process::exit(0);
    }
    eprintln!("error: cannot write to stdout: {e}");
    std::process::exit(1);
}

pub mod config;
pub mod eval;
pub mod info;
pub mod record;
pub mod segment;
pub mod sensors;
pub mod serve;
pub mod synth;
pub mod track;
pub mod train;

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
    /// Track hands and fingertips through a sequence; write touchless-track/1 JSON lines.
    Track(track::TrackArgs),
    /// Track a sequence and score it against its ground truth, with stage timings and plots.
    Eval(eval::EvalArgs),
    /// List the depth cameras this machine can use.
    Sensors(sensors::SensorsArgs),
    /// Record any source to a touchless-seq/1 folder, frame by frame (crash-safe).
    Record(record::RecordArgs),
    /// Stream tracks and gestures over WebSocket and TUIO (plays a synthetic demo without a camera).
    Serve(serve::ServeArgs),
    /// Print the engine configuration as TOML (the defaults, or a checked --config file).
    Config(config::ConfigArgs),
    /// Label every hand pixel of a sequence with the hand-part forest; write label PNGs.
    Segment(segment::SegmentArgs),
    /// Train a model: `train forest` (the hand-part forest) on rendered scene families.
    Train(train::TrainArgs),
}

pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Synth(a) => synth::run(a),
        Command::Info(a) => info::run(a),
        Command::Track(a) => track::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Config(a) => config::run(a),
        Command::Serve(a) => serve::run(a),
        Command::Record(a) => record::run(a),
        Command::Sensors(a) => sensors::run(a),
        Command::Train(a) => train::run(a),
        Command::Segment(a) => segment::run(a),
    }
}
