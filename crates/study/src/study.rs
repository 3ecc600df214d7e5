//! A study: its configuration, its store, and Algorithm 1 per axis rebuilt from the stored samples.
//!
//! Iteration k of an axis is complete when the target and every source have a sample for their
//! plan `AXIS-k-ROBOT`; the complete iterations, in order, are the estimator's observations, and its
//! suggestion after them is iteration k's frequency. Samples of an incomplete iteration are kept and
//! wait for the others.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};
use shareguard::bound::{residual_bound, Verdict};
use shareguard::estimator::{
    ConvergenceOptions, Design, Estimator, EstimatorConfig, EstimatorError, FlightOptions,
    Observation, SourceEstimate,
};
use shareguard::experiment::{DurationPolicy, ExperimentPlan, FrequencyResponseSample};
use shareguard::soundness::{
    self, AxisEvidence, CertifiedVerdict, Evidence, ModuleEvidence, ModuleOrigin, Refusal,
};
use shareguard::spectral::BandSpectrum;
use shareguard::Certificate;

use shareguard::limits::{checked_sample_count, LimitError, MAX_ITERATIONS};
use shareguard::names::{check_name, MAX_NAME_LENGTH};

use crate::envelope::{Envelope, EnvelopeError};
use crate::flight_log::{Columns, FlightLog, LogError, LogReport, ReadOptions};
use crate::store::{Ingested, Store, StoreError, StoredPlan};
use crate::text::{number, quote, shorten_numbers};

/// The study's TOML configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyConfig {
    pub target: String,
    pub sources: Vec<String>,
    /// The axes studied, each with its own estimator (names such as x, y, z).
    pub axes: Vec<String>,
    /// W = [ω_min, ω_max], rad/s.
    pub band: (f64, f64),
    /// The excitation amplitude asked for; each robot flies less where its envelope requires.
    pub amplitude: f64,
    /// The smallest amplitude worth flying (a plan the envelope would shrink below it is refused).
    pub min_amplitude: f64,
    #[serde(default)]
    pub seed: u64,
    #[serde(default, deserialize_with = "strict_convergence")]
    pub convergence: Option<ConvergenceOptions>,
    #[serde(default, deserialize_with = "strict_duration")]
    pub duration: Option<DurationPolicy>,
    /// Per robot, per axis.
    pub envelope: BTreeMap<String, BTreeMap<String, Envelope>>,
    /// How Algorithm 1 experiments, as written: "multisine" (one flight per robot per iteration
    /// carrying every axis at its own frequencies, `crate::flights`) or "paper" (one sinusoid per
    /// axis and robot per iteration); `None` when the key is left out.
    #[serde(default, rename = "design")]
    written_design: Option<Design>,
    /// The design the study flies: the written one, else the study's default — multisine for a
    /// study created now ([`NEW_STUDY_DESIGN`]), the paper's for one created before the default
    /// changed (its store records no default, [`Store::default_design`]), so that a study never
    /// changes design between two of its commands.
    #[serde(skip)]
    pub design: Design,
}

/// The design of a new study whose configuration leaves `design` out.
pub const NEW_STUDY_DESIGN: Design = Design::Multisine;

/// The design of a study whose store records no default: one created before the default was the
/// multi-frequency design.
const LEGACY_STUDY_DESIGN: Design = Design::Paper;

/// `[convergence]` as written: any fields of [`ConvergenceOptions`] (a missing one takes
/// `certify`'s default), and no other key.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ConvergenceSection {
    relative_tolerance: Option<f64>,
    consecutive: Option<usize>,
    min_iterations: Option<usize>,
    max_iterations: Option<usize>,
}

/// `[duration]` as written: any fields of [`DurationPolicy`] (a missing one takes `certify`'s
/// default) under the study's names or `certify`'s (`min_settle`, `min_window`, `sample_period`),
/// and no other key.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DurationSection {
    #[serde(alias = "min_settle")]
    min_settle_s: Option<f64>,
    settle_periods: Option<f64>,
    periods: Option<f64>,
    #[serde(alias = "min_window")]
    min_window_s: Option<f64>,
    #[serde(alias = "sample_period")]
    sample_period_s: Option<f64>,
}

fn strict_convergence<'de, D: serde::Deserializer<'de>>(
    deserializer: D,
) -> Result<Option<ConvergenceOptions>, D::Error> {
    let section = ConvergenceSection::deserialize(deserializer)?;
    let defaults = ConvergenceOptions::default();
    Ok(Some(ConvergenceOptions {
        relative_tolerance: section
            .relative_tolerance
            .unwrap_or(defaults.relative_tolerance),
        consecutive: section.consecutive.unwrap_or(defaults.consecutive),
        min_iterations: section.min_iterations.unwrap_or(defaults.min_iterations),
        max_iterations: section.max_iterations.unwrap_or(defaults.max_iterations),
    }))
}

fn strict_duration<'de, D: serde::Deserializer<'de>>(
    deserializer: D,
) -> Result<Option<DurationPolicy>, D::Error> {
    let section = DurationSection::deserialize(deserializer)?;
    let defaults = DurationPolicy::default();
    Ok(Some(DurationPolicy {
        min_settle_s: section.min_settle_s.unwrap_or(defaults.min_settle_s),
        settle_periods: section.settle_periods.unwrap_or(defaults.settle_periods),
        periods: section.periods.unwrap_or(defaults.periods),
        min_window_s: section.min_window_s.unwrap_or(defaults.min_window_s),
        sample_period_s: section.sample_period_s.unwrap_or(defaults.sample_period_s),
    }))
}

/// The study's TOML key of an [`EstimatorConfig`] field path as [`shareguard::settings::InvalidSetting`] names it:
/// `duration.sample_period_s` is `[duration] sample_period_s`, `band` is `band`.
pub fn toml_key(field: &str) -> String {
    match field.split_once('.') {
        Some((section, key)) => format!("[{section}] {key}"),
        None if matches!(field, "duration" | "convergence") => format!("[{field}]"),
        None => field.to_string(),
    }
}

/// Everything that can go wrong with a study, naming the file, key or line.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error("{0}")]
    Config(String),
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error("{path}: {error}")]
    Log { path: String, error: LogError },
    #[error("robot `{robot}`, axis {axis}: {error}")]
    Envelope {
        robot: String,
        axis: String,
        error: EnvelopeError,
    },
    #[error("axis {axis}: {error}")]
    Estimator { axis: String, error: EstimatorError },
    #[error("{0}")]
    Usage(String),
}

/// What kind of failure a [`StudyError`] is, as every front end reports it (the CLI's exit codes,
/// Python's exceptions).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// The input is at fault (a configuration, an argument, a file that is not a study or a log
    /// of the plan): fix it and run again.
    Input,
    /// A flight log refused as a flight fault (cut short, a long gap, not the planned reference,
    /// not linear): fly that experiment again.
    BadLog,
    /// The machine failed: I/O, a full disk, a lock held too long.
    Io,
    /// The numerics failed (an estimator's fit).
    Numerics,
}

impl StudyError {
    /// The kind of this failure.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Self::Estimator { .. } => ErrorKind::Numerics,
            Self::Store(store) if store.is_io() => ErrorKind::Io,
            Self::Log { error, .. } if error.is_flight_fault() => ErrorKind::BadLog,
            _ => ErrorKind::Input,
        }
    }
}

impl StudyConfig {
    /// Parses and checks `text` (named `file` in messages: `FILE:LINE:COLUMN` for syntax errors):
    /// every setting in its range ([`EstimatorConfig::validate`]), names usable as file names,
    /// no robot or axis twice, and exactly one envelope per robot and axis, each able to fly all
    /// of W. A `design` left out is [`NEW_STUDY_DESIGN`].
    pub fn parse(file: &str, text: &str) -> Result<Self, StudyError> {
        Self::parse_with_default(file, text, NEW_STUDY_DESIGN)
    }

    /// [`StudyConfig::parse`] with `default_design` for a `design` left out.
    pub fn parse_with_default(
        file: &str,
        text: &str,
        default_design: Design,
    ) -> Result<Self, StudyError> {
        let mut config: Self = toml::from_str(text).map_err(|e| {
            let location = e
                .span()
                .map(|span| {
                    let before = &text[..span.start.min(text.len())];
                    let line = before.matches('\n').count() + 1;
                    let column = before.chars().count()
                        - before
                            .rfind('\n')
                            .map_or(0, |i| before[..=i].chars().count())
                        + 1;
                    format!(":{line}:{column}")
                })
                .unwrap_or_default();
            let message = e
                .message()
                .replace('\n', " ")
                .replace("unknown field", "unknown key")
                .replace("missing field", "missing key");
            StudyError::Config(format!(
                "{file}{location}: {}",
                shareguard::text::shorten_quotes(&message)
            ))
        })?;
        config.design = config.written_design.unwrap_or(default_design);
        let bad = |message: String| Err(StudyError::Config(format!("{file}: {message}")));
        if config.sources.is_empty() {
            return bad("sources: give at least one source robot".into());
        }
        if config.axes.is_empty() {
            return bad("axes: give at least one axis, e.g. [\"x\"]".into());
        }
        // The axes' estimators differ in their seeds only.
        if let Err(e) = config.estimator_config(0).validate() {
            return bad(format!(
                "{} = {}: {}",
                toml_key(e.field),
                shorten_numbers(&e.value),
                shorten_numbers(&e.expected)
            ));
        }
        if !(config.min_amplitude.is_finite()
            && config.min_amplitude > 0.0
            && config.min_amplitude <= config.amplitude)
        {
            return bad(format!(
                "min_amplitude = {}: must be > 0 and at most amplitude ({})",
                number(config.min_amplitude),
                number(config.amplitude)
            ));
        }
        for axis in &config.axes {
            if check_name(axis).is_err() || axis.contains('-') {
                return bad(format!(
                    "axes: `{}` is not an axis name: use 1 to {MAX_NAME_LENGTH} ASCII letters, digits, `_` or `.` (no `-`: plan ids are AXIS-ITERATION-ROBOT)",
                    quote(axis)
                ));
            }
        }
        if let Some(axis) = shareguard::names::first_repeated(&config.axes) {
            return bad(format!("axes: `{axis}` is listed twice"));
        }
        let names = config.robots();
        if let Some(name) = shareguard::names::first_repeated(&names) {
            return bad(format!("robot `{}` is named twice", quote(name)));
        }
        for (i, name) in names.iter().enumerate() {
            if let Err(error) = check_name(name) {
                let key = if i == 0 { "target" } else { "sources" };
                return bad(format!("{key}: robot {error}"));
            }
            for axis in &config.axes {
                // The longest plan id this robot and axis can have becomes a file name too.
                let longest = Self::longest_plan_id(axis, name);
                if check_name(&longest).is_err() {
                    return bad(format!(
                        "robot `{name}` on axis `{axis}`: plan ids such as `{longest}` exceed {MAX_NAME_LENGTH} characters; use shorter names"
                    ));
                }
            }
        }
        let (low, high) = config.band;
        let policy = config.duration.unwrap_or_default();
        for name in &names {
            for axis in &config.axes {
                let envelope = config
                    .envelope
                    .get(*name)
                    .and_then(|axes| axes.get(axis))
                    .ok_or_else(|| {
                        StudyError::Config(format!(
                            "{file}: no envelope for robot `{name}` on axis {axis}: add [envelope.{name}.{axis}] \
                             with max_amplitude, max_velocity, max_acceleration, max_duration_s"
                        ))
                    })?;
                envelope.validate().map_err(|error| {
                    StudyError::Config(format!("{file}: [envelope.{name}.{axis}]: {error}"))
                })?;
                // Every frequency of W must be flyable, or a study could stall on a plan no robot
                // may fly: the amplitude limits bind at ω_max, the duration at ω_min.
                for k in 0..=64 {
                    let omega = low * (high / low).powf(k as f64 / 64.0);
                    envelope
                        .plan(&policy, omega, config.amplitude, config.min_amplitude)
                        .map_err(|error| {
                            StudyError::Config(format!(
                                "{file}: [envelope.{name}.{axis}] does not allow the whole band: {error}"
                            ))
                        })?;
                }
            }
        }
        for (robot, axes) in &config.envelope {
            if !names.contains(&robot.as_str()) {
                return bad(format!(
                    "[envelope.{}]: `{}` is neither the target nor a source; remove it or add the robot",
                    quote(robot),
                    quote(robot)
                ));
            }
            if let Some(axis) = axes.keys().find(|a| !config.axes.contains(a)) {
                return bad(format!(
                    "[envelope.{robot}.{}]: `{}` is not one of the axes ({})",
                    quote(axis),
                    quote(axis),
                    config.axes.join(", ")
                ));
            }
        }
        Ok(config)
    }

    fn longest_plan_id(axis: &str, robot: &str) -> String {
        Study::id_of(
            Some("00000000"),
            &format!("{axis}-{MAX_ITERATIONS}-{robot}"),
        )
    }

    /// The target first, then the sources.
    pub fn robots(&self) -> Vec<&str> {
        std::iter::once(self.target.as_str())
            .chain(self.sources.iter().map(String::as_str))
            .collect()
    }

    pub(crate) fn estimator_config(&self, axis_index: usize) -> EstimatorConfig {
        let defaults = EstimatorConfig::default();
        let duration = self.duration.unwrap_or(defaults.duration);
        EstimatorConfig {
            band: self.band,
            amplitude: self.amplitude,
            convergence: self.convergence.unwrap_or(defaults.convergence),
            duration,
            seed: self.seed.wrapping_add(axis_index as u64),
            design: self.design,
            // A flight settles as long as a sinusoid's experiment at least does.
            flight: FlightOptions {
                settle_s: duration.min_settle_s,
                ..defaults.flight
            },
            ..defaults
        }
    }
}

/// An experiment a robot should fly next.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NextExperiment {
    pub plan_id: String,
    pub robot: String,
    pub axis: String,
    pub iteration: usize,
    pub omega_rad_s: f64,
    pub amplitude: f64,
    pub settle_s: f64,
    pub periods: f64,
    pub duration_s: f64,
    pub sample_period_s: f64,
}

impl NextExperiment {
    /// The experiment as planned.
    pub fn plan(&self) -> ExperimentPlan {
        ExperimentPlan {
            omega_rad_s: self.omega_rad_s,
            amplitude: self.amplitude,
            settle_s: self.settle_s,
            periods: self.periods,
            sample_period_s: self.sample_period_s,
        }
    }

    /// The reference to fly, A sin(ωt) (the axis' unit), sampled every `sample_period_s` from
    /// t = 0 up to and including the first sample at or past the plan's duration.
    pub fn reference(&self, sample_period_s: f64) -> Result<Vec<f64>, LimitError> {
        let count = checked_sample_count(self.duration_s, sample_period_s)? + 1;
        Ok((0..count)
            .map(|k| self.amplitude * (self.omega_rad_s * (k as f64 * sample_period_s)).sin())
            .collect())
    }
}

/// One axis' share of a bound: Ê* ‖y_d,axis‖₂, or Ê* ‖y_d,axis‖₂ + (1 + Ê*) ‖e_s,s,axis‖₂ when
/// the source's module's own residual on y_d is known.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisBound {
    pub axis: String,
    pub e_hat: f64,
    /// ‖y_d,axis‖₂.
    pub desired_norm: f64,
    /// ‖e_s,s,axis‖₂: the source flying y_d through its own module.
    pub source_residual: Option<f64>,
    pub bound: f64,
    pub converged: bool,
    /// The fraction of ‖y_d,axis‖₂² outside W (upper bound), when the trajectory's samples
    /// were given ([`shareguard::soundness::energy_outside_band`]).
    pub energy_outside_band: Option<f64>,
}

/// One source's certificate for a desired trajectory (Theorem 1 per axis, combined; Remark 1 when
/// the target's baseline error is known).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyCertificate {
    pub source: String,
    pub axes: Vec<AxisBound>,
    /// e* = (Σ_axes (Ê*_axis ‖y_d,axis‖₂)²)^½, or with each axis' residual term when the source's
    /// residual is known.
    pub bound: f64,
    /// Remark 1 against the baseline error; its verdict is `certified`'s (never a guarantee on
    /// evidence that does not support one).
    pub certificate: Option<Certificate>,
    /// Every axis' estimator converged.
    pub converged: bool,
    /// The verdict of `shareguard::soundness::certify` on this evidence, with its reasons.
    pub certified: CertifiedVerdict,
}

/// One axis of a desired trajectory as `Study::certify` takes it.
#[derive(Clone, Debug, PartialEq)]
pub struct DesiredAxis {
    /// `x`, `y` or `z`, as the study's `axes` name them.
    pub axis: String,
    /// ‖y_d,axis‖₂ as flown (with the onset).
    pub norm: f64,
    /// y_d,axis is not identically zero.
    pub has_content: bool,
    /// y_d,axis as flown (with its onset) every `.1` s from t = 0, when known: the study then
    /// checks how much of its energy lies outside its W (soundness rule 5). `None` (norms only)
    /// cannot be checked: such a certificate is not certified, and its reasons say why.
    pub samples: Option<(Vec<f64>, f64)>,
}

impl DesiredAxis {
    /// The axis from y_d,axis sampled every `sample_period_s` from t = 0, as flown.
    pub fn sampled(axis: &str, samples: &[f64], sample_period_s: f64) -> Self {
        Self {
            axis: axis.to_string(),
            norm: shareguard_lti::signal::two_norm(samples, sample_period_s),
            has_content: samples.iter().any(|v| *v != 0.0),
            samples: Some((samples.to_vec(), sample_period_s)),
        }
    }
}

/// Remark 1 with noise on neither side: Ê* estimates |E| of the robots, so the baseline error a
/// log measures in noise of standard deviation σ per sample must lose that noise's energy:
/// ‖e_t,b‖₂ ≈ (Σ_axes max(0, ‖e_meas,axis‖₂² − σ̂_axis² T))^½ over a log of T seconds (noise
/// independent of the error). σ̂ is an upper value of the noise ([`Study::target_noise_std`]), so
/// the correction can only make a guarantee harder; an axis without σ̂ keeps its measured error.
pub fn baseline_without_noise(measured: &[f64], noise_std: &[Option<f64>], seconds: f64) -> f64 {
    measured
        .iter()
        .zip(noise_std)
        .map(|(e, sigma)| {
            let noise = sigma.map_or(0.0, |s| s * s * seconds.max(0.0));
            (e * e - noise).max(0.0)
        })
        .sum::<f64>()
        .sqrt()
}

/// A source's module flown by the source itself on the trajectory (a `--source-residual` log):
/// per axis of the study ‖e_s,s‖₂ and, when the log holds it, the source's output z on y_d's grid
/// (then the certificate may use the module bound on z's spectrum, `shareguard::bound::module_bound`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SourceResidual {
    pub norms: Vec<f64>,
    pub outputs: Option<Vec<Vec<f64>>>,
}

impl From<Vec<f64>> for SourceResidual {
    fn from(norms: Vec<f64>) -> Self {
        Self {
            norms,
            outputs: None,
        }
    }
}

/// One axis' state.
#[derive(Clone, Debug, Serialize)]
pub struct AxisStatus {
    pub axis: String,
    pub iterations: usize,
    pub converged: bool,
    /// True when the estimator stopped (converged or at its iteration limit).
    pub finished: bool,
    /// Per source, in the configuration's order.
    pub estimates: Vec<Option<SourceEstimate>>,
}

/// The whole study's state.
#[derive(Clone, Debug, Serialize)]
pub struct Status {
    pub axes: Vec<AxisStatus>,
    /// Seconds flown per robot: what each stored log spans (its plan's samples × Δt for a log
    /// ingested before the reports were kept), settle included.
    pub robot_seconds: BTreeMap<String, f64>,
    /// Fitted samples from this study's own logs.
    pub samples: usize,
    /// Samples imported from other studies (`study import`).
    pub imported: usize,
}

/// True when `a` and `b` name the same file (through links or different spellings).
fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(a), Ok(b)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return a.dev() == b.dev() && a.ino() == b.ino();
        }
    }
    matches!(
        (std::fs::canonicalize(a), std::fs::canonicalize(b)),
        (Ok(a), Ok(b)) if a == b
    )
}

/// An axis' estimator after its complete iterations, the samples of the next iteration (by robot),
/// and that iteration's imported frequency, if any.
type Replayed = (Estimator, Vec<Option<FrequencyResponseSample>>, Option<f64>);

/// Samples imported from other studies for one axis.
struct ImportedSamples {
    frequencies: Vec<f64>,
    samples: BTreeMap<(String, u64), FrequencyResponseSample>,
}

pub struct Study {
    pub config: StudyConfig,
    store: Store,
    path: std::path::PathBuf,
    file: String,
    /// The study's id, the prefix of its plan ids (`None` for a study made before ids).
    id: Option<String>,
}

impl Study {
    /// A new study at `path` from the configuration `text` (read from `config_file`).
    pub fn create(path: &Path, config_file: &str, text: &str) -> Result<Self, StudyError> {
        let config = StudyConfig::parse(config_file, text)?;
        let store = Store::create(path, text, NEW_STUDY_DESIGN.name())?;
        let id = store.study_id()?;
        Ok(Self {
            config,
            store,
            path: path.to_path_buf(),
            file: path.display().to_string(),
            id,
        })
    }

    /// The study at `path`, for commands that write (`next`, `ingest`, `import`).
    pub fn open(path: &Path) -> Result<Self, StudyError> {
        Self::with_store(path, Store::open(path)?)
    }

    /// The study at `path` opened read-only (`status`, `certify`): nothing is written.
    pub fn open_read_only(path: &Path) -> Result<Self, StudyError> {
        Self::with_store(path, Store::open_read_only(path)?)
    }

    fn with_store(path: &Path, store: Store) -> Result<Self, StudyError> {
        let file = path.display().to_string();
        let default_design = match store.default_design()?.as_deref() {
            None => LEGACY_STUDY_DESIGN,
            Some(name) => Design::from_name(name).ok_or_else(|| {
                StudyError::Store(store.corrupt(
                    "default_design",
                    format!("{name:?} is not a design (\"multisine\" or \"paper\")"),
                ))
            })?,
        };
        let config = StudyConfig::parse_with_default(
            &format!("{file} (stored configuration)"),
            &store.config()?,
            default_design,
        )?;
        let id = store.study_id()?;
        Ok(Self {
            config,
            store,
            path: path.to_path_buf(),
            file,
            id,
        })
    }

    pub fn store(&self) -> &Store {
        &self.store
    }

    /// The study's file, as it was opened.
    pub fn path(&self) -> &Path {
        &self.path
    }

    pub(crate) fn store_mut(&mut self) -> &mut Store {
        &mut self.store
    }

    /// The study file as named in messages.
    pub(crate) fn file_name(&self) -> &str {
        &self.file
    }

    /// `ID-AXIS-ITERATION-ROBOT` (`AXIS-ITERATION-ROBOT` in a study made before ids).
    fn plan_id(&self, axis: &str, iteration: usize, robot: &str) -> String {
        Self::id_of(self.id.as_deref(), &format!("{axis}-{iteration}-{robot}"))
    }

    /// `local` with the study's id before it.
    pub(crate) fn id_of(study: Option<&str>, local: &str) -> String {
        match study {
            Some(id) => format!("{id}-{local}"),
            None => local.to_string(),
        }
    }

    /// The study's id (see [`Store::study_id`]).
    pub fn id(&self) -> Option<&str> {
        self.id.as_deref()
    }

    /// The frequencies at which any source of the study has an imported sample on `axis` (the
    /// first source's first, each in the order it was measured), and those samples by (robot, ω bits). Iteration k < their count
    /// is flown at the k-th of them by the target and by every source without an imported sample
    /// there; a source with one flies nothing.
    fn imports(&self, axis: &str) -> Result<ImportedSamples, StudyError> {
        let imported = self.store.imported(axis)?;
        let mut by_robot: BTreeMap<(String, u64), FrequencyResponseSample> = BTreeMap::new();
        let mut frequencies: Vec<f64> = Vec::new();
        // The sources in the study's order, each's samples in the order it measured them.
        for source in &self.config.sources {
            for (_, sample) in imported.iter().filter(|(robot, _)| robot == source) {
                let w = sample.omega_rad_s;
                if !frequencies.iter().any(|f| f.to_bits() == w.to_bits()) {
                    frequencies.push(w);
                }
                by_robot.insert((source.clone(), w.to_bits()), *sample);
            }
        }
        Ok(ImportedSamples {
            frequencies,
            samples: by_robot,
        })
    }

    /// Axis `axis_index`'s estimator rebuilt from its complete iterations, and the samples of the
    /// iteration after them (by robot; a source's imported sample counts).
    fn replay(
        &self,
        axis_index: usize,
        samples: &BTreeMap<String, FrequencyResponseSample>,
    ) -> Result<Replayed, StudyError> {
        let axis = &self.config.axes[axis_index];
        let estimator_error = |error| StudyError::Estimator {
            axis: axis.clone(),
            error,
        };
        let imports = self.imports(axis)?;
        let mut estimator = Estimator::new(
            self.config.estimator_config(axis_index),
            self.config.sources.len(),
        )
        .map_err(estimator_error)?;
        let robots = self.config.robots();
        for iteration in 0.. {
            let imported = imports.frequencies.get(iteration).copied();
            let found: Vec<Option<FrequencyResponseSample>> = robots
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let own = || samples.get(&self.plan_id(axis, iteration, r)).copied();
                    match imported {
                        Some(w) if i > 0 => imports
                            .samples
                            .get(&(r.to_string(), w.to_bits()))
                            .copied()
                            .or_else(own),
                        _ => own(),
                    }
                })
                .collect();
            if found.iter().any(Option::is_none) || estimator.suggest().is_none() {
                return Ok((estimator, found, imported));
            }
            let target_id = self.plan_id(axis, iteration, &self.config.target);
            let target_plan = self
                .store
                .plan(&target_id)?
                .ok_or_else(|| StoreError::Corrupt {
                    path: self.file.clone(),
                    record: target_id.clone(),
                    message: "a sample without its plan".into(),
                })?
                .plan;
            let mut found = found.into_iter().flatten();
            let Some(target) = found.next() else {
                unreachable!("every robot's sample is present")
            };
            estimator
                .observe(Observation {
                    plan: target_plan,
                    target,
                    sources: found.collect(),
                })
                .map_err(estimator_error)?;
        }
        unreachable!("the loop returns")
    }

    /// Imports every sample `robot` (a source of this study) has in the study at `other`, on this
    /// study's axes and within its band, with their plans and raw logs. Returns how many were new.
    pub fn import(&mut self, other: &Path, robot: &str) -> Result<usize, StudyError> {
        if self.config.design == Design::Multisine {
            return Err(StudyError::Usage(format!(
                "{}: imported samples serve the paper design's iterations only; this study flies the multisine design (its flights carry every robot), so nothing would use them",
                self.file
            )));
        }
        if !self.config.sources.iter().any(|s| s == robot) {
            return Err(StudyError::Usage(format!(
                "{}: `{}` is not a source of this study (sources: {}); only sources' samples serve another target",
                self.file,
                quote(robot),
                self.config.sources.join(", ")
            )));
        }
        if same_file(&self.path, other) {
            return Err(StudyError::Usage(format!(
                "{}: the study to import from is this study itself: give another study's file",
                other.display()
            )));
        }
        let (low, high) = self.config.band;
        let samples: Vec<_> = Store::open_read_only(other)?
            .robot_samples(robot)?
            .into_iter()
            .filter(|(plan, _, _)| {
                self.config.axes.contains(&plan.axis)
                    && (low..=high).contains(&plan.plan.omega_rad_s)
            })
            .collect();
        Ok(self.store.import(&other.display().to_string(), &samples)?)
    }

    fn stored_samples(&self) -> Result<BTreeMap<String, FrequencyResponseSample>, StudyError> {
        Ok(self
            .store
            .samples()?
            .into_iter()
            .map(|(plan, sample)| (plan.id, sample))
            .collect())
    }

    /// The experiments still to fly in the current iteration of every unfinished axis (their plans
    /// are stored, so that a log can be ingested against them).
    pub fn next(&self) -> Result<Vec<NextExperiment>, StudyError> {
        let next = self.planned()?;
        self.store_plans(&next)?;
        Ok(next)
    }

    /// What [`Study::next`] returns, without storing anything: a caller can check the plans (the
    /// CLI checks `--rate` against them) before [`Study::store_plans`] stores them.
    pub fn planned(&self) -> Result<Vec<NextExperiment>, StudyError> {
        let samples = self.stored_samples()?;
        let mut next = Vec::new();
        for (a, axis) in self.config.axes.iter().enumerate() {
            let (estimator, pending, imported) = self.replay(a, &samples)?;
            let Some(suggestion) = estimator.suggest() else {
                continue;
            };
            let omega = imported.unwrap_or(suggestion.omega_rad_s);
            let iteration = estimator.iterations();
            for (robot, sample) in self.config.robots().into_iter().zip(pending) {
                if sample.is_some() {
                    continue;
                }
                let envelope = &self.config.envelope[robot][axis];
                let plan = envelope
                    .plan(
                        &estimator.config().duration,
                        omega,
                        self.config.amplitude,
                        self.config.min_amplitude,
                    )
                    .map_err(|error| StudyError::Envelope {
                        robot: robot.into(),
                        axis: axis.clone(),
                        error,
                    })?;
                let id = self.plan_id(axis, iteration, robot);
                // A plan stored before must be this one (the configuration is never edited).
                if let Some(stored) = self.store.plan(&id)? {
                    if stored.plan != plan || stored.robot != robot || stored.axis != *axis {
                        return Err(StoreError::Corrupt {
                            path: self.file.clone(),
                            record: id,
                            message: "a different experiment is stored under this plan id (was the study's configuration edited?)".into(),
                        }
                        .into());
                    }
                }
                next.push(NextExperiment {
                    plan_id: id,
                    robot: robot.into(),
                    axis: axis.clone(),
                    iteration,
                    omega_rad_s: plan.omega_rad_s,
                    amplitude: plan.amplitude,
                    settle_s: plan.settle_s,
                    periods: plan.periods,
                    duration_s: plan.duration_s(),
                    sample_period_s: plan.sample_period_s,
                });
            }
        }
        Ok(next)
    }

    /// Stores the plans of `experiments` (from [`Study::planned`]), all in one transaction.
    pub fn store_plans(&self, experiments: &[NextExperiment]) -> Result<(), StudyError> {
        let plans: Vec<StoredPlan> = experiments
            .iter()
            .map(|e| StoredPlan {
                id: e.plan_id.clone(),
                axis: e.axis.clone(),
                iteration: e.iteration,
                robot: e.robot.clone(),
                plan: e.plan(),
            })
            .collect();
        Ok(self.store.ensure_plans(&plans)?)
    }

    /// Checks the log `log_file` (its text `content`) against plan `plan_id` of `robot`, fits it and
    /// stores log and sample together. The store is unchanged when anything is wrong.
    pub fn ingest(
        &mut self,
        robot: &str,
        plan_id: &str,
        log_file: &str,
        content: &str,
        columns: &Columns,
        options: ReadOptions,
    ) -> Result<IngestOutcome, StudyError> {
        let stored = self.store.plan(plan_id)?.ok_or_else(|| {
            StudyError::Usage(format!(
                "{}: no plan `{}`; `shareguard study next` lists the planned experiments",
                self.file,
                quote(plan_id)
            ))
        })?;
        if stored.robot != robot {
            return Err(StudyError::Usage(format!(
                "{}: plan `{plan_id}` is for robot `{}`, not `{}`",
                self.file,
                stored.robot,
                quote(robot)
            )));
        }
        let log_error = |error| StudyError::Log {
            path: log_file.into(),
            error,
        };
        let (sample, report) = FlightLog::parse_with(content, columns, options)
            .and_then(|log| log.fit(&stored.plan))
            .map_err(log_error)?;
        let ingested =
            self.store
                .ingest(plan_id, content.as_bytes(), &sample, &report_text(&report))?;
        Ok(IngestOutcome {
            ingested,
            report,
            axes: vec![(stored.axis.clone(), vec![sample])],
            content: Vec::new(),
        })
    }

    /// Every axis' estimator rebuilt from `samples` (the store's), in the study's axis order.
    fn estimators(
        &self,
        samples: &BTreeMap<String, FrequencyResponseSample>,
    ) -> Result<Vec<Estimator>, StudyError> {
        if self.config.design == Design::Multisine {
            return Ok(self.replay_flights()?.0);
        }
        (0..self.config.axes.len())
            .map(|a| self.replay(a, samples).map(|(estimator, _, _)| estimator))
            .collect()
    }

    pub fn status(&self) -> Result<Status, StudyError> {
        let samples = self.stored_samples()?;
        self.status_of(&self.estimators(&samples)?, samples.len())
    }

    /// The status from the axes' rebuilt estimators and the count of stored single-sinusoid
    /// samples (the flights' fitted lines are added to it).
    fn status_of(&self, estimators: &[Estimator], samples: usize) -> Result<Status, StudyError> {
        let axes = self
            .config
            .axes
            .iter()
            .zip(estimators)
            .map(|(axis, estimator)| AxisStatus {
                axis: axis.clone(),
                iterations: estimator.iterations(),
                converged: estimator.converged(),
                finished: estimator.suggest().is_none(),
                estimates: estimator.estimates(),
            })
            .collect();
        let (robot_seconds, lines) = self.seconds_and_lines()?;
        Ok(Status {
            axes,
            robot_seconds,
            samples: samples + lines,
            imported: self.store.imported_count()?,
        })
    }

    /// Seconds flown per robot, as [`Status::robot_seconds`] counts them, without rebuilding any
    /// estimator.
    pub fn robot_seconds(&self) -> Result<BTreeMap<String, f64>, StudyError> {
        self.seconds_and_lines().map(|(seconds, _)| seconds)
    }

    /// Seconds flown per robot (what each stored log spans, its plan's duration for a log stored
    /// before reports) and the fitted lines of the stored flights.
    fn seconds_and_lines(&self) -> Result<(BTreeMap<String, f64>, usize), StudyError> {
        let mut robot_seconds: BTreeMap<String, f64> = self
            .config
            .robots()
            .into_iter()
            .map(|r| (r.to_string(), 0.0))
            .collect();
        let logged = self.store.logged_seconds()?;
        for (plan, _) in self.store.samples()? {
            let planned = plan.plan.sample_count() as f64 * plan.plan.sample_period_s;
            *robot_seconds.entry(plan.robot).or_default() +=
                logged.get(&plan.id).copied().unwrap_or(planned);
        }
        let (lines, flown) = self.flight_totals(&logged)?;
        for (robot, seconds) in flown {
            *robot_seconds.entry(robot).or_default() += seconds;
        }
        Ok((robot_seconds, lines))
    }

    /// The spectrum of the source's logged output `z` (sampled like y_d) against `upper`, when the
    /// residual log gave z and y_d's samples are known; refused when z is not sampled like y_d.
    fn output_spectrum(
        &self,
        desired: &DesiredAxis,
        z: Option<&[f64]>,
        band: (f64, f64),
        upper: impl Fn(f64) -> f64 + Sync,
        support: &[(f64, f64)],
    ) -> Result<Option<shareguard::soundness::SignalSpectrum>, StudyError> {
        let (Some(z), Some((samples, dt))) = (z, desired.samples.as_ref()) else {
            return Ok(None);
        };
        if z.len() != samples.len() {
            return Err(StudyError::Usage(format!(
                "{}: axis {}: the source's output has {} samples but y_d {}: log the same trajectory",
                self.file,
                desired.axis,
                z.len(),
                samples.len()
            )));
        }
        soundness::signal_spectrum(&desired.axis, z, *dt, band, upper, Some(support))
            .map(Some)
            .map_err(|refusal| StudyError::Usage(format!("{}: {refusal}", self.file)))
    }

    /// σ̂ of the target's measurement noise per axis of the study (in its order): the largest
    /// residual standard deviation of the target's stored fits on that axis, σ̂ = se·|A|·√N/2
    /// (a fit's standard error over N samples of whole periods, inverted: it also counts any
    /// unmodelled part of the response, so it is an upper value of the noise); `None` for an axis
    /// without a sample. [`baseline_without_noise`] uses it.
    pub fn target_noise_std(&self) -> Result<Vec<Option<f64>>, StudyError> {
        let samples = self.store.samples()?;
        Ok(self
            .config
            .axes
            .iter()
            .map(|axis| {
                samples
                    .iter()
                    .filter(|(plan, _)| &plan.axis == axis && plan.robot == self.config.target)
                    .map(|(plan, sample)| {
                        sample.standard_error
                            * plan.plan.amplitude.abs()
                            * (sample.fitted_samples as f64).sqrt()
                            / 2.0
                    })
                    .filter(|v| v.is_finite())
                    .reduce(f64::max)
            })
            .collect())
    }

    /// [`Study::certify_trajectory`] for a trajectory on the study's axes only: `desired` holds
    /// y_d,axis as flown, sampled every `sample_period_s` from t = 0, one per axis of the study in
    /// its order (an axis of zeros does not move).
    pub fn certify(
        &self,
        desired: &[Vec<f64>],
        sample_period_s: f64,
        baseline_error: Option<f64>,
        source_residuals: &BTreeMap<String, SourceResidual>,
    ) -> Result<Vec<StudyCertificate>, StudyError> {
        if desired.len() != self.config.axes.len() {
            return Err(StudyError::Usage(format!(
                "give y_d for each of the {} axes ({})",
                self.config.axes.len(),
                self.config.axes.join(", ")
            )));
        }
        let desired: Vec<DesiredAxis> = self
            .config
            .axes
            .iter()
            .zip(desired)
            .map(|(axis, samples)| DesiredAxis::sampled(axis, samples, sample_period_s))
            .collect();
        self.certify_trajectory(&desired, baseline_error, source_residuals)
    }

    /// The certificate of every source for a desired trajectory given per axis (every axis it
    /// has, the study's and others), against `baseline_error` = ‖e_{t,b}‖₂ when known.
    /// `source_residuals` maps a source to its module's own error ‖e_s,s‖₂ per axis of the study
    /// on the same y_d; those sources get the bound for a learned module
    /// ([`shareguard::bound::residual_bound`]), the others the paper's. The verdict is
    /// [`shareguard::soundness::certify`]'s: an axis the trajectory moves along without an
    /// estimate in this study is refused ([`StudyError::Usage`] naming it).
    pub fn certify_trajectory(
        &self,
        desired: &[DesiredAxis],
        baseline_error: Option<f64>,
        source_residuals: &BTreeMap<String, SourceResidual>,
    ) -> Result<Vec<StudyCertificate>, StudyError> {
        let axes_wanted = |what: &str| {
            StudyError::Usage(format!(
                "give {what} for each of the {} axes ({})",
                self.config.axes.len(),
                self.config.axes.join(", ")
            ))
        };
        let norms: Vec<f64> = self
            .config
            .axes
            .iter()
            .map(|axis| desired.iter().find(|d| &d.axis == axis).map(|d| d.norm))
            .collect::<Option<_>>()
            .ok_or_else(|| axes_wanted("‖y_d‖₂"))?;
        for (source, residual) in source_residuals {
            if !self.config.sources.contains(source) {
                return Err(StudyError::Usage(format!(
                    "{}: `{}` is not a source of this study (its sources: {})",
                    self.file,
                    quote(source),
                    self.config.sources.join(", ")
                )));
            }
            if residual.norms.len() != self.config.axes.len()
                || residual
                    .outputs
                    .as_ref()
                    .is_some_and(|o| o.len() != self.config.axes.len())
            {
                return Err(axes_wanted(&format!("the residual of `{source}`")));
            }
        }
        let samples = self.stored_samples()?;
        let estimators = self.estimators(&samples)?;
        let status = self.status_of(&estimators, samples.len())?;
        let band = self.config.band;
        // Rule 5's spectrum once per axis; each source's U is applied to it below.
        let spectra: Vec<Option<BandSpectrum>> = desired
            .iter()
            .map(|d| {
                d.samples
                    .as_ref()
                    .map(|(samples, dt)| soundness::band_spectrum(&d.axis, samples, *dt, band))
                    .transpose()
            })
            .collect::<Result<_, Refusal>>()
            .map_err(|refusal| StudyError::Usage(format!("{}: {refusal}", self.file)))?;
        let mut certificates = Vec::with_capacity(self.config.sources.len());
        for (n, source) in self.config.sources.iter().enumerate() {
            let residual = source_residuals.get(source);
            let mut axes = Vec::with_capacity(desired.len());
            for (d, spectrum) in desired.iter().zip(&spectra) {
                let index = self.config.axes.iter().position(|a| a == &d.axis);
                let estimate = index.and_then(|i| estimators[i].axis_estimate(n));
                // An axis outside the study has no U: it is refused when it moves.
                let e_hat = estimate.as_ref().map(|e| e.e_hat);
                let spectrum = match (spectrum, index, e_hat) {
                    (Some(spectrum), Some(i), Some(e_hat)) => Some(
                        soundness::spectrum_against(
                            &d.axis,
                            spectrum,
                            |omega| estimators[i].upper_band(n, omega).unwrap_or(e_hat),
                            Some(&estimators[i].measured_support(n, None)),
                        )
                        .map_err(|refusal| {
                            StudyError::Usage(format!("{}: {refusal}", self.file))
                        })?,
                    ),
                    _ => None,
                };
                let module = match (index, residual) {
                    (Some(i), Some(r)) => Some(ModuleEvidence {
                        origin: ModuleOrigin::Measured,
                        residual: r.norms[i],
                        model_error: 0.0,
                        output: self.output_spectrum(
                            d,
                            r.outputs.as_ref().map(|o| o[i].as_slice()),
                            band,
                            |omega| {
                                estimators[i]
                                    .upper_band(n, omega)
                                    .unwrap_or(e_hat.unwrap_or(f64::INFINITY))
                            },
                            &estimators[i].measured_support(n, None),
                        )?,
                    }),
                    _ => None,
                };
                axes.push(AxisEvidence {
                    axis: d.axis.clone(),
                    desired_norm: d.norm,
                    has_content: d.has_content,
                    estimate,
                    band,
                    module,
                    spectrum,
                });
            }
            let evidence = Evidence {
                axes,
                baseline_error,
            };
            let certified = soundness::certify(&evidence).map_err(|refusal| {
                let hint = match &refusal {
                    Refusal::NoEstimate { axis, .. } if self.config.axes.contains(axis) => {
                        "; fly and ingest what `shareguard study next` plans"
                    }
                    Refusal::NoEstimate { .. } => "; this study measures only its axes",
                    Refusal::NotFinite { .. }
                    | Refusal::Spectrum { .. }
                    | Refusal::PartialModule { .. } => "",
                };
                StudyError::Usage(format!(
                    "{}: source `{source}`: {refusal}{hint} (its axes: {})",
                    self.file,
                    self.config.axes.join(", ")
                ))
            })?;
            let axes: Vec<AxisBound> = status
                .axes
                .iter()
                .zip(&norms)
                .enumerate()
                .filter_map(|(i, (axis, &desired_norm))| {
                    // An axis without an estimate is one the trajectory does not use (checked).
                    let e_hat = axis.estimates[n]?.e_hat;
                    let source_residual = residual.map(|r| r.norms[i]);
                    Some(AxisBound {
                        axis: axis.axis.clone(),
                        e_hat,
                        desired_norm,
                        source_residual,
                        bound: residual_bound(
                            &[e_hat],
                            &[desired_norm],
                            &[source_residual.unwrap_or(0.0)],
                        ),
                        converged: axis.converged,
                        energy_outside_band: certified.energy_outside_band.get(&axis.axis).copied(),
                    })
                })
                .collect();
            let bound = certified.bound;
            certificates.push(StudyCertificate {
                source: source.clone(),
                converged: axes.iter().all(|a| a.converged),
                axes,
                bound,
                certificate: baseline_error.map(|e| {
                    let mut certificate = Certificate::new(bound, e);
                    if certified.verdict == Verdict::NotCertified {
                        certificate.verdict = Verdict::NotCertified;
                    }
                    certificate
                }),
                certified,
            });
        }
        Ok(certificates)
    }
}

/// What `ingest` did with a log: stored or already there, how the log was read, and the fitted
/// samples per axis (the axis' name and its lines).
#[derive(Clone, Debug, PartialEq)]
pub struct IngestOutcome {
    pub ingested: Ingested,
    pub report: LogReport,
    pub axes: Vec<(String, Vec<FrequencyResponseSample>)>,
    /// Per axis of a multi-frequency flight, the intermodulation and cross-axis content its check
    /// accepted (empty for a single sinusoid, whose harmonics are in its sample).
    pub content: Vec<Option<shareguard::joint::AxisContent>>,
}

/// The report as stored beside the samples.
pub(crate) fn report_text(report: &LogReport) -> String {
    serde_json::to_string(report).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "target = \"t\"\nsources = [\"s\"]\naxes = [\"x\"]\nband = [0.3, 3.0]\n\
        amplitude = 0.25\nmin_amplitude = 0.05\n";

    fn text_with(sections: &str) -> String {
        let mut text = format!("{BASE}{sections}\n");
        for robot in ["t", "s"] {
            text.push_str(&format!(
                "[envelope.{robot}.x]\nmax_amplitude = 1.0\nmax_velocity = 2.0\n\
                 max_acceleration = 8.0\nmax_duration_s = 120.0\n"
            ));
        }
        text
    }

    fn with(sections: &str) -> Result<StudyConfig, StudyError> {
        StudyConfig::parse("study.toml", &text_with(sections))
    }

    #[test]
    fn a_study_keeps_the_design_it_was_created_with() {
        assert_eq!(with("").unwrap().design, Design::Multisine);
        assert_eq!(with("design = \"paper\"").unwrap().design, Design::Paper);
        let path = crate::temporary_store::TemporaryStore::new("default-design");
        drop(Study::create(&path, "study.toml", &text_with("")).unwrap());
        let design = || Study::open_read_only(&path).map(|s| s.config.design);
        assert_eq!(design().unwrap(), Design::Multisine);
        let set_default = |value: Option<&str>| {
            let connection = rusqlite::Connection::open(&path).unwrap();
            connection
                .execute("DELETE FROM study WHERE key = 'default_design'", [])
                .unwrap();
            if let Some(value) = value {
                connection
                    .execute(
                        "INSERT INTO study (key, value) VALUES ('default_design', ?1)",
                        [value],
                    )
                    .unwrap();
            }
        };
        // A study created before the default was recorded flew the paper's design, and still does.
        set_default(None);
        assert_eq!(design().unwrap(), Design::Paper);
        set_default(Some("fast"));
        let refused = design().err().unwrap().to_string();
        assert!(
            refused.contains("default_design") && refused.contains("fast"),
            "{refused}"
        );
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn sections_take_defaults_for_missing_keys_and_certify_names() {
        let defaults = EstimatorConfig::default();
        let partial =
            with("[convergence]\nconsecutive = 4\n[duration]\nmin_settle = 2.5\n").unwrap();
        let convergence = partial.convergence.unwrap();
        assert_eq!(convergence.consecutive, 4);
        assert_eq!(
            convergence.relative_tolerance,
            defaults.convergence.relative_tolerance
        );
        let duration = partial.duration.unwrap();
        assert_eq!(duration.min_settle_s, 2.5);
        assert_eq!(duration.periods, defaults.duration.periods);
        let study_names =
            with("[duration]\nmin_settle_s = 2.5\nsample_period_s = 0.005\n").unwrap();
        assert_eq!(study_names.duration.unwrap().sample_period_s, 0.005);
        let unknown = with("[duration]\nsettle = 2.5\n").unwrap_err().to_string();
        assert!(unknown.contains("settle"), "{unknown}");
    }

    #[test]
    fn the_baseline_loses_its_noise_energy_only() {
        // 1² − 0.1²·50 = 0.5 on x; y has no σ̂ and keeps its error; a σ̂ larger than the error
        // leaves 0, never a negative energy.
        let b = baseline_without_noise(&[1.0, 0.3], &[Some(0.1), None], 50.0);
        assert!((b - (0.5f64 + 0.09).sqrt()).abs() < 1e-15);
        assert_eq!(baseline_without_noise(&[0.1], &[Some(1.0)], 10.0), 0.0);
        assert_eq!(baseline_without_noise(&[2.0], &[Some(0.0)], 10.0), 2.0);
    }
}
