//! NumPy `.npy` output (format version 1.0, little-endian), a [`Sink`] written chunk by
//! chunk.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::header;
use crate::error::{Error, Result};
use crate::io::AtomicFile;
use crate::samples::{ChunkOut, Sink, Value};
use crate::sampling::Layout;

/// Writes a float32 array of shape `(values.len() / dim, dim)`.
pub fn write_f32(
    out: &mut (impl Write + ?Sized),
    values: &[f32],
    dim: usize,
) -> std::io::Result<()> {
    header(out, "<f4", &[values.len() / dim, dim])?;
    write_data(out, values)
}

/// Writes values with no header (the body of an array, piece by piece), little-endian.
pub fn write_data<T: Value>(out: &mut (impl Write + ?Sized), values: &[T]) -> std::io::Result<()> {
    if cfg!(target_endian = "little") {
        out.write_all(bytemuck::cast_slice(values))
    } else {
        values.iter().try_for_each(|v| {
            let mut bytes = bytemuck::bytes_of(v).to_vec();
            bytes.reverse();
            out.write_all(&bytes)
        })
    }
}

/// Writes a float64 vector.
pub fn write_f64(out: &mut (impl Write + ?Sized), values: &[f64]) -> std::io::Result<()> {
    header(out, "<f8", &[values.len()])?;
    values
        .iter()
        .try_for_each(|v| out.write_all(&v.to_le_bytes()))
}

/// Writes a uint64 vector.
pub fn write_u64(out: &mut (impl Write + ?Sized), values: &[u64]) -> std::io::Result<()> {
    header(out, "<u8", &[values.len()])?;
    values
        .iter()
        .try_for_each(|v| out.write_all(&v.to_le_bytes()))
}

/// NPY output: `OUT.npy` (float32, shape (samples, dim)), `OUT.offsets.npy` (uint64 start
/// of each spline), `OUT.t.npy` (float64 parameter of each sample, for given parameters
/// and sampling by tolerance)
/// and the derivatives asked for; headers written once the layout is known, then the data
/// chunk by chunk.
pub struct Writer<'a> {
    out: &'a mut dyn Write,
    path: &'a Path,
    parameters: Option<AtomicFile>,
    derivatives: Option<AtomicFile>,
    second_derivatives: Option<AtomicFile>,
    offsets: Option<AtomicFile>,
}

impl<'a> Writer<'a> {
    /// Writes the positions to `out` (the file at `path`) and the siblings beside it.
    pub fn new(out: &'a mut dyn Write, path: &'a Path) -> Self {
        Writer {
            out,
            path,
            parameters: None,
            derivatives: None,
            second_derivatives: None,
            offsets: None,
        }
    }

    /// `OUT.suffix.npy` beside `OUT.npy`.
    fn sibling(&self, suffix: &str) -> PathBuf {
        crate::io::npy_sibling(self.path, suffix)
    }
}

/// Writes through `f` to `file`, naming the file in errors.
fn into(
    file: &mut AtomicFile,
    f: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let path = file.path().to_path_buf();
    f(file.writer()).map_err(|e| Error::io(path, e))
}

impl<T: Value> Sink<T> for Writer<'_> {
    fn begin(&mut self, layout: &Layout) -> Result<()> {
        let mut offsets = AtomicFile::create(self.sibling("offsets"))?;
        let starts: Vec<u64> = layout.offsets[..layout.splines()]
            .iter()
            .map(|&o| o as u64)
            .collect();
        into(&mut offsets, |w| write_u64(w, &starts))?;
        self.offsets = Some(offsets);
        if let Some((parameters, _)) = layout.given() {
            let mut t = AtomicFile::create(self.sibling("t"))?;
            into(&mut t, |w| write_f64(w, parameters.values()))?;
            self.parameters = Some(t);
        }
        let shape = [layout.len(), layout.dim];
        let orders = [
            (layout.derivatives.first(), "derivatives"),
            (layout.derivatives.second(), "second_derivatives"),
        ];
        for (wanted, name) in orders.into_iter().filter(|o| o.0) {
            let mut d = AtomicFile::create(self.sibling(name))?;
            into(&mut d, |w| header(w, T::NPY, &shape))?;
            if wanted && name == "derivatives" {
                self.derivatives = Some(d);
            } else {
                self.second_derivatives = Some(d);
            }
        }
        header(self.out, T::NPY, &shape).map_err(|e| Error::io(self.path, e))
    }

    fn chunk(&mut self, chunk: &ChunkOut<'_, T>) -> Result<()> {
        write_data(self.out, chunk.points).map_err(|e| Error::io(self.path, e))?;
        if let (Some(f), Some(d)) = (self.derivatives.as_mut(), chunk.derivatives) {
            into(f, |w| write_data(w, d))?;
        }
        let second = (self.second_derivatives.as_mut(), chunk.second_derivatives);
        if let (Some(f), Some(d)) = second {
            into(f, |w| write_data(w, d))?;
        }
        Ok(())
    }
}

impl<T: Value> crate::io::Writer<T> for Writer<'_> {
    fn finish(self: Box<Self>) -> Result<Vec<AtomicFile>> {
        let files = self.offsets.into_iter().chain(self.parameters);
        let files = files.chain(self.derivatives);
        Ok(files.chain(self.second_derivatives).collect())
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn header_is_aligned() {
        let mut v = Vec::new();
        super::write_f32(&mut v, &[1.0, 2.0, 3.0, 4.0], 2).unwrap();
        let header = v.len() - 16;
        assert_eq!(header % 64, 0);
        assert_eq!(&v[..8], b"\x93NUMPY\x01\x00");
        assert_eq!(usize::from(u16::from_le_bytes([v[8], v[9]])), header - 10);
        assert_eq!(&v[header..header + 4], 1f32.to_le_bytes());
        let text = std::str::from_utf8(&v[10..header]).unwrap();
        assert!(text.starts_with("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2), }"));
        assert!(text.ends_with('\n'));
    }
}
