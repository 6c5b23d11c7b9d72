//! The GPU path: device setup, the Pod twins of the kernel's data, and chunked evaluation.

pub mod device;
pub mod eval;
pub mod layout;

pub use crate::samples::ChunkOut;
pub use device::{Gpu, adapters};
pub use eval::{Kernel, Shape, Timings, shader};
