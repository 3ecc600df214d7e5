//! The paper's Sec. V in simulation, as a library call: six learned inverse modules, Algorithm 1
//! per axis for the target against the five sources (Table I), the five test trajectories flown with
//! every source's module against the bound and the baseline (Table II), the asymmetry experiment
//! (Fig. 3) and Example 1. [`reproduce`] returns the result (the JSON of `shareguard reproduce
//! --json`), every file of its output folder as bytes (`report.md`, CSV, JSON, SVG) and the text
//! summary; it writes nothing and prints nothing, so every front end shows the same run.

pub mod markdown;
pub mod publish;
pub mod setup;

pub use setup::{
    paper, Options, AMPLITUDE_M, ASYMMETRY_TRAJECTORY, BAND, ONSET, SAMPLE_PERIOD_S, TRAJECTORY_S,
};

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;
use serde_json::{json, Map, Value};
use shareguard::bound::{combined_bound, residual_bound};
use shareguard::certify::run_algorithm1;
use shareguard::estimator::{
    ConvergenceOptions, Design, Estimator, EstimatorConfig, FlightOptions, SourceEstimate,
};
use shareguard::example1::example1;
use shareguard::experiment::DurationPolicy;
use shareguard::identification::IdentificationOptions;
use shareguard::low_frequency::{HoldPlan, LowFrequencyBound};
use shareguard::robot::Robot;
use shareguard::soundness::{self, CertifiedVerdict, Refusal};
use shareguard::trajectory::Onset;
use shareguard::{Certificate, Verdict};
use shareguard_inverse::certificate::{pair_evidence, AxisUpper, DesiredSpectra};
use shareguard_inverse::dataset::{self, Segment};
use shareguard_inverse::prediction::{identify_baseline, BaselineModel};
use shareguard_inverse::transfer::{
    paper_trajectory, relative_change, track, Tracking, PAPER_TRAJECTORIES,
};
use shareguard_inverse::{train_module, InverseError, InverseModule, TrainingPlan};
use shareguard_lti::signal::two_norm;
use shareguard_quadrotor::design::{run_joint_flights, FLIGHT_SETTLE_S};
use shareguard_quadrotor::hold::{fly_hold, low_frequency_bound, HoldFlight};
use shareguard_quadrotor::identification::{
    error_supremum, long_experiment_responses, REPRODUCE_EXPERIMENT,
};
use shareguard_quadrotor::{fleet, Axis, AxisRobot, FlightError, Quadrotor, Reference3, RobotSpec};

use shareguard::text::significant;
use shareguard_plots::{render_svg, Chart, Scale, Series};

/// Why a reproduction stopped: bad input (a configuration the library refuses) or a failure while
/// running (a flight that diverged, a numerical failure).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ReproduceError {
    #[error("{0}")]
    Input(String),
    #[error("{0}")]
    Runtime(String),
}

/// A result of this crate.
pub type Reproduced<T> = std::result::Result<T, ReproduceError>;

/// A finished reproduction: the result (the JSON `reproduce --json` prints), every file of the
/// output folder by relative path, and the text summary `reproduce` prints.
pub struct Reproduction {
    pub result: Value,
    pub files: Vec<(PathBuf, Vec<u8>)>,
    pub summary: String,
}

/// Progress of the long stages, for a front end to show (called from worker threads).
pub trait Progress: Sync {
    /// A stage of `steps` steps named `label` starts.
    fn start(&self, label: &str, steps: u64);
    /// One step of the current stage is done.
    fn advance(&self);
    /// The current stage ended.
    fn finish(&self);
}

/// No progress shown.
pub struct Silent;

impl Progress for Silent {
    fn start(&self, _: &str, _: u64) {}
    fn advance(&self) {}
    fn finish(&self) {}
}

/// Envelope and reference errors are the input's; divergence is a failure while running.
fn flight_error(e: FlightError) -> ReproduceError {
    match e {
        FlightError::Diverged { .. } | FlightError::InvalidSpec { .. } => {
            ReproduceError::Runtime(e.to_string())
        }
        _ => ReproduceError::Input(e.to_string()),
    }
}

fn inverse_error(e: InverseError) -> ReproduceError {
    match e {
        InverseError::Flight(f) => flight_error(f),
        InverseError::Config(m) => ReproduceError::Input(m),
        other => ReproduceError::Runtime(other.to_string()),
    }
}

/// A seed for one job from the run's seed (splitmix64).
fn mix(seed: u64, tag: u64) -> u64 {
    let mut z = seed ^ tag.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Algorithm 1 on one axis.
struct AxisEstimate {
    estimator: Estimator,
    iterations: usize,
    converged: bool,
    target_seconds: f64,
    estimates: Vec<SourceEstimate>,
}

/// A module's flight: its tracking, or why the robot's envelope refused the reference the module
/// asks for (a lab would not fly it either; the run goes on and reports the refusal).
type Flown = Result<Tracking, String>;

/// One flight of Table II.
struct Pair {
    flown: Flown,
    /// The paper's bound Ê*‖y_d‖₂ and Remark 1.
    certificate: Certificate,
    /// The certified bound for the learned module shared, from the source's side only.
    certified: CertifiedVerdict,
}

/// What each robot's own baseline flights give: its module, its hold experiment and the model of
/// its loop identified on all of it.
struct RobotData {
    module: InverseModule,
    hold: HoldFlight,
    model: BaselineModel,
}

/// Seconds the hold experiment holds A after its ramp: 5 s, from which the Crazyflies' differences
/// settle (`cargo run --release -p shareguard-quadrotor --example hold_experiment`: sup U_low of
/// t vs s1 0.0081–0.0090, t vs s2 0.0115–0.0168 per axis at 5 s; the Parrots' pairs need the
/// target's own slow tail settled, which 20 s does not do on z).
const HOLD_SETTLE_S: f64 = 5.0;

/// Flies `spec`'s training data and its hold experiment, trains its module and identifies its loop.
fn robot_data(
    spec: &RobotSpec,
    plan: &TrainingPlan,
    seed: u64,
    on_axis: &(dyn Fn(Axis) + Sync),
) -> Reproduced<RobotData> {
    let runtime = |e: String| ReproduceError::Runtime(format!("{}: {e}", spec.name));
    let mut data = dataset::collect(spec, &plan.excitation, seed).map_err(inverse_error)?;
    let module = train_module(spec, &data, plan, seed, on_axis).map_err(inverse_error)?;
    let hold_plan = HoldPlan::new(AMPLITUDE_M, HOLD_SETTLE_S, BAND.0, SAMPLE_PERIOD_S)
        .map_err(|e| runtime(e.to_string()))?;
    let hold = fly_hold(spec, &hold_plan, mix(seed, 77))
        .map_err(|e| runtime(format!("hold experiment: {e}")))?;
    data.segments.push(Segment {
        reference: hold.flight.reference.clone(),
        output: hold.flight.output.clone(),
    });
    let model =
        identify_baseline(&data, &IdentificationOptions::default()).map_err(inverse_error)?;
    Ok(RobotData {
        module,
        hold,
        model,
    })
}

/// Frequencies of each hold fit on [0, ω_min].
const HOLD_POINTS: usize = 32;

/// The certified bound of `source`'s module on the target for `desired`, its residual predicted.
fn certify_pair(
    spectra: &DesiredSpectra,
    uppers: &[AxisUpper; 3],
    source: &RobotData,
    desired: &Reference3,
    baseline: f64,
) -> Reproduced<CertifiedVerdict> {
    let predicted = source
        .model
        .predict(&source.module, desired)
        .map_err(inverse_error)?;
    let evidence = pair_evidence(spectra, uppers, Some(&predicted), Some(baseline))
        .map_err(soundness_error)?;
    soundness::certify(&evidence).map_err(soundness_error)
}

fn soundness_error(refusal: Refusal) -> ReproduceError {
    ReproduceError::Runtime(format!("certificate: {refusal}"))
}

struct TrajectoryRow {
    desired_norms: [f64; 3],
    baseline: Tracking,
    /// s1 … s5 on t.
    sources: Vec<Pair>,
}

fn estimator_config(quick: bool, seed: u64) -> EstimatorConfig {
    let mut convergence = ConvergenceOptions::default();
    if quick {
        convergence.min_iterations = 3;
        convergence.max_iterations = 6;
        convergence.consecutive = 2;
    }
    EstimatorConfig {
        band: BAND,
        amplitude: AMPLITUDE_M,
        convergence,
        // Half a period (at least 2 s) to settle, one period fitted (at least 4 s): the fleet's
        // measurement noise is 0.5 mm on a 0.25 m response.
        duration: DurationPolicy {
            sample_period_s: SAMPLE_PERIOD_S,
            ..REPRODUCE_EXPERIMENT
        },
        seed,
        ..EstimatorConfig::default()
    }
}

fn algorithm1(
    specs: &[RobotSpec],
    axis: Axis,
    quick: bool,
    seed: u64,
    progress: &dyn Progress,
) -> Reproduced<AxisEstimate> {
    let a = axis.index() as u64;
    let robot = |i: usize| {
        AxisRobot::new(specs[i].clone(), axis, mix(seed, 100 + 10 * a + i as u64))
            .map_err(|e| ReproduceError::Runtime(e.to_string()))
    };
    let mut target = robot(0)?;
    let mut sources: Vec<AxisRobot> = (1..specs.len()).map(robot).collect::<Reproduced<_>>()?;
    let mut refs: Vec<&mut dyn Robot> = sources.iter_mut().map(|s| s as &mut dyn Robot).collect();
    let mut estimator = Estimator::new(estimator_config(quick, mix(seed, 200 + a)), refs.len())
        .map_err(|e| ReproduceError::Runtime(e.to_string()))?;
    run_algorithm1(&mut estimator, &mut target, &mut refs, &mut |_| {
        progress.advance()
    })
    .map_err(|e| ReproduceError::Runtime(format!("Algorithm 1 on {}: {e}", axis.name())))?;
    let estimates = estimator
        .estimates()
        .into_iter()
        .map(|e| {
            e.ok_or_else(|| ReproduceError::Runtime(format!("no estimate on {}", axis.name())))
        })
        .collect::<Reproduced<_>>()?;
    Ok(AxisEstimate {
        iterations: estimator.iterations(),
        converged: estimator.converged(),
        target_seconds: target.seconds_flown(),
        estimates,
        estimator,
    })
}

/// The multi-frequency design with the three axes in one flight on the target and every source:
/// the three axes' estimates, the target's seconds of flight and the flights flown.
fn algorithm1_flights(
    specs: &[RobotSpec],
    quick: bool,
    seed: u64,
) -> Reproduced<(Vec<AxisEstimate>, f64, usize)> {
    let runtime = |e: String| ReproduceError::Runtime(e);
    let mut estimators = [0u64, 1, 2]
        .map(|a| {
            Estimator::new(
                EstimatorConfig {
                    design: Design::Multisine,
                    flight: FlightOptions {
                        settle_s: FLIGHT_SETTLE_S,
                        ..FlightOptions::default()
                    },
                    ..estimator_config(quick, mix(seed, 200 + a))
                },
                specs.len() - 1,
            )
        })
        .into_iter()
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| runtime(e.to_string()))?
        .try_into()
        .map_err(|_| runtime("three axes".into()))?;
    let quadrotor = |i: usize| {
        Quadrotor::new(specs[i].clone(), mix(seed, 600 + i as u64))
            .map_err(|e| runtime(e.to_string()))
    };
    let mut target = quadrotor(0)?;
    let mut sources: Vec<Quadrotor> = (1..specs.len()).map(quadrotor).collect::<Reproduced<_>>()?;
    let flights = run_joint_flights(&mut estimators, &mut target, &mut sources, &mut |_| {})
        .map_err(|e| runtime(format!("the multi-frequency design: {e}")))?;
    let axes = estimators
        .into_iter()
        .map(|estimator| {
            let estimates = estimator
                .estimates()
                .into_iter()
                .map(|e| e.ok_or_else(|| runtime("an axis has no estimate".into())))
                .collect::<Reproduced<_>>()?;
            Ok(AxisEstimate {
                iterations: estimator.iterations(),
                converged: estimator.converged(),
                target_seconds: f64::NAN,
                estimates,
                estimator,
            })
        })
        .collect::<Reproduced<_>>()?;
    Ok((axes, target.seconds_flown(), flights))
}

/// Frequencies of the long experiments that stand for the truth of Table I: W about every
/// 0.2 rad/s, both ends included (|E| is smooth on W here: on every 0.1 rad/s the suprema were
/// within 0.14 % of these, seed 0).
fn long_experiment_grid() -> Vec<f64> {
    let steps = ((BAND.1 - BAND.0) / 0.2).round() as usize;
    (0..=steps)
        .map(|k| BAND.0 + (BAND.1 - BAND.0) * k as f64 / steps as f64)
        .collect()
}

/// `<source>.<axis>` = sup over [`long_experiment_grid`] of |E_t,s| from long experiments
/// (`identification::LONG_EXPERIMENT`, 40 s settle and 40 s fitted) on the target and each source.
fn long_experiment_table(specs: &[RobotSpec], names: &[&str], seed: u64) -> Reproduced<Value> {
    let grid = long_experiment_grid();
    let responses = specs
        .par_iter()
        .enumerate()
        .map(|(r, spec)| {
            Axis::ALL
                .iter()
                .map(|&axis| {
                    let tag = mix(seed, 9000 + 10 * r as u64 + axis.index() as u64);
                    long_experiment_responses(spec, axis, &grid, AMPLITUDE_M, tag)
                        .map_err(|e| ReproduceError::Runtime(format!("long experiments: {e}")))
                })
                .collect::<Reproduced<Vec<_>>>()
        })
        .collect::<Reproduced<Vec<_>>>()?;
    let table: Map<String, Value> = names
        .iter()
        .enumerate()
        .skip(1)
        .map(|(s, name)| {
            let per_axis: Map<String, Value> = Axis::ALL
                .iter()
                .map(|&axis| {
                    let a = axis.index();
                    let sup = error_supremum(&responses[0][a], &responses[s][a]);
                    (axis.name().to_string(), json!(sup))
                })
                .collect();
            (name.to_string(), Value::Object(per_axis))
        })
        .collect();
    Ok(Value::Object(table))
}

fn flight_context(spec: &RobotSpec, module: Option<&InverseModule>) -> String {
    format!(
        "{} flying {}",
        spec.name,
        module.map_or("its baseline".to_string(), |m| format!(
            "the module of {}",
            m.header.robot
        ))
    )
}

fn flight(
    spec: &RobotSpec,
    module: Option<&InverseModule>,
    desired: &Reference3,
    seed: u64,
) -> Result<Tracking, InverseError> {
    let mut q = Quadrotor::new(spec.clone(), seed)?;
    track(&mut q, module, desired)
}

/// A baseline flight: y_d is inside every envelope, so any failure ends the run.
fn fly(spec: &RobotSpec, desired: &Reference3, seed: u64) -> Reproduced<Tracking> {
    flight(spec, None, desired, seed)
        .map_err(|e| ReproduceError::Runtime(format!("{}: {e}", flight_context(spec, None))))
}

/// Whether a module's flight failed because the robot's envelope refused its reference (rather
/// than diverging or failing otherwise).
fn is_refusal(e: &InverseError) -> bool {
    matches!(e, InverseError::Flight(FlightError::Envelope { .. }))
}

/// A module's flight; a reference beyond the robot's envelope is a refusal, not an error.
fn fly_module(
    spec: &RobotSpec,
    module: &InverseModule,
    desired: &Reference3,
    seed: u64,
) -> Reproduced<Flown> {
    let context = || flight_context(spec, Some(module));
    match flight(spec, Some(module), desired, seed) {
        Ok(tracking) => Ok(Ok(tracking)),
        Err(e) if is_refusal(&e) => Ok(Err(format!("{}: refused: {e}", context()))),
        Err(e) => Err(ReproduceError::Runtime(format!("{}: {e}", context()))),
    }
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    s / n.max(1) as f64
}

/// The files of one run, by path relative to DIR, gathered before any is written.
#[derive(Default)]
struct Outputs {
    files: Vec<(PathBuf, Vec<u8>)>,
}

impl Outputs {
    fn add(&mut self, name: impl Into<PathBuf>, bytes: impl Into<Vec<u8>>) {
        self.files.push((name.into(), bytes.into()));
    }
}

fn pretty(v: &Value) -> String {
    serde_json::to_string_pretty(v).expect("JSON") + "\n"
}

/// Runs the whole reproduction (see the module doc).
pub fn reproduce(args: &Options, progress: &dyn Progress) -> Reproduced<Reproduction> {
    let mut outputs = Outputs::default();
    let wall = Instant::now();
    let mut stages: Vec<(&str, f64)> = Vec::new();
    let specs = fleet::fleet();
    let names: Vec<&str> = specs.iter().map(|s| s.name.as_str()).collect();
    let plan = if args.quick {
        TrainingPlan::quick()
    } else {
        TrainingPlan::default()
    };

    // 1. Six modules, each robot's hold experiment (the low end of W) and its baseline model
    // (for the module's predicted residual), all from the robot's own baseline flights.
    let t0 = Instant::now();
    progress.start("train 6 modules", 3 * specs.len() as u64);
    let robots: Vec<RobotData> = specs
        .par_iter()
        .enumerate()
        .map(|(i, spec)| {
            robot_data(spec, &plan, mix(args.seed, i as u64), &|_| {
                progress.advance()
            })
        })
        .collect::<Reproduced<_>>()?;
    progress.finish();
    let modules: Vec<&InverseModule> = robots.iter().map(|r| &r.module).collect();
    for m in &modules {
        outputs.add(
            Path::new("modules").join(format!("{}.safetensors", m.header.robot)),
            shareguard_inverse::module_file::to_bytes(m),
        );
    }
    stages.push(("train six modules", t0.elapsed().as_secs_f64()));

    // 2. Algorithm 1 in both designs: the paper's, per axis (Table I, the certificates), and the
    // multi-frequency one with the three axes in one flight (beside it, `designs.multisine`).
    let t0 = Instant::now();
    let max_iter = estimator_config(args.quick, 0).convergence.max_iterations;
    progress.start("Algorithm 1 (x, y, z)", 3 * max_iter as u64);
    let axes: Vec<AxisEstimate> = Axis::ALL
        .par_iter()
        .map(|&axis| algorithm1(&specs, axis, args.quick, args.seed, progress))
        .collect::<Reproduced<_>>()?;
    progress.finish();
    let paper_seconds: f64 = axes.iter().map(|a| a.target_seconds).sum();
    let (flight_axes, flight_seconds, flights) = algorithm1_flights(&specs, args.quick, args.seed)?;
    let hold_seconds = robots[0].hold.seconds;
    let target_seconds = paper_seconds + hold_seconds;
    stages.push(("Algorithm 1", t0.elapsed().as_secs_f64()));
    // U_low per axis and source from the hold experiments of the target and the source.
    let low: Vec<Vec<Option<LowFrequencyBound>>> = (0..3)
        .map(|i| {
            (1..specs.len())
                .map(|s| {
                    low_frequency_bound(
                        &robots[0].hold,
                        &robots[s].hold,
                        Axis::ALL[i],
                        BAND.0,
                        HOLD_POINTS,
                    )
                    .ok()
                })
                .collect()
        })
        .collect();

    // 3. Table II: the five test trajectories with every source's module on the target, started
    // from hover (the theorem's setting) and, for comparison, as written from t = 0.
    let t0 = Instant::now();
    progress.start("Table II flights", 10);
    let table2_rows = |onset: Onset| -> Reproduced<Vec<TrajectoryRow>> {
        (0..5)
            .into_par_iter()
            .map(|k| -> Reproduced<TrajectoryRow> {
                let desired = paper_trajectory(k, TRAJECTORY_S, SAMPLE_PERIOD_S, onset);
                let desired_norms = [0, 1, 2].map(|i| two_norm(&desired.axes[i], SAMPLE_PERIOD_S));
                let tag = |j: u64| mix(args.seed, 1000 + 10 * k as u64 + j);
                let baseline = fly(&specs[0], &desired, tag(0))?;
                // Remark 1 of the certified verdict with noise on neither side: Ê* and U
                // estimate |E| of the robots, not of their noisy measurements.
                let noiseless = RobotSpec {
                    position_noise_std_m: 0.0,
                    ..specs[0].clone()
                };
                let remark_baseline = fly(&noiseless, &desired, tag(0))?.error;
                let bands: Vec<(f64, f64)> = (0..3)
                    .flat_map(|i| {
                        low[i]
                            .iter()
                            .map(|l| if l.is_some() { (0.0, BAND.1) } else { BAND })
                    })
                    .collect();
                let spectra = DesiredSpectra::new(&desired, &bands).map_err(soundness_error)?;
                let sources = (1..specs.len())
                    .map(|s| -> Reproduced<Pair> {
                        let flown = fly_module(&specs[0], modules[s], &desired, tag(s as u64))?;
                        let per_axis: Vec<(f64, f64)> = (0..3)
                            .map(|i| (axes[i].estimates[s - 1].e_hat, desired_norms[i]))
                            .collect();
                        // The certificates rest on the multi-frequency design's estimate: its
                        // samples spread over W, where the paper's crowd ω* (BENCHMARKS.md).
                        let uppers = [0, 1, 2].map(|i| AxisUpper {
                            estimator: &flight_axes[i].estimator,
                            source: s - 1,
                            low: low[i][s - 1].as_ref(),
                        });
                        let certified =
                            certify_pair(&spectra, &uppers, &robots[s], &desired, remark_baseline)?;
                        Ok(Pair {
                            flown,
                            certificate: Certificate::new(
                                combined_bound(&per_axis),
                                baseline.error,
                            ),
                            certified,
                        })
                    })
                    .collect::<Reproduced<Vec<_>>>()?;
                progress.advance();
                Ok(TrajectoryRow {
                    desired_norms,
                    baseline,
                    sources,
                })
            })
            .collect()
    };
    let rows = table2_rows(ONSET)?;
    let rows_as_written = table2_rows(Onset::NONE)?;
    progress.finish();
    stages.push(("Table II flights", t0.elapsed().as_secs_f64()));

    // 4. Each module on its own robot, and the asymmetry: t's module on s5 (y axis).
    let t0 = Instant::now();
    progress.start("own robot + asymmetry", 5 * specs.len() as u64);
    let own: Vec<Vec<(Tracking, Flown)>> = (0..specs.len())
        .into_par_iter()
        .map(|r| -> Reproduced<Vec<(Tracking, Flown)>> {
            (0..5)
                .map(|k| -> Reproduced<(Tracking, Flown)> {
                    let desired = paper_trajectory(k, TRAJECTORY_S, SAMPLE_PERIOD_S, ONSET);
                    let tag = |j: u64| mix(args.seed, 5000 + 100 * r as u64 + 10 * k as u64 + j);
                    let base = fly(&specs[r], &desired, tag(0))?;
                    let with = fly_module(&specs[r], modules[r], &desired, tag(1))?;
                    progress.advance();
                    Ok((base, with))
                })
                .collect::<Reproduced<Vec<_>>>()
        })
        .collect::<Reproduced<_>>()?;
    let t_on_s5: Vec<(Tracking, Flown)> = (0..5)
        .into_par_iter()
        .map(|k| -> Reproduced<(Tracking, Flown)> {
            let desired = paper_trajectory(k, TRAJECTORY_S, SAMPLE_PERIOD_S, ONSET);
            let tag = |j: u64| mix(args.seed, 9000 + 10 * k as u64 + j);
            Ok((
                fly(&specs[5], &desired, tag(0))?,
                fly_module(&specs[5], modules[0], &desired, tag(1))?,
            ))
        })
        .collect::<Reproduced<_>>()?;
    progress.finish();
    stages.push((
        "own-robot and asymmetry flights",
        t0.elapsed().as_secs_f64(),
    ));

    // 5. Example 1.
    let t0 = Instant::now();
    let yd: Vec<f64> = (0..10_000)
        .map(|k| {
            let t = k as f64 * 0.001;
            0.25 * (4.0 * t).sin() + 0.1 * (7.0 * t).sin()
        })
        .collect();
    let ex_forward =
        example1(0.5, 0.2, &yd, 0.001).map_err(|e| ReproduceError::Runtime(e.to_string()))?;
    let ex_reverse =
        example1(0.2, 0.5, &yd, 0.001).map_err(|e| ReproduceError::Runtime(e.to_string()))?;
    stages.push(("Example 1", t0.elapsed().as_secs_f64()));

    // Assemble.
    let y = Axis::Y.index();
    let asym: Vec<(Option<f64>, Option<f64>)> = (0..5)
        .map(|k| {
            let s5_on_t = rows[k].sources[4].flown.as_ref().ok();
            let (s5_base, t_on) = &t_on_s5[k];
            (
                s5_on_t.map(|f| relative_change(f.axis_errors[y], rows[k].baseline.axis_errors[y])),
                t_on.as_ref()
                    .ok()
                    .map(|f| relative_change(f.axis_errors[y], s5_base.axis_errors[y])),
            )
        })
        .collect();

    let axis_names = ["x", "y", "z"];
    // `<source>.<axis>` = each design's estimate; the paper's Table I beside the paper design's.
    let table1_of = |axes: &[AxisEstimate], with_paper: bool| -> Map<String, Value> {
        names
            .iter()
            .enumerate()
            .skip(1)
            .map(|(s, name)| {
                let per_axis: Map<String, Value> = axes
                    .iter()
                    .enumerate()
                    .map(|(i, a)| {
                        let e = &a.estimates[s - 1];
                        let mut entry = json!({"e_hat": e.e_hat, "omega_star_rad_s": e.omega_star_rad_s, "mean": e.mean, "sigma": e.sigma});
                        if with_paper {
                            entry["paper"] = json!(paper::TABLE1[i][s - 1]);
                        }
                        (axis_names[i].to_string(), entry)
                    })
                    .collect();
                (name.to_string(), Value::Object(per_axis))
            })
            .collect()
    };
    let table1 = table1_of(&axes, true);
    let table1_multisine = table1_of(&flight_axes, false);
    let t0 = Instant::now();
    let table1_long_experiment = if args.quick {
        Value::Null
    } else {
        long_experiment_table(&specs, &names, args.seed)?
    };
    stages.push(("long experiments", t0.elapsed().as_secs_f64()));
    // The bound with the module's own residual (see `residual_bound`).
    let residual: Vec<Vec<Option<Certificate>>> = rows
        .iter()
        .enumerate()
        .map(|(k, row)| {
            (1..specs.len())
                .map(|s| {
                    let e_hat = [0, 1, 2].map(|i| axes[i].estimates[s - 1].e_hat);
                    own[s][k].1.as_ref().ok().map(|with| {
                        let bound = residual_bound(&e_hat, &row.desired_norms, &with.axis_errors);
                        Certificate::new(bound, row.baseline.error)
                    })
                })
                .collect()
        })
        .collect();
    let table2: Vec<Value> = rows
        .iter()
        .enumerate()
        .map(|(k, row)| {
            let mut sources = Map::new();
            for (j, p) in row.sources.iter().enumerate() {
                let c = p.certificate;
                let cr = residual[k][j];
                let actual = p.flown.as_ref().ok().map(|f| f.error);
                let mut entry = flown_json(&p.flown, &c, row.baseline.error);
                let mut certified = json!(p.certified);
                certified["holds"] = json!(actual.map(|a| a <= p.certified.bound));
                let extra = json!({
                    "certified": certified,
                    "source_residual": own[j + 1][k].1.as_ref().ok().map(|f| f.error),
                    "bound_with_residual": cr.map(|c| c.bound),
                    "bound_with_residual_holds": actual.zip(cr).map(|(a, c)| a <= c.bound),
                    "guaranteed_with_residual": cr.map(|c| c.verdict == Verdict::GuaranteedPositive),
                    "axes": p.flown.as_ref().ok().map(|f| json!({"x": f.axis_errors[0], "y": f.axis_errors[1], "z": f.axis_errors[2]})),
                    "paper": {"actual": paper::TABLE2[k].0[j].0, "bound": paper::TABLE2[k].0[j].1},
                });
                if let (Some(e), Some(x)) = (entry.as_object_mut(), extra.as_object()) {
                    e.extend(x.clone());
                }
                sources.insert(names[j + 1].into(), entry);
            }
            json!({
                "trajectory": format!("paper-{}", k + 1),
                "omega_rad_s": PAPER_TRAJECTORIES[k],
                "desired_norm": {"x": row.desired_norms[0], "y": row.desired_norms[1], "z": row.desired_norms[2]},
                "baseline": row.baseline.error,
                "baseline_axes": {"x": row.baseline.axis_errors[0], "y": row.baseline.axis_errors[1], "z": row.baseline.axis_errors[2]},
                "paper_baseline": paper::TABLE2[k].1,
                "sources": sources,
            })
        })
        .collect();
    let table2_as_written: Vec<Value> = rows_as_written
        .iter()
        .enumerate()
        .map(|(k, row)| {
            let sources: Map<String, Value> = row
                .sources
                .iter()
                .enumerate()
                .map(|(j, p)| {
                    (
                        names[j + 1].to_string(),
                        flown_json(&p.flown, &p.certificate, row.baseline.error),
                    )
                })
                .collect();
            json!({
                "trajectory": format!("paper-{}", k + 1),
                "baseline": row.baseline.error,
                "sources": sources,
            })
        })
        .collect();
    let own_json: Map<String, Value> = own
        .iter()
        .enumerate()
        .map(|(r, flights)| {
            let changes: Vec<Option<f64>> = flights
                .iter()
                .map(|(b, w)| w.as_ref().ok().map(|w| relative_change(w.error, b.error)))
                .collect();
            let refused: Vec<&String> = flights.iter().filter_map(|(_, w)| w.as_ref().err()).collect();
            (
                names[r].to_string(),
                json!({
                    "baseline": flights.iter().map(|(b, _)| b.error).collect::<Vec<_>>(),
                    "with_module": flights.iter().map(|(_, w)| w.as_ref().ok().map(|w| w.error)).collect::<Vec<_>>(),
                    "change": changes,
                    "mean_change": (refused.len() < flights.len()).then(|| mean(changes.iter().flatten().copied())),
                    "refused": refused,
                }),
            )
        })
        .collect();
    let (asym_st, asym_ts) = asym[ASYMMETRY_TRAJECTORY];
    let asymmetry = json!({
        "trajectory": format!("paper-{}", ASYMMETRY_TRAJECTORY + 1),
        "axis": "y",
        "source_on_target_change": asym_st,
        "target_on_source_change": asym_ts,
        "all_trajectories": asym.iter().enumerate().map(|(k, (a, b))| json!({"trajectory": format!("paper-{}", k + 1), "source_on_target_change": a, "target_on_source_change": b})).collect::<Vec<_>>(),
        "paper": {"source_on_target_change": paper::ASYMMETRY.0, "target_on_source_change": paper::ASYMMETRY.1},
    });
    let iterations: Map<String, Value> = axes
        .iter()
        .enumerate()
        .map(|(i, a)| (axis_names[i].to_string(), json!(a.iterations)))
        .collect();
    let checks = markdown::Checks::new(
        &rows_summary(&rows),
        &residual,
        &own_json,
        asym_st,
        asym_ts,
        target_seconds,
    );
    let mut checks = checks;
    checks
        .items
        .extend(markdown::certified_checks(&Value::Array(table2.clone())));
    let module_seconds = modules[0].header.training_seconds;
    let result = json!({
        "seed": args.seed,
        "quick": args.quick,
        "band_rad_s": [BAND.0, BAND.1],
        "amplitude_m": AMPLITUDE_M,
        "trajectory_duration_s": TRAJECTORY_S,
        "onset": {"hold_s": ONSET.hold_s, "ramp_s": ONSET.ramp_s},
        "training_seconds_per_module": module_seconds,
        "target_seconds": target_seconds,
        "iterations": iterations,
        "converged": {"x": axes[0].converged, "y": axes[1].converged, "z": axes[2].converged},
        "target_seconds_per_axis": {"x": axes[0].target_seconds, "y": axes[1].target_seconds, "z": axes[2].target_seconds},
        "design": "paper",
        "certificates": {"design": "multisine", "target_seconds": flight_seconds + hold_seconds},
        "designs": {
            "paper": {"target_seconds": target_seconds, "flight_seconds": paper_seconds, "hold_seconds": hold_seconds, "iterations": iterations},
            "multisine": {
                "target_seconds": flight_seconds + hold_seconds,
                "flight_seconds": flight_seconds,
                "hold_seconds": hold_seconds,
                "flights": flights,
                "iterations": {"x": flight_axes[0].iterations, "y": flight_axes[1].iterations, "z": flight_axes[2].iterations},
                "converged": {"x": flight_axes[0].converged, "y": flight_axes[1].converged, "z": flight_axes[2].converged},
            },
        },
        "table1_multisine": table1_multisine,
        "table1_long_experiment": table1_long_experiment,
        "modules": modules.iter().map(|m| module_json(m)).collect::<Vec<_>>(),
        "table1": table1,
        "table2": table2,
        "table2_as_written": table2_as_written,
        "own_robot": own_json,
        "asymmetry": asymmetry,
        "example1": {"t_0.5_s_0.2": ex_forward, "t_0.2_s_0.5": ex_reverse},
        "checks": checks.to_json(),
    });

    // Files.
    let t0 = Instant::now();
    outputs.add("reproduce.json", pretty(&result));
    outputs.add("table1.json", pretty(&result["table1"]));
    outputs.add("table2.json", pretty(&result["table2"]));
    outputs.add("asymmetry.json", pretty(&result["asymmetry"]));
    outputs.add("own_robot.json", pretty(&result["own_robot"]));
    outputs.add("table1.csv", markdown::table1_csv(&result));
    outputs.add("table2.csv", markdown::table2_csv(&result));
    outputs.add("asymmetry.csv", markdown::asymmetry_csv(&result));
    outputs.add("own_robot.csv", markdown::own_csv(&result));
    // Fig. 3: y axis of the asymmetry trajectory on R_t, with and without R_s5's module.
    let k = ASYMMETRY_TRAJECTORY;
    let series = |v: &[f64]| {
        v.iter()
            .enumerate()
            .map(|(i, y)| (i as f64 * SAMPLE_PERIOD_S, *y))
            .collect()
    };
    let desired = paper_trajectory(k, TRAJECTORY_S, SAMPLE_PERIOD_S, ONSET);
    let with = rows[k].sources[4].flown.as_ref().ok().map(|f| &f.flight);
    let title = match asym_st {
        Some(change) => format!(
            "Fig. 3: R_s5's module on R_t, y axis, paper-{} (‖e‖₂ {:+.0} %)",
            k + 1,
            100.0 * change
        ),
        None => format!(
            "Fig. 3: R_s5's module on R_t, y axis, paper-{}: refused by R_t's envelope",
            k + 1
        ),
    };
    let mut fig3 = vec![
        Series::line("y_d", series(&desired.axes[y])),
        Series::line(
            "y_a without module",
            series(&rows[k].baseline.flight.output[y]),
        ),
    ];
    if let Some(with) = with {
        fig3.insert(
            1,
            Series::line("y_r from R_s5's module", series(&with.reference[y])),
        );
        fig3.push(Series::line(
            "y_a with R_s5's module",
            series(&with.output[y]),
        ));
    }
    let fig3 = render_svg(&Chart {
        title: &title,
        x_label: "t (s)",
        y_label: "y (m)",
        x_scale: Scale::Linear,
        y_scale: Scale::Linear,
        series: fig3,
    })
    .map_err(|e| ReproduceError::Runtime(format!("cannot draw fig3_asymmetry.svg: {e}")))?;
    outputs.add("fig3_asymmetry.svg", fig3);
    stages.push(("report files", t0.elapsed().as_secs_f64()));
    let total = wall.elapsed().as_secs_f64();
    let timings: Vec<(String, f64)> = stages
        .iter()
        .map(|(n, s)| (n.to_string(), *s))
        .chain([("total".to_string(), total)])
        .collect();
    outputs.add(
        "timings.json",
        pretty(&Value::Object(
            timings.iter().map(|(n, s)| (n.clone(), json!(s))).collect(),
        )),
    );
    outputs.add(
        "report.md",
        markdown::report(&result, &checks, &timings, args),
    );
    let summary = summary(&result, &checks, &timings, &args.out);
    Ok(Reproduction {
        result,
        files: outputs.files,
        summary,
    })
}

/// `actual`, `bound`, `baseline`, `guaranteed`, `bound_holds`, `change` and `refused` of one
/// module flight (`actual`, `bound_holds` and `change` null, and `refused` the reason, when the
/// envelope refused it).
fn flown_json(flown: &Flown, certificate: &Certificate, baseline: f64) -> Value {
    let actual = flown.as_ref().ok().map(|f| f.error);
    json!({
        "actual": actual,
        "bound": certificate.bound,
        "baseline": baseline,
        "guaranteed": certificate.verdict == Verdict::GuaranteedPositive,
        "bound_holds": actual.map(|a| a <= certificate.bound),
        "change": actual.map(|a| relative_change(a, baseline)),
        "refused": flown.as_ref().err(),
    })
}

/// Per trajectory, per source: (actual, none if refused; bound; baseline).
fn rows_summary(rows: &[TrajectoryRow]) -> Vec<Vec<(Option<f64>, f64, f64)>> {
    rows.iter()
        .map(|r| {
            r.sources
                .iter()
                .map(|p| {
                    (
                        p.flown.as_ref().ok().map(|f| f.error),
                        p.certificate.bound,
                        r.baseline.error,
                    )
                })
                .collect()
        })
        .collect()
}

fn summary(
    result: &Value,
    checks: &markdown::Checks,
    timings: &[(String, f64)],
    out: &Path,
) -> String {
    let mut text = String::new();
    let f = markdown::s3;
    let _ = writeln!(
        text,
        "shareguard reproduce (seed {}{}): the paper's Sec. V on the simulated fleet",
        result["seed"],
        if result["quick"].as_bool() == Some(true) {
            ", quick"
        } else {
            ""
        }
    );
    let _ = writeln!(
        text,
        "Algorithm 1: {} / {} / {} iterations (x / y / z), {} s of target data (a module of its own: {} s)",
        result["iterations"]["x"],
        result["iterations"]["y"],
        result["iterations"]["z"],
        significant(result["target_seconds"].as_f64().unwrap_or(0.0), 4),
        result["training_seconds_per_module"]
    );
    let _ = writeln!(text, "Table I, Ê* (x / y / z):");
    for s in ["s1", "s2", "s3", "s4", "s5"] {
        let t = &result["table1"][s];
        let _ = writeln!(
            text,
            "  {s}: {} / {} / {}",
            f(&t["x"]["e_hat"]),
            f(&t["y"]["e_hat"]),
            f(&t["z"]["e_hat"])
        );
    }
    let _ = writeln!(
        text,
        "Table II, actual e_t,s / bound e*_t,s per source, baseline e_t,b (m·s^½; * = positive transfer guaranteed):"
    );
    let table = |text: &mut String, bound: &str, mark: &dyn Fn(&Value) -> &'static str| {
        for row in result["table2"].as_array().into_iter().flatten() {
            let mut line = format!("  {}:", row["trajectory"].as_str().unwrap_or(""));
            for s in ["s1", "s2", "s3", "s4", "s5"] {
                let c = &row["sources"][s];
                let bound = c.pointer(bound).unwrap_or(&Value::Null);
                let _ = write!(line, " {}/{}{}", f(&c["actual"]), f(bound), mark(c));
            }
            let _ = writeln!(text, "{line}  | {}", f(&row["baseline"]));
        }
    };
    table(&mut text, "/bound", &|c| {
        if c["guaranteed"].as_bool() == Some(true) {
            "*"
        } else {
            ""
        }
    });
    let _ = writeln!(
        text,
        "certified bound of the learned module, from the source's side, on the multi-frequency design's estimate ({} s of target flight, hold included; * = guaranteed, ? = not certified):",
        significant(result["certificates"]["target_seconds"].as_f64().unwrap_or(0.0), 4)
    );
    table(
        &mut text,
        "/certified/bound",
        &|c| match c["certified"]["verdict"].as_str() {
            Some("guaranteed_positive") => "*",
            Some("not_certified") => "?",
            _ => "",
        },
    );
    let _ = writeln!(
        text,
        "asymmetry (y, {}): R_s5's module on R_t {}, R_t's module on R_s5 {}",
        result["asymmetry"]["trajectory"].as_str().unwrap_or(""),
        markdown::percent(result["asymmetry"]["source_on_target_change"].as_f64(), 1),
        markdown::percent(result["asymmetry"]["target_on_source_change"].as_f64(), 1)
    );
    let own: Vec<String> = ["t", "s1", "s2", "s3", "s4", "s5"]
        .iter()
        .map(|r| {
            format!(
                "{r} {}",
                markdown::percent(result["own_robot"][*r]["mean_change"].as_f64(), 0)
            )
        })
        .collect();
    let _ = writeln!(
        text,
        "each module on its own robot (mean change): {}",
        own.join(", ")
    );
    let written: Vec<bool> = result["table2_as_written"]
        .as_array()
        .into_iter()
        .flatten()
        .flat_map(|row| {
            ["s1", "s2", "s3", "s4", "s5"].map(|s| row["sources"][s]["bound_holds"] == true)
        })
        .collect();
    let _ = writeln!(
        text,
        "flown as written from t = 0 (no start from hover): the bound holds on {} of {} pairs",
        written.iter().filter(|h| **h).count(),
        written.len()
    );
    let _ = writeln!(text, "checks:");
    for c in &checks.items {
        let _ = writeln!(text, "  [{}] {}", if c.pass { "ok" } else { "NO" }, c.text);
    }
    let times: Vec<String> = timings
        .iter()
        .map(|(n, s)| format!("{n} {} s", significant(*s, 3)))
        .collect();
    let _ = writeln!(text, "wall time: {}", times.join(", "));
    let _ = writeln!(
        text,
        "wrote {}/report.md (tables as CSV and JSON, fig3_asymmetry.svg, modules/)",
        out.display()
    );
    text
}

/// The per-axis summary of a module as JSON.
pub fn module_json(module: &InverseModule) -> Value {
    let axes: serde_json::Map<String, serde_json::Value> = module
        .axes
        .iter()
        .map(|a| {
            (
                a.axis.name().to_string(),
                json!({
                    "validation_rmse_m": a.validation_rmse_m,
                    "train_rmse_m": a.train_rmse_m,
                    "epochs": a.epochs,
                    "best_epoch": a.best_epoch,
                }),
            )
        })
        .collect();
    json!({
        "robot": module.header.robot,
        "description": module.header.description,
        "training_seconds": module.header.training_seconds,
        "seed": module.header.seed,
        "hidden": module.header.hidden,
        "window": {
            "past": module.header.window.past,
            "future": module.header.window.future,
            "sample_period_s": module.header.sample_period_s(),
        },
        "axes": axes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_an_envelope_refusal_is_a_refusal() {
        let envelope = FlightError::Envelope {
            robot: "t".into(),
            axis: "x",
            quantity: "acceleration",
            unit: "m/s²",
            value: 13.9,
            limit: 12.6,
        };
        assert!(is_refusal(&InverseError::Flight(envelope)));
        let diverged = FlightError::Diverged {
            robot: "t".into(),
            time_s: 1.0,
            reason: "tilt".into(),
        };
        assert!(!is_refusal(&InverseError::Flight(diverged)));
        assert!(!is_refusal(&InverseError::Transfer("rate".into())));
    }
}
