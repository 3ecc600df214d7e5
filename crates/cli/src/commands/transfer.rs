//! `shareguard transfer`: a module file pre-cascaded to a robot's baseline on a trajectory; the
//! tracking error per axis and in 3-D with and without it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use serde_json::json;
use shareguard_inverse::transfer::{relative_change, track};
use shareguard_inverse::{module_file, InverseModule};
use shareguard_quadrotor::{Axis, Quadrotor};

use crate::commands::fly::{flight_error, robot_spec, write_flight_csv, FlightArgs};
use crate::commands::train::inverse_error;
use crate::error::{CliError, CliResult};
use crate::format::significant;
use crate::report::plots::{write_svg, Chart, Scale, Series};

#[derive(clap::Args)]
pub struct TransferArgs {
    /// The module file (from `shareguard train`).
    #[arg(long, value_name = "FILE")]
    pub module: PathBuf,
    /// The robot that flies it: t, s1 … s5.
    #[arg(long)]
    pub robot: String,
    /// The flight with the module (`--plot` adds y_a without it).
    #[command(flatten)]
    pub flight: FlightArgs,
}

/// Reads a module file; a missing or malformed file is the user's error, naming it and the key or
/// tensor at fault (the ranges are `shareguard_inverse::module_file`'s).
pub fn read_module(path: &Path) -> CliResult<InverseModule> {
    let bytes = crate::files::read_bytes(path, "module file", crate::files::MAX_MODULE_BYTES)
        .map_err(|e| {
            CliError::Input(format!(
                "{} (train one with `shareguard train ROBOT --out {}`)",
                e.message(),
                path.display()
            ))
        })?;
    module_file::from_bytes(&bytes).map_err(|e| {
        CliError::Input(format!(
            "module file {}: {e} (re-train it with `shareguard train`)",
            path.display()
        ))
    })
}

pub fn run(args: &TransferArgs) -> CliResult<()> {
    let module = read_module(&args.module)?;
    let spec = robot_spec(&args.robot)?;
    args.flight.check_out()?;
    let desired = args.flight.desired.sample()?;
    let mut quadrotor = Quadrotor::new(spec.clone(), args.flight.seed).map_err(flight_error)?;
    let base = track(&mut quadrotor, None, &desired).map_err(inverse_error)?;
    let with = track(&mut quadrotor, Some(&module), &desired).map_err(|e| match e {
        shareguard_inverse::InverseError::Flight(f) => CliError::Input(format!(
            "the reference from module {} (robot {}) is refused by robot {}: {f}",
            args.module.display(),
            module.header.robot,
            spec.name
        )),
        // The module's window spacing does not fit the flight's samples: the file's doing.
        shareguard_inverse::InverseError::Transfer(m) => CliError::Input(format!(
            "module file {}: metadata `sample_period_s`: {m}",
            args.module.display()
        )),
        other => inverse_error(other),
    })?;
    let dt = desired.sample_period_s;
    if let Some(path) = &args.flight.out {
        write_flight_csv(path, &desired, &with.flight)?;
    }

    if let Some(dir) = &args.flight.plot {
        crate::files::create_folder(dir)?;
        for axis in Axis::ALL {
            let i = axis.index();
            let series = |v: &[f64]| {
                v.iter()
                    .enumerate()
                    .map(|(k, y)| (k as f64 * dt, *y))
                    .collect()
            };
            let title = format!(
                "module of {} on {}: {}",
                module.header.robot,
                spec.name,
                axis.name()
            );
            let y_label = format!("{} (m)", axis.name());
            let chart = Chart {
                title: &title,
                x_label: "t (s)",
                y_label: &y_label,
                x_scale: Scale::Linear,
                y_scale: Scale::Linear,
                series: vec![
                    Series::line("y_d", series(&desired.axes[i])),
                    Series::line(
                        format!("y_r from {}'s module", module.header.robot),
                        series(&with.flight.reference[i]),
                    ),
                    Series::line("y_a without module", series(&base.flight.output[i])),
                    Series::line("y_a with module", series(&with.flight.output[i])),
                ],
            };
            write_svg(
                &dir.join(format!(
                    "transfer_{}_on_{}_{}.svg",
                    module.header.robot,
                    spec.name,
                    axis.name()
                )),
                &chart,
            )?;
        }
    }
    let change = relative_change(with.error, base.error);
    if args.flight.json {
        let axes: serde_json::Map<String, serde_json::Value> = Axis::ALL
            .iter()
            .map(|a| {
                let i = a.index();
                (
                    a.name().to_string(),
                    json!({
                        "without": base.axis_errors[i],
                        "with": with.axis_errors[i],
                        "change": relative_change(with.axis_errors[i], base.axis_errors[i]),
                    }),
                )
            })
            .collect();
        let mut out = json!({
            "module": args.module.display().to_string(),
            "module_robot": module.header.robot,
            "robot": spec.name,
            "seed": args.flight.seed,
            "axes": axes,
            "without": base.error,
            "with": with.error,
            "change": change,
        });
        args.flight.desired.add_to(&mut out);
        println!("{}", serde_json::to_string_pretty(&out).context("JSON")?);
        return Ok(());
    }
    let mut text = format!(
        "module of {} ({}) on robot {} ({}), trajectory {}, seed {}\n  ‖e‖₂ in m·s^½ without → with the module (change; negative = better)\n",
        module.header.robot,
        module.header.description,
        spec.name,
        spec.description,
        args.flight.desired.describe(),
        args.flight.seed
    );
    for a in Axis::ALL {
        let i = a.index();
        let _ = writeln!(
            text,
            "  {}: {} → {} ({:+.1} %)",
            a.name(),
            significant(base.axis_errors[i], 4),
            significant(with.axis_errors[i], 4),
            100.0 * relative_change(with.axis_errors[i], base.axis_errors[i])
        );
    }
    let _ = writeln!(
        text,
        "  3-D: {} → {} ({:+.1} %): {} transfer",
        significant(base.error, 4),
        significant(with.error, 4),
        100.0 * change,
        if change < 0.0 { "positive" } else { "negative" }
    );
    print!("{text}");
    Ok(())
}
