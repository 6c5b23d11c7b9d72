//! `hermite`: evaluate very many cubic splines at once, on the GPU or the CPU.
//!
//! The data flow: input → validated [`Batch`] → slopes solved on the CPU in f64
//! ([`solve()`]) → [`Curves`] → sampled by the CPU or the GPU into
//! samples → written out, or compared with the f64 reference ([`check`]).

pub mod basis;
pub mod batch;
pub mod curves;
pub mod error;
pub mod knots;
pub mod solve;

pub use batch::{Batch, End};
pub use curves::{Curves, Evaluation};
pub use error::{Error, Problem, Result};
pub use knots::Knots;
pub use solve::solve;
pub mod cpu;
pub mod samples;
pub use samples::Samples;
pub mod bench;
pub mod check;
pub mod cli;
pub mod gpu;
pub mod io;
pub mod random;
