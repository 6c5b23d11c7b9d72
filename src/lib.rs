//! `hermite`: evaluate very many cubic splines at once, on the GPU or the CPU.
//!
//! The data flow (DESIGN.md §2): input ([`io`]) → a validated [`Batch`] of splines, each
//! with its [`End`] conditions and [`Knots`] → slopes solved on the CPU in f64
//! ([`solve()`]) → [`Curves`] → sampled as a [`Sampling`] asks, with the [`Derivatives`]
//! asked for, by the CPU ([`cpu`]) or the GPU ([`gpu`]), using the Hermite bases
//! ([`basis`]) → [`Samples`] with their [`Layout`], or streamed to a [`Sink`] → written out
//! ([`io`]), compared with the f64 reference ([`check`]), or drawn ([`gpu::render`], or
//! on the CPU by [`render::cpu`]).
//!
//! The types are at the crate root; the modules that remain are families of functions
//! (`cpu::evaluate`, `check::compare`, `io::json::parse`, ...), the GPU and its renderer,
//! and the sampling within a tolerance with the bound it proves ([`tolerance`]).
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
mod batch;
pub mod check;
pub mod cpu;
mod curves;
mod error;
pub mod gpu;
pub mod io;
mod knots;
mod length;
mod memory;
pub mod ppoly;
pub mod render;
mod samples;
mod sampling;
mod solve;

/// The command's reproducible random batches and the tiny-skia reference picture, for the
/// command, the tests and the benchmarks: not part of the library's API.
#[cfg(any(test, feature = "cli", feature = "testing"))]
#[doc(hidden)]
pub mod testing;

pub use batch::{Batch, End, MAX_DIM, Side};
pub use curves::{Curves, Evaluation};
pub use error::{Error, F32_LIMIT, Problem, Result};
pub use knots::{Knots, MIN_RELATIVE_GAP};
pub use ppoly::{PPoly, Roots};
pub use samples::{ChunkOut, Samples, Sink, Value};
pub use sampling::{
    Derivatives, Extrapolate, Layout, Parameters, Placement, Sampling, segment_of, tolerance,
};
pub use solve::{solve, solve_columns, solve_reusing};

/// The README's code blocks, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
