//! Scenarios: each implements [`crate::problem::Problem`].
//!
//! * [`rocksample`]: standard RockSample (Smith & Simmons 2004), to check the search against
//!   published numbers; its discrete check outcome is the inferred property.
//! * [`grid`]: the grid geometry the RockSample variants share.

pub mod grid;
pub mod rocksample;
