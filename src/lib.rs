//! `hermite`: evaluate very many cubic splines at once, on the GPU or the CPU.
//!
//! The data flow, one module a step: input ([`io`]) → a validated [`Batch`] ([`batch`],
//! [`knots`]) → slopes solved on the CPU in f64 ([`solve()`]) → [`Curves`] → sampled into
//! [`Samples`] by the CPU ([`cpu`]) or the GPU ([`gpu`]), using the Hermite bases
//! ([`basis`]) → written out ([`io`]) or compared with the f64 reference ([`check`]).
//! [`cli`], [`bench`](mod@bench) and [`random`] serve the `hermite` command.
//!
//! ```no_run
//! use hermite::{Batch, End, Knots};
//!
//! let mut batch = Batch::new(2)?;
//! batch.push(&[0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 6.0, 3.0, 8.0, 0.0], End::Natural, &Knots::Uniform)?;
//! let curves = hermite::solve(batch); // f64 slopes
//! let p = curves.eval(0, 0.5); // any parameter: value, d1, d2
//! let gpu = hermite::gpu::Gpu::new()?;
//! let samples = gpu.evaluate(&curves, 32, true)?; // f32 samples (+ derivatives)
//! let report = hermite::check::compare(&curves, 32, &samples)?;
//! assert!(report.passed());
//! # Ok::<(), hermite::Error>(())
//! ```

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
