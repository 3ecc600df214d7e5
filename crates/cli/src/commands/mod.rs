//! One module per subcommand.

pub mod analyze;
pub mod certify;
pub mod fleet;
pub mod fly;
pub mod reproduce;
pub mod study;
pub mod train;
pub mod transfer;
