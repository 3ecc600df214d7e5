//! `shareguard reproduce`: the paper's Sec. V in simulation (`shareguard_reproduce`), its files
//! written into DIR all at once, its JSON or text summary printed, its stages as progress bars.

use std::path::PathBuf;

use shareguard_reproduce::{reproduce, Options, Progress, ReproduceError};

use crate::error::{CliError, CliResult};

#[derive(clap::Args)]
pub struct ReproduceArgs {
    /// Directory for report.md, the tables (CSV, JSON) and the plots.
    #[arg(long, value_name = "DIR", default_value = "reproduction")]
    pub out: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// A reduced run (120 s of training data, smaller networks, at most 6 iterations per axis).
    #[arg(long)]
    pub quick: bool,
    /// Seed of every random draw (excitations, noise, initial weights, batches, Algorithm 1).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// The stages as one progress bar at a time on stderr.
struct Bars {
    current: std::sync::Mutex<Option<indicatif::ProgressBar>>,
}

impl Progress for Bars {
    fn start(&self, label: &str, steps: u64) {
        let bar = indicatif::ProgressBar::new(steps);
        bar.set_style(
            indicatif::ProgressStyle::with_template(&format!(
                "{label:<22} {{bar:30}} {{pos}}/{{len}}"
            ))
            .expect("template"),
        );
        *self.current.lock().unwrap_or_else(|e| e.into_inner()) = Some(bar);
    }

    fn advance(&self) {
        if let Some(bar) = self
            .current
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .as_ref()
        {
            bar.inc(1);
        }
    }

    fn finish(&self) {
        if let Some(bar) = self
            .current
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
        {
            bar.finish_and_clear();
        }
    }
}

fn error(e: ReproduceError) -> CliError {
    match e {
        ReproduceError::Input(m) => CliError::Input(m),
        ReproduceError::Runtime(m) => CliError::Runtime(m),
    }
}

pub fn run(args: &ReproduceArgs) -> CliResult<()> {
    // Fails before the hours of work if DIR cannot be created; the files come at the end.
    crate::files::create_folder(&args.out)?;
    let options = Options {
        out: args.out.clone(),
        quick: args.quick,
        seed: args.seed,
    };
    let bars = Bars {
        current: std::sync::Mutex::new(None),
    };
    let reproduction = reproduce(&options, &bars).map_err(error)?;
    reproduction.publish(&args.out).map_err(error)?;
    if args.json {
        let text = serde_json::to_string_pretty(&reproduction.result).expect("JSON");
        println!("{text}");
        return Ok(());
    }
    print!("{}", reproduction.summary);
    Ok(())
}
