//! `shareguard fleet`: every robot's per-axis frequency response from 0.25 m sinusoids over
//! [0.05, 5] rad/s, side by side (gain, harmonic content, fitted-model bandwidth), and the band
//! suprema over [0.05, 2] rad/s of |E_{t,s}| between the fitted per-axis models.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use serde_json::{json, Value};
use shareguard_lti::{log_space, FrequencyResponse};
use shareguard_quadrotor::identification::{
    band_supremum, fit_axis_model, frequencies, measure_fleet, AxisModel, Measurement,
};
use shareguard_quadrotor::{fleet, Axis};

use crate::error::{CliError, CliResult};
use crate::format::significant;
use crate::report::plots::{write_svg, Chart, Scale, Series};

/// Measurement band, rad/s; amplitude, m; the band of the suprema, rad/s.
const BAND: (f64, f64) = (0.05, 5.0);
const AMPLITUDE_M: f64 = 0.25;
const E_BAND: (f64, f64) = (0.05, 2.0);

#[derive(clap::Args)]
pub struct FleetArgs {
    /// 8 frequencies instead of 16 (about half the flight time).
    #[arg(long)]
    pub quick: bool,
    /// Seed of the measurement noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write Bode magnitude and phase plots per axis into DIR.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &FleetArgs) -> CliResult<()> {
    let specs = fleet::fleet();
    let omegas = frequencies(BAND.0, BAND.1, if args.quick { 8 } else { 16 });
    let jobs = specs.len() * 3 * omegas.len();
    let progress = indicatif::ProgressBar::new(jobs as u64);
    progress.set_style(
        indicatif::ProgressStyle::with_template("fleet {bar:30} {pos}/{len} experiments")
            .expect("template"),
    );
    let responses = measure_fleet(&specs, &omegas, AMPLITUDE_M, args.seed, &|| progress.inc(1));
    progress.finish_and_clear();
    let models: Vec<AxisModel> = responses
        .iter()
        .map(|r| {
            fit_axis_model(&r.samples().cloned().collect::<Vec<_>>()).map_err(|e| {
                CliError::Runtime(format!("{} {}: model fit: {e}", r.robot, r.axis.name()))
            })
        })
        .collect::<CliResult<_>>()?;
    let mut table = Vec::new();
    for s in 1..specs.len() {
        for a in 0..3 {
            let e = band_supremum(
                (&responses[a], &models[a]),
                (&responses[s * 3 + a], &models[s * 3 + a]),
                E_BAND.0,
                E_BAND.1,
            )
            .map_err(|e| CliError::Runtime(format!("band supremum: {e}")))?;
            table.push(e);
        }
    }

    if let Some(dir) = &args.plot {
        crate::files::create_folder(dir)?;
        let grid = log_space(BAND.0, BAND.1, 300);
        for axis in Axis::ALL {
            let mut magnitude = Vec::new();
            let mut phase = Vec::new();
            for (r, m) in responses
                .iter()
                .zip(&models)
                .filter(|(r, _)| r.axis == axis)
            {
                magnitude.push(Series::points(
                    format!("{} measured", r.robot),
                    r.samples()
                        .map(|s| (s.omega_rad_s, s.response().norm()))
                        .collect(),
                ));
                magnitude.push(Series::line(
                    format!("{} fit", r.robot),
                    grid.iter()
                        .map(|&w| (w, m.model.frequency_response(w).norm()))
                        .collect(),
                ));
                phase.push(Series::points(
                    r.robot.clone(),
                    r.samples()
                        .map(|s| (s.omega_rad_s, s.response().arg().to_degrees()))
                        .collect(),
                ));
            }
            let title = format!("fleet, {}: |G(jω)|", axis.name());
            write_svg(
                &dir.join(format!("fleet_bode_{}.svg", axis.name())),
                &Chart {
                    title: &title,
                    x_label: "ω (rad/s)",
                    y_label: "|G|",
                    x_scale: Scale::Log,
                    y_scale: Scale::Log,
                    series: magnitude,
                },
            )?;
            let title = format!("fleet, {}: arg G(jω) (wrapped)", axis.name());
            write_svg(
                &dir.join(format!("fleet_phase_{}.svg", axis.name())),
                &Chart {
                    title: &title,
                    x_label: "ω (rad/s)",
                    y_label: "phase (deg)",
                    x_scale: Scale::Log,
                    y_scale: Scale::Linear,
                    series: phase,
                },
            )?;
        }
    }

    let refused = |r: &shareguard_quadrotor::identification::AxisResponse| -> Vec<Value> {
        r.measurements
            .iter()
            .zip(&omegas)
            .filter_map(|(m, w)| match m {
                Measurement::Refused(why) => Some(json!({"omega_rad_s": w, "reason": why})),
                Measurement::Sample(_) => None,
            })
            .collect()
    };
    if args.json {
        let robots: Vec<Value> = responses
            .iter()
            .zip(&models)
            .map(|(r, m)| {
                json!({
                    "robot": r.robot,
                    "axis": r.axis.name(),
                    "max_harmonic_ratio_0_05_to_2": r.max_harmonic_ratio(E_BAND.0, E_BAND.1),
                    "max_harmonic_ratio": r.max_harmonic_ratio(BAND.0, BAND.1),
                    "bandwidth_rad_s": m.bandwidth_rad_s,
                    "fit_max_relative_error": m.max_relative_error,
                    "model": {
                        "num": m.model.num().coefficients(),
                        "den": m.model.den().coefficients(),
                        "delay": m.model.delay(),
                    },
                    "samples": r.samples().collect::<Vec<_>>(),
                    "refused": refused(r),
                })
            })
            .collect();
        let out = json!({
            "amplitude_m": AMPLITUDE_M,
            "band_rad_s": [BAND.0, BAND.1],
            "omegas_rad_s": omegas,
            "seed": args.seed,
            "responses": robots,
            "error_band_rad_s": [E_BAND.0, E_BAND.1],
            "band_suprema": table,
        });
        println!("{}", serde_json::to_string_pretty(&out).context("JSON")?);
        return Ok(());
    }

    let mut text = format!(
        "fleet: {} sinusoids of {AMPLITUDE_M} m per robot and axis over [{}, {}] rad/s, seed {}\n\n",
        omegas.len(),
        BAND.0,
        BAND.1,
        args.seed
    );
    let _ = writeln!(
        text,
        "robot axis  bandwidth (rad/s)  harmonics ≤2 rad/s  harmonics all  fit error  refused"
    );
    for (r, m) in responses.iter().zip(&models) {
        let bandwidth = match m.bandwidth_rad_s {
            Some(b) if b <= BAND.1 => significant(b, 3),
            Some(b) => format!("{} (extrapolated)", significant(b, 3)),
            None => "> 100".into(),
        };
        let _ = writeln!(
            text,
            "{:<5} {:<5} {:<18} {:<19} {:<14} {:<10} {}",
            r.robot,
            r.axis.name(),
            bandwidth,
            format!(
                "{} %",
                significant(100.0 * r.max_harmonic_ratio(E_BAND.0, E_BAND.1), 2)
            ),
            format!(
                "{} %",
                significant(100.0 * r.max_harmonic_ratio(BAND.0, BAND.1), 2)
            ),
            format!("{} %", significant(100.0 * m.max_relative_error, 2)),
            refused(r).len()
        );
    }
    let _ = writeln!(
        text,
        "\nsup |E_t,s(jω)| over [{}, {}] rad/s, fitted models (measured points)",
        E_BAND.0, E_BAND.1
    );
    let _ = writeln!(text, "source  x                 y                 z");
    for s in 1..specs.len() {
        let _ = write!(text, "{:<7}", specs[s].name);
        for a in 0..3 {
            let e = &table[(s - 1) * 3 + a];
            let _ = write!(
                text,
                " {:<17}",
                format!(
                    "{} ({})",
                    significant(e.fitted, 3),
                    significant(e.measured, 3)
                )
            );
        }
        text.push('\n');
    }
    print!("{text}");
    Ok(())
}
