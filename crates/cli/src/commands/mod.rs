//! One module per subcommand.

pub mod analyze;
pub mod certify;
pub mod fleet;
pub mod fly;
pub mod reproduce;
pub mod study;
pub mod study_run;
pub mod train;
pub mod transfer;
