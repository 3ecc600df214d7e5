//! A flight log into a study of either design: the columns its roles are read from, named as a
//! front end's user named them, and the design's own reading (a multisine flight through
//! `{axis}` column templates, a single sinusoid through its three columns).

use shareguard::estimator::Design;

use crate::flight_log::{Columns, ReadOptions};
use crate::flights::FlightLogFormat;
use crate::study::{IngestOutcome, Study, StudyError};

/// The columns a log's roles are read from (`None`: the design's default).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LogColumns<'a> {
    /// The time column (s, or the unit of [`ReadOptions::time_unit`]).
    pub time: &'a str,
    /// The reference flown: `reference` by default; for a multisine flight a name with `{axis}`
    /// in it, one column per axis (`{axis}_r` by default, as `shareguard fly --out` writes).
    pub reference: Option<&'a str>,
    /// The measured output: `output` by default; for a multisine flight `{axis}_a`.
    pub output: Option<&'a str>,
}

/// The reference and output column templates of a multisine flight.
pub const FLIGHT_TEMPLATES: (&str, &str) = ("{axis}_r", "{axis}_a");

impl Study {
    /// Checks and fits a log (named `log_name` in messages, its text `content`) of `plan_id`
    /// flown by `robot` and stores it, reading the columns `roles` names as the study's design
    /// does: a multisine flight carries every axis through `{axis}` templates, a single
    /// sinusoid has one reference and one output column. The store is unchanged when anything
    /// is wrong.
    pub fn ingest_log(
        &mut self,
        robot: &str,
        plan_id: &str,
        log_name: &str,
        content: &str,
        roles: &LogColumns,
        options: ReadOptions,
    ) -> Result<IngestOutcome, StudyError> {
        if self.config.design == Design::Multisine {
            return self.ingest_flight_columns(robot, plan_id, log_name, content, roles, options);
        }
        let columns = Columns {
            time: roles.time.to_string(),
            reference: roles.reference.unwrap_or("reference").to_string(),
            output: roles.output.unwrap_or("output").to_string(),
        };
        columns
            .check()
            .map_err(|e| StudyError::Usage(e.to_string()))?;
        self.ingest(robot, plan_id, log_name, content, &columns, options)
    }

    /// [`Study::ingest_log`] of a multisine flight: every axis' columns from the templates.
    fn ingest_flight_columns(
        &mut self,
        robot: &str,
        plan_id: &str,
        log_name: &str,
        content: &str,
        roles: &LogColumns,
        options: ReadOptions,
    ) -> Result<IngestOutcome, StudyError> {
        let templates = (
            roles.reference.unwrap_or(FLIGHT_TEMPLATES.0),
            roles.output.unwrap_or(FLIGHT_TEMPLATES.1),
        );
        for (flag, template) in [
            ("--reference-column", templates.0),
            ("--output-column", templates.1),
        ] {
            if !template.contains("{axis}") {
                return Err(StudyError::Usage(format!(
                    "{flag} `{template}`: a flight carries every axis; name the columns with `{{axis}}` in them, e.g. `{{axis}}_r`"
                )));
            }
        }
        let columns = |axis: &str| {
            (
                templates.0.replace("{axis}", axis),
                templates.1.replace("{axis}", axis),
            )
        };
        let format = FlightLogFormat {
            time: roles.time,
            columns: &columns,
            options,
        };
        self.ingest_flight(robot, plan_id, log_name, content, &format)
    }
}
