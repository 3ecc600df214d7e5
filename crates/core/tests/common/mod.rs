pub mod fleets;
