//! PNG output: an RGBA8 picture (from [`crate::gpu::render`]) written atomically.

use std::path::Path;

use super::AtomicFile;
use crate::error::{Error, Result};

/// Writes `rgba` (`width * height * 4` bytes, rows top to bottom, straight alpha) as an
/// RGBA8 PNG at `path`, atomically: on any failure no file appears and an existing one
/// keeps its bytes.
pub fn write(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<()> {
    write_into(AtomicFile::create(path)?, width, height, rgba)
}

/// Writes the PNG into `file`, made beforehand (so that an unwritable path is an error
/// before any drawing), and commits it.
pub fn write_into(mut file: AtomicFile, width: u32, height: u32, rgba: &[u8]) -> Result<()> {
    let path = file.path().to_path_buf();
    let path = path.as_path();
    if rgba.len() as u64 != u64::from(width) * u64::from(height) * 4 {
        return Err(Error::Invalid(format!(
            "{} bytes are not a {width}x{height} RGBA8 picture",
            rgba.len()
        )));
    }
    let failed = |e: ::png::EncodingError| match e {
        ::png::EncodingError::IoError(e) => Error::io(path, e),
        e => Error::io(path, std::io::Error::other(e)),
    };
    {
        let mut encoder = ::png::Encoder::new(file.writer(), width, height);
        encoder.set_color(::png::ColorType::Rgba);
        encoder.set_depth(::png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(failed)?;
        writer.write_image_data(rgba).map_err(failed)?;
        writer.finish().map_err(failed)?;
    }
    file.commit()
}
