//! `shareguard`: to share or not to share an inverse-dynamics module between robots.

mod commands;
mod config;
mod error;
mod files;
mod format;
mod report;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "shareguard",
    version,
    about = "To share or not to share? Performance guarantees for transferring inverse-dynamics modules between robots",
    long_about = None
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Exact analysis of known models: Theorem 1, ‖E‖∞ both ways, band supremum, ν-gap, bounds.
    Analyze(commands::analyze::AnalyzeArgs),
    /// Algorithm 1 on simulated robots: estimate ‖E‖∞ from sinusoid experiments, then certify.
    Certify(commands::certify::CertifyArgs),
    /// Fly one simulated quadrotor of the fleet (t, s1 … s5) on a trajectory.
    Fly(commands::fly::FlyArgs),
    /// Measure the simulated fleet's per-axis frequency responses and |E_t,s| between them.
    Fleet(commands::fleet::FleetArgs),
    /// Train a robot's inverse module (one MLP per axis) on its baseline flight; write the module file.
    Train(commands::train::TrainArgs),
    /// Pre-cascade a module file to a robot's baseline and fly a trajectory with and without it.
    Transfer(commands::transfer::TransferArgs),
    /// The paper end to end: six modules, Algorithm 1, Tables I and II, the asymmetry, Example 1.
    Reproduce(commands::reproduce::ReproduceArgs),
    /// Algorithm 1 on real robots: a persistent study (plan, fly on your stack, ingest the log).
    Study(commands::study::StudyArgs),
}

/// The longest error line printed (messages are built short; this bounds any that is not).
const MAX_ERROR_CHARS: usize = 2_000;

fn main() {
    // Read before parsing, so that a usage error is JSON too when `--json` was asked for.
    let json = std::env::args_os().any(|a| a == "--json");
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(error) if !error.use_stderr() => error.exit(),
        Err(error) => {
            // clap's usage errors in one line, as every other error: its first line names the flag.
            let rendered = error.render().to_string();
            let message: Vec<&str> = rendered
                .lines()
                .map(str::trim)
                .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
                .filter(|l| !l.is_empty())
                .collect();
            // clap quotes the offending argument whole, which may be huge.
            let message =
                shareguard::text::clip(&message.join(" "), shareguard::text::MAX_MESSAGE_CHARS);
            let message = format!("{message} (see --help)");
            error::report(json, "bad_input", error::EXIT_BAD_INPUT, &message, &message);
            std::process::exit(error::EXIT_BAD_INPUT);
        }
    };
    std::panic::set_hook(Box::new(move |info| {
        let location = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        let payload = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        let first_line = payload.lines().next().unwrap_or("");
        let message = format!("internal error: {first_line}{location} (a bug in shareguard: please report it with the command)");
        error::report(json, "internal", error::EXIT_INTERNAL, &message, &message);
    }));
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(())) => {}
        Ok(Err(error)) => {
            // One line, whatever a message quotes: the contract of every command.
            let message = shareguard::text::clip(error.message(), MAX_ERROR_CHARS);
            let plain = format!("error: {message}");
            error::report(json, error.kind(), error.exit_code(), &message, &plain);
            std::process::exit(error.exit_code());
        }
        Err(_) => std::process::exit(error::EXIT_INTERNAL),
    }
}

fn run(cli: Cli) -> error::CliResult<()> {
    match cli.command {
        Command::Analyze(args) => commands::analyze::run(&args),
        Command::Certify(args) => commands::certify::run(&args),
        Command::Fly(args) => commands::fly::run(&args),
        Command::Fleet(args) => commands::fleet::run(&args),
        Command::Train(args) => commands::train::run(&args),
        Command::Transfer(args) => commands::transfer::run(&args),
        Command::Reproduce(args) => commands::reproduce::run(&args),
        Command::Study(args) => commands::study::run(&args),
    }
}
