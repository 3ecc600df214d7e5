//! The TOML input files: `[systems.NAME]` transfer functions and desired trajectories.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use shareguard::{SumOfSinusoids, Trajectory};
use shareguard_lti::TransferFunction;

use crate::error::{input, CliError, CliResult};

/// A baseline system as written in the file (coefficients highest power first, delay in s).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SystemSpec {
    pub num: Vec<f64>,
    pub den: Vec<f64>,
    #[serde(default)]
    pub delay: f64,
}

/// A desired trajectory: a sum of sinusoids on [0, duration], or the samples of a CSV file
/// (exactly one of `expression` and `file`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    /// A sum of sinusoids, `0.25*sin(1.087*t) + …` (m, rad/s, rad); needs `duration`.
    pub expression: Option<String>,
    /// Seconds of `expression` (a file's rows set its own).
    pub duration: Option<f64>,
    /// A trajectory CSV (`t` in s and an axis column `x`, `y` or `z` in m), relative to the TOML
    /// file ([`shareguard::sampled_trajectory`]).
    pub file: Option<String>,
    /// The column of `file` to fly when it has several axes.
    pub axis: Option<String>,
}

/// Optional defaults of `analyze` (command-line flags override them); `analyze` checks each
/// against its range and names the key.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalyzeSpec {
    pub target: Option<String>,
    pub sources: Option<Vec<String>>,
    /// W = [ω_min, ω_max], rad/s: exactly two numbers.
    pub band: Option<Vec<f64>>,
    pub pade_order: Option<usize>,
    pub sample_period: Option<f64>,
}

/// `[certify]`: Algorithm 1 on simulated robots (the systems plus measurement noise). Its optional
/// keys are [`shareguard::estimator::EstimatorOptions`]'s, spelled out here rather than
/// `#[serde(flatten)]`ed: with flatten, serde accepts unknown keys silently (measured), and a
/// misspelt key must be refused with its line.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CertifySpec {
    pub target: String,
    pub sources: Vec<String>,
    /// W = [ω_min, ω_max], rad/s: exactly two numbers (checked by `certify`, which names the key).
    pub band: Vec<f64>,
    /// Standard deviation of the measurement noise of every robot's output.
    pub noise_std: f64,
    /// Amplitude of the excitation sinusoid.
    pub amplitude: f64,
    #[serde(default)]
    pub seed: u64,
    /// "matern52" (default) or "squared_exponential".
    pub kernel: Option<shareguard_gp::Kernel>,
    /// GP input: "linear" ω (default) or "log" ω.
    pub input: Option<shareguard::estimator::InputTransform>,
    pub relative_tolerance: Option<f64>,
    pub consecutive: Option<usize>,
    pub min_iterations: Option<usize>,
    pub max_iterations: Option<usize>,
    /// Seconds of settling before the fit window, at least (also `min_settle_s`, the study's name).
    #[serde(alias = "min_settle_s")]
    pub min_settle: Option<f64>,
    /// Settling in periods 2π/ω, when longer than `min_settle`.
    pub settle_periods: Option<f64>,
    /// Whole periods in the fit window…
    pub periods: Option<f64>,
    /// … or more, to fill this many seconds (also `min_window_s`).
    #[serde(alias = "min_window_s")]
    pub min_window: Option<f64>,
    /// Sample period of references and logs, s (also `sample_period_s`).
    #[serde(alias = "sample_period_s")]
    pub sample_period: Option<f64>,
    /// Grid points of the acquisition over W.
    pub grid_points: Option<usize>,
    /// How Algorithm 1 experiments: "multisine" (default: several frequencies per flight, chosen
    /// jointly) or "paper" (one sinusoid per experiment, the paper's Algorithm 1).
    pub design: Option<shareguard::estimator::Design>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSpec {
    systems: BTreeMap<String, SystemSpec>,
    #[serde(default)]
    trajectories: Vec<TrajectorySpec>,
    #[serde(default)]
    analyze: AnalyzeSpec,
    certify: Option<CertifySpec>,
}

/// A validated input file.
pub struct SystemsFile {
    pub path: String,
    pub systems: BTreeMap<String, TransferFunction>,
    pub trajectories: Vec<Trajectory>,
    pub analyze: AnalyzeSpec,
    pub certify: Option<CertifySpec>,
}

impl SystemsFile {
    pub fn load(path: &Path) -> CliResult<Self> {
        let name = path.display().to_string();
        let text = crate::files::read_text(path, "configuration", crate::files::MAX_CONFIG_BYTES)?;
        Self::parse(&name, &text, path.parent().unwrap_or(Path::new("")))
    }

    /// The file `name` with contents `text`; a trajectory's `file` is read relative to `folder`.
    pub fn parse(name: &str, text: &str, folder: &Path) -> CliResult<Self> {
        let spec: FileSpec = toml::from_str(text).map_err(|e| toml_error(name, text, &e))?;
        if spec.systems.is_empty() {
            return input(format!(
                "{name}: no systems: add a [systems.NAME] table with num and den"
            ));
        }
        let mut systems = BTreeMap::new();
        for (system_name, s) in &spec.systems {
            // The name becomes a plot file name: the documented character set, no path.
            shareguard::names::check_name(system_name).map_err(|e| {
                CliError::Input(format!(
                    "{name}: [systems.{:?}]: {e}",
                    shareguard::text::quote(system_name)
                ))
            })?;
            let tf = shareguard::analysis::check_system(&s.num, &s.den, s.delay).map_err(|e| {
                CliError::Input(format!(
                    "{name}: [systems.{system_name}] {}: {}",
                    e.key, e.message
                ))
            })?;
            systems.insert(system_name.clone(), tf);
        }
        let mut trajectories = Vec::new();
        for (i, t) in spec.trajectories.iter().enumerate() {
            trajectories.push(trajectory(name, i + 1, t, folder)?);
        }
        Ok(Self {
            path: name.to_string(),
            systems,
            trajectories,
            analyze: spec.analyze,
            certify: spec.certify,
        })
    }

    /// The system called `name`, or an error listing those the file has.
    pub fn system(&self, name: &str) -> CliResult<&TransferFunction> {
        self.systems.get(name).ok_or_else(|| {
            CliError::Input(format!(
                "{}: no system `{}`; the file defines: {}",
                self.path,
                shareguard::text::quote(name),
                shareguard::text::clip(
                    &self.systems.keys().cloned().collect::<Vec<_>>().join(", "),
                    200
                )
            ))
        })
    }
}

/// Entry `entry` (1-based) of `[[trajectories]]`: its expression, or its file read relative to
/// `folder`; every error names the entry and the key.
fn trajectory(
    name: &str,
    entry: usize,
    spec: &TrajectorySpec,
    folder: &Path,
) -> CliResult<Trajectory> {
    let at = |key: &str, message: String| {
        let key = if key.is_empty() {
            String::new()
        } else {
            format!(" {key}")
        };
        CliError::Input(format!(
            "{name}: [[trajectories]] entry {entry}{key}: {message}"
        ))
    };
    match (&spec.expression, &spec.file) {
        (Some(expression), None) => {
            if spec.axis.is_some() {
                return Err(at("axis", "only with `file` (an expression is one axis)".into()));
            }
            let Some(duration) = spec.duration else {
                return Err(at(
                    "duration",
                    "missing: give the expression's duration in seconds, e.g. duration = 20.0"
                        .into(),
                ));
            };
            SumOfSinusoids::parse(expression, duration)
                .map(Trajectory::from)
                .map_err(|e| {
                    let key = match e {
                        shareguard::TrajectoryError::Duration(_) => "duration",
                        _ => "expression",
                    };
                    at(key, e.to_string())
                })
        }
        (None, Some(file)) => {
            if let Some(duration) = spec.duration {
                return Err(at(
                    "duration",
                    format!(
                        "= {}: a file's rows set its duration: remove the key",
                        shareguard::text::number(duration)
                    ),
                ));
            }
            let mut axes = crate::files::read_trajectory(&folder.join(file), file)?;
            let index = match &spec.axis {
                None if axes.len() == 1 => 0,
                None => {
                    return Err(at(
                        "file",
                        format!(
                            "`{}` has the axes {}: choose one with axis = \"{}\"",
                            shareguard::text::quote(file),
                            axes.iter().map(|a| a.axis.as_str()).collect::<Vec<_>>().join(", "),
                            axes[0].axis
                        ),
                    ))
                }
                Some(axis) => axes.iter().position(|a| &a.axis == axis).ok_or_else(|| {
                    at(
                        "axis",
                        format!(
                            "`{}` is not a column of `{}` (it has {})",
                            shareguard::text::quote(axis),
                            shareguard::text::quote(file),
                            axes.iter().map(|a| a.axis.as_str()).collect::<Vec<_>>().join(", ")
                        ),
                    )
                })?,
            };
            Ok(Trajectory::Sampled(axes.swap_remove(index)))
        }
        (Some(_), Some(_)) => Err(at(
            "",
            "has both `expression` and `file`: keep exactly one".into(),
        )),
        (None, None) => Err(at(
            "",
            "has neither `expression` nor `file`: give expression = \"0.25*sin(1.087*t)\" with duration, or file = \"path.csv\"".into(),
        )),
    }
}

/// `FILE:LINE:COLUMN: message`, one line, from a TOML error.
pub fn toml_error(name: &str, text: &str, error: &toml::de::Error) -> CliError {
    let message = shareguard::text::shorten_quotes(&error.message().replace('\n', " "));
    match error.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map(|i| i + 1).unwrap_or(0) + 1;
            CliError::Input(format!("{name}:{line}:{column}: {message}"))
        }
        None => CliError::Input(format!("{name}: {message}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error_of(text: &str) -> String {
        match SystemsFile::parse("f.toml", text, Path::new(".")) {
            Err(e) => e.message().to_string(),
            Ok(_) => panic!("accepted"),
        }
    }

    #[test]
    fn errors_name_file_line_and_field() {
        assert!(error_of("[systems.a]\nnum = [1.0,,]\nden = [1.0]").starts_with("f.toml:2:"));
        let e = error_of("[systems.a]\nnum = [1.0, 2.0, 3.0]\nden = [1.0, 1.0]");
        assert!(e.contains("[systems.a]") && e.contains("improper"), "{e}");
        let e = error_of("[systems.a]\nnum = [nan]\nden = [1.0, 1.0]");
        assert!(e.contains("not finite"), "{e}");
        let e = error_of("[systems.a]\nnum = [1.0]\nden = [1.0, 1.0]\ndelay = -0.1");
        assert!(e.contains("delay"), "{e}");
        let e = error_of("[systems.a]\nnum = [1.0]\nden = [1.0, 1.0]\ndelai = 0.1");
        assert!(e.starts_with("f.toml:4:") && e.contains("delai"), "{e}");
    }
}
