//! The command line's boundary: value rules for the flags ([`values`]) and the output rule
//! ([`output`]), the ceilings of the counts ([`ceiling`]) and the
//! size caps of the input files ([`input`]). Every command checks its arguments and its output paths with these before
//! any work starts, so a bad input costs nothing and leaves nothing behind.

pub mod ceiling;
pub mod input;
pub mod output;
pub mod values;

pub use output::{prepare_dir, prepare_file, Outputs};
