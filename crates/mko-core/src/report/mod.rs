//! Reports on solved trials: the paper's comparison of the two solvers ([`compare()`]).

pub mod compare;

pub use compare::{compare, Comparison};
