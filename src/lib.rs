//! `hermite`: evaluate very many cubic splines at once, on the GPU or the CPU.
//!
//! The data flow, one module a step (DESIGN.md §2): input ([`io`]) → a validated
//! [`Batch`] ([`batch`], [`knots`]) → slopes solved on the CPU in f64 ([`solve()`]) →
//! [`Curves`] → sampled as a [`Sampling`] asks ([`sampling`]) by the CPU ([`cpu`]) or the
//! GPU ([`gpu`]), using the Hermite bases ([`basis`]) → [`Samples`] with their [`Layout`],
//! streamed to a [`Sink`] ([`samples`]) → written out ([`io`]) or compared with the f64
//! reference ([`check`]).
//!
//! The library never prints and reads no environment variable, except through
//! [`gpu::GpuOptions::from_env`], which the `hermite` command calls. Its command-line
//! dependencies sit behind the default `cli` feature.
//!
//! ```
//! use hermite::{Batch, Derivatives, End, Knots, Sampling};
//!
//! let mut batch = Batch::new(2)?;
//! batch.push(&[0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 6.0, 3.0, 8.0, 0.0], End::Natural, &Knots::Uniform)?;
//! let curves = hermite::solve(batch); // f64 slopes
//! let p = curves.eval(0, 0.5); // any parameter: value, d1, d2
//! assert!((p.value[1] - 1.09375).abs() < 1e-12);
//! let sampling = Sampling::per_segment(32);
//! let samples = hermite::cpu::evaluate(&curves, &sampling, Derivatives::First)?; // f32
//! assert_eq!(samples.layout.offsets, [0, 4 * 32 + 1]);
//! let report = hermite::check::compare(&curves, &samples)?; // against the f64 reference
//! assert!(report.passed());
//! # Ok::<(), hermite::Error>(())
//! ```

extern crate self as hermite;

pub mod basis;
pub mod batch;
pub mod check;
pub mod cpu;
pub mod curves;
pub mod error;
pub mod gpu;
pub mod io;
pub mod knots;
mod length;
pub mod samples;
pub mod sampling;
pub mod solve;
pub mod tolerance;

/// The command's reproducible random batches, for the unit tests.
#[cfg(test)]
#[path = "cli/random.rs"]
#[allow(dead_code, reason = "the unit tests use part of it")]
mod random;

pub use batch::{Batch, End, Side};
pub use curves::{Curves, Evaluation};
pub use error::{Error, Problem, Result};
pub use knots::Knots;
pub use samples::{ChunkOut, Samples, Sink};
pub use sampling::{Derivatives, Layout, Sampling};
pub use solve::solve;

/// The README's code blocks, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
