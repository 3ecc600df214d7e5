//! What a study reports, as JSON: the objects of `shareguard study new|next|ingest|status|certify
//! --json`, built here so that every front end (the CLI, Python) gives the same keys and values.

use serde::Serialize;
use serde_json::{json, Value};

use crate::study::{
    baseline_without_noise, IngestOutcome, Status, Study, StudyCertificate, StudyError,
};

impl Study {
    /// The study as `study new --json` describes it: its file, target, sources, axes, band W
    /// (rad/s) and the store's schema version.
    pub fn description(&self) -> Result<Value, StudyError> {
        let config = &self.config;
        Ok(json!({
            "study": self.path(),
            "target": config.target,
            "sources": config.sources,
            "axes": config.axes,
            "band_rad_s": [config.band.0, config.band.1],
            "schema_version": self.store().schema_version()?,
        }))
    }
}

/// `study next --json`: every planned item (a single-sinusoid experiment or a multisine flight)
/// serialised, with `reference_csv` the file written for the i-th where `reference_files` has
/// one, and `done` when nothing is left to fly.
pub fn next_json<T: Serialize>(planned: &[T], reference_files: &[String]) -> Value {
    let experiments: Vec<Value> = planned
        .iter()
        .enumerate()
        .map(|(i, item)| {
            let mut value = serde_json::to_value(item).expect("a plan serialises");
            if let Some(file) = reference_files.get(i) {
                value["reference_csv"] = json!(file);
            }
            value
        })
        .collect();
    json!({ "experiments": experiments, "done": planned.is_empty() })
}

impl IngestOutcome {
    /// `study ingest --json` of this outcome for `plan` flown by `robot`: whether the log was
    /// stored (false: the plan already held this log), how it was read, and per axis every
    /// fitted line (|Ĝ|, phase in degrees, standard error, harmonic ratio) with the
    /// intermodulation and cross-axis content of a multisine flight (null for a sinusoid).
    pub fn json(&self, plan: &str, robot: &str) -> Value {
        let axes: Vec<Value> = self
            .axes
            .iter()
            .enumerate()
            .map(|(a, (axis, samples))| {
                let content = self.content.get(a).copied().flatten();
                let lines: Vec<Value> = samples
                    .iter()
                    .map(|s| {
                        let g = s.response();
                        json!({
                            "omega_rad_s": s.omega_rad_s,
                            "response": s.response,
                            "gain": g.norm(),
                            "phase_deg": g.arg().to_degrees(),
                            "standard_error": s.standard_error,
                            "harmonic_ratio": s.harmonic_ratio,
                        })
                    })
                    .collect();
                json!({
                    "axis": axis,
                    "samples": lines,
                    "intermodulation_ratio": content.map(|c| c.intermodulation_ratio),
                    "cross_axis_ratio": content.map(|c| c.cross_axis_ratio),
                    "unsettled": content.map(|c| c.unsettled),
                })
            })
            .collect();
        let stored = matches!(self.ingested, crate::store::Ingested::Stored);
        json!({ "plan": plan, "robot": robot, "stored": stored, "log": self.report, "axes": axes })
    }
}

impl Status {
    /// `study status --json`: per axis its iterations, convergence and each source's estimate
    /// (`sources` the study's source names, in its order), the robot seconds, the stored and
    /// imported sample counts.
    pub fn json(&self, sources: &[String]) -> Value {
        let axes: Vec<Value> = self
            .axes
            .iter()
            .map(|a| {
                let sources: Vec<Value> = sources
                    .iter()
                    .zip(&a.estimates)
                    .map(|(name, e)| json!({ "name": name, "estimate": e }))
                    .collect();
                json!({
                    "axis": a.axis,
                    "iterations": a.iterations,
                    "converged": a.converged,
                    "finished": a.finished,
                    "sources": sources,
                })
            })
            .collect();
        json!({
            "axes": axes,
            "robot_seconds": self.robot_seconds,
            "samples": self.samples,
            "imported": self.imported,
        })
    }
}

/// The target's baseline error ‖e_t,b‖₂ from a log of it flying y_d on its baseline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaselineError {
    /// As logged: the root sum of squares of the axes' ‖y_a − y_d‖₂.
    pub measured: f64,
    /// Less the target's measurement noise ([`baseline_without_noise`]): what Remark 1 uses.
    pub without_noise: f64,
}

impl BaselineError {
    /// From the per-axis ‖y_a − y_d‖₂ (`errors`, the study's axes in order) of a log of
    /// `seconds`, with the target's noise σ̂ per axis ([`Study::target_noise_std`]).
    pub fn new(errors: &[f64], noise_std: &[Option<f64>], seconds: f64) -> Self {
        Self {
            measured: errors.iter().fold(0.0, |sum: f64, e| sum.hypot(*e)),
            without_noise: baseline_without_noise(errors, noise_std, seconds),
        }
    }
}

/// `study certify --json` without its trajectory's description: the baseline error used and as
/// logged (null without a baseline log), the target's noise σ̂ per axis, and the certificates.
pub fn certify_json(
    certificates: &[StudyCertificate],
    baseline: Option<BaselineError>,
    noise_std: &[Option<f64>],
) -> Value {
    json!({
        "baseline_error": baseline.map(|b| b.without_noise),
        "baseline_error_measured": baseline.map(|b| b.measured),
        "baseline_noise_std": noise_std,
        "certificates": certificates,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight_log::LogError;
    use crate::store::StoreError;
    use crate::study::ErrorKind;

    #[test]
    fn next_json_names_the_written_files_and_says_when_done() {
        let planned = [json!({ "plan_id": "a" }), json!({ "plan_id": "b" })];
        let listed = next_json(&planned, &["a.csv".to_string()]);
        assert_eq!(listed["done"], false);
        assert_eq!(listed["experiments"][0]["reference_csv"], "a.csv");
        assert!(listed["experiments"][1].get("reference_csv").is_none());
        assert_eq!(
            next_json::<Value>(&[], &[]),
            json!({ "experiments": [], "done": true })
        );
    }

    #[test]
    fn the_baseline_is_measured_over_every_axis_and_loses_its_noise() {
        let baseline = BaselineError::new(&[3.0, 4.0], &[Some(0.1), None], 100.0);
        assert_eq!(baseline.measured, 5.0);
        assert_eq!(baseline.without_noise, (9.0f64 - 1.0 + 16.0).sqrt());
    }

    #[test]
    fn errors_have_the_kind_a_front_end_reports() {
        let log = |error| StudyError::Log {
            path: "log.csv".into(),
            error,
        };
        assert_eq!(log(LogError::Fit("cut".into())).kind(), ErrorKind::BadLog);
        assert_eq!(log(LogError::Empty("t".into())).kind(), ErrorKind::Input);
        let io = StoreError::Io {
            path: "study.db".into(),
            message: "disk full".into(),
        };
        assert_eq!(StudyError::from(io).kind(), ErrorKind::Io);
        assert_eq!(StudyError::Usage("no".into()).kind(), ErrorKind::Input);
    }
}
