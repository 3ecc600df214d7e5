//! `shareguard fly`: one simulated quadrotor of the fleet on a 3-D trajectory, flown as the
//! baseline reference (y_r = y_d); time series as CSV, ‖e‖₂ per axis and in 3-D, SVG plots.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use serde_json::json;
use shareguard::limits::MAX_SIGNAL_SECONDS;
use shareguard::trajectory::{Onset, SumOfSinusoids, Trajectory};
use shareguard_inverse::transfer::{axis_errors, paper_axes};
use shareguard_lti::signal::{combined_norm, two_norm};
use shareguard_quadrotor::{fleet, Axis, Flight3, FlightError, Quadrotor, Reference3, ROBOT_NAMES};

use crate::error::{input, CliError, CliResult};
use crate::format::significant;
use crate::report::plots::{write_svg, Chart, Scale, Series};

const SAMPLE_PERIOD_S: f64 = 0.01;

/// The desired trajectory of `fly`, `transfer` and `study certify`.
#[derive(clap::Args)]
pub struct DesiredArgs {
    /// `paper-1` … `paper-5`, sums of sinusoids per axis, `x=0.25*sin(1.1*t); z=0.1*sin(0.5*t)`
    /// (axes left out hold 0), or a CSV file `PATH.csv` with a `t` column (s) and columns `x`,
    /// `y`, `z` (m, any subset; time increasing, not necessarily uniform, interpolated linearly).
    #[arg(long)]
    pub trajectory: String,
    /// Flight time, s [default: 30; a CSV's rows set its own].
    #[arg(long)]
    pub duration: Option<f64>,
    /// Seconds in hover at the origin before the trajectory starts, s.
    #[arg(long, value_name = "S", default_value_t = Onset::FROM_HOVER.hold_s)]
    pub hold: f64,
    /// Seconds of the smooth ramp (y_d × 10u³ − 15u⁴ + 6u⁵) from hover onto the trajectory, s
    /// (a CSV's samples too); `--hold 0 --ramp 0` flies y_d as written from t = 0.
    #[arg(long, value_name = "S", default_value_t = Onset::FROM_HOVER.ramp_s)]
    pub ramp: f64,
    /// The duration of a CSV trajectory, once read.
    #[arg(skip)]
    read_duration: std::cell::Cell<Option<f64>>,
}

/// Seconds of an expression trajectory when `--duration` is not given.
const DEFAULT_DURATION_S: f64 = 30.0;

impl DesiredArgs {
    /// Whether `--trajectory` names a CSV file (it ends in `.csv`).
    pub fn is_file(&self) -> bool {
        self.trajectory
            .trim()
            .to_ascii_lowercase()
            .ends_with(".csv")
    }

    /// The flight time, s: `--duration`, or a CSV's own once [`DesiredArgs::sample`] read it.
    pub fn duration_s(&self) -> f64 {
        self.read_duration
            .get()
            .or(self.duration)
            .unwrap_or(DEFAULT_DURATION_S)
    }

    /// The three axes' trajectories (a CSV's axes left out hold 0), without an onset.
    fn trajectories(&self) -> CliResult<[Trajectory; 3]> {
        if !self.is_file() {
            let duration = self.duration_s();
            check_duration(duration, "--duration")?;
            return Ok(parse_trajectory(&self.trajectory, duration)?.map(Trajectory::from));
        }
        let path = self.trajectory.trim();
        let axes = crate::files::read_trajectory(std::path::Path::new(path), path)?;
        let duration = axes[0].duration_s();
        if let Some(given) = self.duration {
            return input(format!(
                "--duration {}: the CSV trajectory {path} lasts as its rows ({} s): leave --duration out",
                significant(given, 6),
                significant(duration, 6)
            ));
        }
        check_duration(duration, &format!("{path}: its rows last"))?;
        self.read_duration.set(Some(duration));
        let zero = || -> CliResult<Trajectory> {
            SumOfSinusoids::parse("0", duration)
                .map(Trajectory::from)
                .map_err(|e| CliError::Input(format!("{path}: {e}")))
        };
        let mut out = [zero()?, zero()?, zero()?];
        for axis in axes {
            if let Some(i) = Axis::ALL.iter().position(|a| a.name() == axis.axis) {
                out[i] = Trajectory::Sampled(axis);
            }
        }
        Ok(out)
    }

    /// y_d sampled every 10 ms, or the input error naming the flag (or the file's line) at fault.
    pub fn sample(&self) -> CliResult<Reference3> {
        let trajectory = self.trajectories()?;
        let duration = self.duration_s();
        let (hold, ramp) = (significant(self.hold, 6), significant(self.ramp, 6));
        let onset = Onset::new(self.hold, self.ramp)
            .map_err(|e| CliError::Input(format!("--hold {hold} --ramp {ramp}: {e}")))?;
        if onset.seconds() >= duration {
            return input(format!(
                "--hold {hold} --ramp {ramp}: the onset takes the whole {} s flight; shorten it or give a longer --duration",
                significant(duration, 6)
            ));
        }
        let trajectory = trajectory.map(|y| y.with_onset(onset));
        // The work of sampling (terms × samples per axis) is bounded before it is done.
        for (axis, y) in Axis::ALL.iter().zip(&trajectory) {
            y.sample_count(SAMPLE_PERIOD_S).map_err(|e| {
                CliError::Input(format!(
                    "--trajectory `{}` ({}): {e}",
                    shown(&self.trajectory),
                    axis.name()
                ))
            })?;
        }
        // Reference3::sample's grid: round(T/Δt) samples at kΔt.
        let samples = (duration / SAMPLE_PERIOD_S).round() as usize;
        Ok(Reference3 {
            sample_period_s: SAMPLE_PERIOD_S,
            axes: trajectory.each_ref().map(|y| {
                (0..samples)
                    .map(|k| y.value(k as f64 * SAMPLE_PERIOD_S))
                    .collect()
            }),
        })
    }

    /// Adds `trajectory` (the expression, or the CSV's path), `duration_s`, `hold_s` and
    /// `ramp_s` to a JSON object.
    pub fn add_to(&self, out: &mut serde_json::Value) {
        if let Some(map) = out.as_object_mut() {
            map.insert("trajectory".into(), json!(self.trajectory));
            map.insert("duration_s".into(), json!(self.duration_s()));
            map.insert("hold_s".into(), json!(self.hold));
            map.insert("ramp_s".into(), json!(self.ramp));
        }
    }

    /// `paper-1, 30 s (1 s hover, 6 s ramp)`.
    pub fn describe(&self) -> String {
        let onset = if self.hold == 0.0 && self.ramp == 0.0 {
            "from t = 0, no onset".to_string()
        } else {
            format!("{} s hover, {} s ramp", self.hold, self.ramp)
        };
        let duration = if self.is_file() {
            significant(self.duration_s(), 6)
        } else {
            self.duration_s().to_string()
        };
        format!("{}, {duration} s ({onset})", self.trajectory)
    }
}

/// A flight time between 1 s and [`MAX_SIGNAL_SECONDS`], or an error starting with `what`.
fn check_duration(duration: f64, what: &str) -> CliResult<()> {
    if duration.is_finite() && (1.0..=MAX_SIGNAL_SECONDS).contains(&duration) {
        return Ok(());
    }
    input(format!(
        "{what} {}: give a flight time between 1 and {MAX_SIGNAL_SECONDS} s",
        significant(duration, 6)
    ))
}

/// One simulated flight of `fly` and `transfer`: the trajectory, the noise seed and the outputs.
#[derive(clap::Args)]
pub struct FlightArgs {
    #[command(flatten)]
    pub desired: DesiredArgs,
    /// Seed of the measurement noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write the time series as CSV, `t` and y_d, y_r, y_a per axis (`t,x_d,x_r,x_a,…`; with a
    /// module on its own robot, the log `study certify --source-residual` reads).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Write SVG plots of the trajectories per axis into DIR.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

impl FlightArgs {
    /// Refuses an `--out` that is a folder before anything is flown.
    pub fn check_out(&self) -> CliResult<()> {
        match &self.out {
            Some(path) if path.is_dir() => input(format!(
                "--out {}: is a folder; give the CSV file's name",
                path.display()
            )),
            _ => Ok(()),
        }
    }
}

#[derive(clap::Args)]
pub struct FlyArgs {
    /// The robot: t (Crazyflie 2.0 target), s1 … s5.
    pub robot: String,
    #[command(flatten)]
    pub flight: FlightArgs,
}

/// The spec of robot `name`, or an input error listing the valid names.
pub fn robot_spec(name: &str) -> CliResult<fleet::RobotSpec> {
    fleet::robot(name).ok_or_else(|| {
        CliError::Input(format!(
            "unknown robot `{name}`: choose one of {}",
            ROBOT_NAMES.join(", ")
        ))
    })
}

/// `text` as quoted in an error: at most 60 characters (a long expression is not echoed whole).
fn shown(text: &str) -> String {
    const SHOWN: usize = 60;
    if text.chars().count() <= SHOWN {
        text.to_string()
    } else {
        format!("{}…", text.chars().take(SHOWN).collect::<String>())
    }
}

/// The three axes' trajectories from a `--trajectory` spec, without an onset.
pub fn parse_trajectory(spec: &str, duration: f64) -> CliResult<[SumOfSinusoids; 3]> {
    let at =
        |message: String| CliError::Input(format!("--trajectory `{}`: {message}", shown(spec)));
    let parse = |e: &str| SumOfSinusoids::parse(e, duration).map_err(|err| at(err.to_string()));
    if let Some(n) = spec.trim().strip_prefix("paper-") {
        return n
            .parse::<usize>()
            .ok()
            .filter(|k| (1..=5).contains(k))
            .map(|k| paper_axes(k - 1, duration, Onset::NONE))
            .ok_or_else(|| at("the paper's trajectories are paper-1 … paper-5".into()));
    }
    let mut axes: [Option<SumOfSinusoids>; 3] = [None, None, None];
    for part in spec.split(';').map(str::trim).filter(|p| !p.is_empty()) {
        let (name, expression) = part.split_once('=').ok_or_else(|| {
            at(format!(
                "`{}`: write AXIS=EXPRESSION, e.g. x=0.25*sin(1.1*t)",
                shareguard::text::quote(part)
            ))
        })?;
        let index = match name.trim() {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            other => {
                return Err(at(format!(
                    "unknown axis `{}`: use x, y or z",
                    shareguard::text::quote(other)
                )))
            }
        };
        if axes[index].is_some() {
            return Err(at(format!("axis {} given twice", name.trim())));
        }
        axes[index] = Some(parse(expression)?);
    }
    if axes.iter().all(Option::is_none) {
        return Err(at(
            "give paper-1 … paper-5 or at least one AXIS=EXPRESSION".into()
        ));
    }
    let [x, y, z] = axes;
    let zero = || parse("0");
    Ok([
        x.map_or_else(zero, Ok)?,
        y.map_or_else(zero, Ok)?,
        z.map_or_else(zero, Ok)?,
    ])
}

/// The time series of a flight as CSV: `t` and y_d, y_r, y_a per axis
/// (`t,x_d,x_r,x_a,y_d,y_r,y_a,z_d,z_r,z_a`), positions to 6 decimals.
pub fn write_flight_csv(
    path: &std::path::Path,
    desired: &Reference3,
    flight: &Flight3,
) -> CliResult<()> {
    let mut csv = String::from("t,x_d,x_r,x_a,y_d,y_r,y_a,z_d,z_r,z_a\n");
    for k in 0..desired.len() {
        let _ = write!(csv, "{:.2}", k as f64 * desired.sample_period_s);
        for i in 0..3 {
            let _ = write!(
                csv,
                ",{:.6},{:.6},{:.6}",
                desired.axes[i][k], flight.reference[i][k], flight.output[i][k]
            );
        }
        csv.push('\n');
    }
    crate::files::write_atomic(path, csv.as_bytes())
}

/// Envelope and reference errors are the user's; divergence is a run-time failure.
pub fn flight_error(e: FlightError) -> CliError {
    match e {
        FlightError::Diverged { .. } | FlightError::InvalidSpec { .. } => {
            CliError::Runtime(e.to_string())
        }
        _ => CliError::Input(e.to_string()),
    }
}

pub fn run(args: &FlyArgs) -> CliResult<()> {
    let spec = robot_spec(&args.robot)?;
    args.flight.check_out()?;
    let reference = args.flight.desired.sample()?;
    let description = spec.description.clone();
    let spec_name = spec.name.clone();
    let mut quadrotor = Quadrotor::new(spec, args.flight.seed).map_err(flight_error)?;
    let flight = quadrotor.fly(&reference).map_err(flight_error)?;
    let dt = flight.sample_period_s;
    let errors = axis_errors(&reference, &flight.output);
    let total = combined_norm(&errors);
    let desired: Vec<f64> = (0..3).map(|i| two_norm(&flight.reference[i], dt)).collect();

    if let Some(path) = &args.flight.out {
        write_flight_csv(path, &reference, &flight)?;
    }
    if let Some(dir) = &args.flight.plot {
        crate::files::create_folder(dir)?;
        for axis in Axis::ALL {
            let i = axis.index();
            let t = |k: usize| k as f64 * dt;
            let series = |v: &[f64]| v.iter().enumerate().map(|(k, y)| (t(k), *y)).collect();
            let title = format!("{} ({}): {}", args.robot, description, axis.name());
            let y_label = format!("{} (m)", axis.name());
            let chart = Chart {
                title: &title,
                x_label: "t (s)",
                y_label: &y_label,
                x_scale: Scale::Linear,
                y_scale: Scale::Linear,
                series: vec![
                    Series::line("y_d = y_r", series(&flight.reference[i])),
                    Series::line("y_a", series(&flight.output[i])),
                ],
            };
            write_svg(
                // The fleet's name (from a fixed list), never the typed text.
                &dir.join(format!("fly_{}_{}.svg", spec_name, axis.name())),
                &chart,
            )?;
        }
    }
    if args.flight.json {
        let axes: serde_json::Map<String, serde_json::Value> = Axis::ALL
            .iter()
            .map(|a| {
                let i = a.index();
                (
                    a.name().to_string(),
                    json!({"error_2norm": errors[i], "desired_2norm": desired[i]}),
                )
            })
            .collect();
        let mut out = json!({
            "robot": args.robot,
            "description": description,
            "sample_period_s": dt,
            "seed": args.flight.seed,
            "axes": axes,
            "error_2norm_3d": total,
            "max_tilt_deg": flight.max_tilt_rad.to_degrees(),
            "saturated_fraction": flight.saturated_fraction,
        });
        args.flight.desired.add_to(&mut out);
        println!("{}", serde_json::to_string_pretty(&out).context("JSON")?);
        return Ok(());
    }
    let mut text = format!(
        "robot {} ({description}), trajectory {}, seed {}\n",
        args.robot,
        args.flight.desired.describe(),
        args.flight.seed
    );
    for a in Axis::ALL {
        let i = a.index();
        let _ = writeln!(
            text,
            "  {}: ‖e‖₂ = {} m·s^½  (‖y_d‖₂ = {})",
            a.name(),
            significant(errors[i], 4),
            significant(desired[i], 4)
        );
    }
    let _ = writeln!(
        text,
        "  3-D ‖e‖₂ = {} m·s^½; largest tilt {}°, rotor saturation in {} % of updates",
        significant(total, 4),
        significant(flight.max_tilt_rad.to_degrees(), 3),
        significant(100.0 * flight.saturated_fraction, 2)
    );
    print!("{text}");
    Ok(())
}
