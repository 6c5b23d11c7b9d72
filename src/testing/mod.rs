//! What the command, the Python package, the tests and the benchmarks share besides the
//! library: reproducible random batches ([`random`]); what reports say about where they ran
//! and `info --json`'s object ([`report`]); `--spacing D`'s parameters ([`spacing`]);
//! `hermite check`'s run and `check --json`'s object ([`check`]), which the command prints
//! and Python's `hermite.check()` returns; with the `cli` feature, the independent CPU
//! picture drawn by tiny-skia ([`skia`]); the GPU internals the kernel benchmarks drive
//! ([`gpu`]); and the copy, the size check, zeroed memory advised as huge pages and the shortest number
//! format that the command and the Python package share with the library. Hidden from the documentation: not part of the API.

// The check and the reports open adapters and wait on them: native only.
#[cfg(not(target_arch = "wasm32"))]
pub mod check;
pub mod random;
#[cfg(not(target_arch = "wasm32"))]
pub mod report;
#[cfg(feature = "cli")]
pub mod skia;
pub mod spacing;

pub use crate::error::shortest;
pub use crate::memory::{ensure_fits, parallel_copy, zeroed_vec};

/// The GPU path's internals that the kernel benchmarks drive directly: the eval kernel's
/// source for a dim, its Pod twins and packing, and the layout-entry builder.
pub mod gpu {
    pub use crate::gpu::layout::{Chunk, EvalParams, SegmentEntry, TILE, node_floats, pack};
    pub use crate::gpu::pipelines::{layout_entry, shader};
}
