//! `hermite`: evaluate very many cubic splines at once, on the GPU or the CPU.
//!
//! The data flow, one module a step: input ([`io`]) → a validated [`Batch`] ([`batch`],
//! [`knots`]) → slopes solved on the CPU in f64 ([`solve()`]) → [`Curves`] → sampled into
//! [`Samples`] by the CPU ([`cpu`]) or the GPU ([`gpu`]), using the Hermite bases
//! ([`basis`]) → written out ([`io`]) or compared with the f64 reference ([`check`]).
//! [`cli`], [`bench`](mod@bench) and [`random`] serve the `hermite` command.

pub mod basis;
pub mod batch;
pub mod bench;
pub mod check;
pub mod cli;
pub mod cpu;
pub mod curves;
pub mod error;
pub mod gpu;
pub mod io;
pub mod knots;
pub mod random;
pub mod samples;
pub mod solve;

pub use batch::{Batch, End};
pub use curves::{Curves, Evaluation};
pub use error::{Error, Problem, Result};
pub use knots::Knots;
pub use samples::Samples;
pub use solve::solve;
