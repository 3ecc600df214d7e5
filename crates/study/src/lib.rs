//! Algorithm 1 on real robots, over hours or days: a study plans each experiment inside the robot's
//! safety envelope, a person flies it on any stack and hands back the log, and the study keeps every
//! log and fitted sample in SQLite. The estimator is never stored: every command rebuilds it from the
//! stored observations (`Estimator::replay`), so the store is the only state.

pub mod alignment;
pub mod envelope;
pub mod flight_log;
pub mod flights;
pub mod ingest;
pub mod report;
pub mod store;
pub mod study;
#[cfg(test)]
mod temporary_store;
pub use shareguard::text;

pub use envelope::{Envelope, EnvelopeError};
pub use flight_log::{
    tracking_errors, Columns, FlightLog, LogError, LogReport, ReadOptions, Repairs, TimeUnit,
};
pub use flights::{AxisLines, FlightLogFormat, NextFlight, RobotFlight};
pub use ingest::{LogColumns, FLIGHT_TEMPLATES};
pub use report::{certify_json, next_json, BaselineError};
/// The SQLite binding the store uses, for tools and tests that inspect a study file.
pub use rusqlite;
pub use store::{
    FlightSamples, Ingested, Store, StoreError, StoredFlight, StoredPlan, APPLICATION_ID,
};
pub use study::{
    AxisBound, AxisStatus, ErrorKind, IngestOutcome, NextExperiment, SourceResidual, Status, Study,
    StudyCertificate, StudyConfig, StudyError,
};
