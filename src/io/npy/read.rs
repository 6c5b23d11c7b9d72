//! NumPy `.npy` input (format versions 1.0 and 2.0, little-endian, C order): the points of
//! a batch with their offsets (DESIGN §3, "Input"), and the parameters of `--at PARAMS.npy`.
//!
//! Every error is one [`Error::Parse`] line that starts with the file's path.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use crate::batch::{Batch, MAX_DIM};
use crate::error::{Error, Result};
use crate::knots::Knots;

use super::{MAGIC, itemsize, parse_header, shape_text};

/// One array as stored: its dtype, shape and raw little-endian bytes (C order).
#[derive(Debug, Clone, PartialEq)]
pub struct Array {
    /// NumPy's type string, such as `<f8` or `|u1` (never big-endian).
    pub descr: String,
    /// The dimensions; empty for a 0-d array.
    pub shape: Vec<usize>,
    /// `count() * itemsize` bytes, little-endian.
    pub data: Vec<u8>,
}

impl Array {
    /// The number of elements (the product of the shape).
    pub fn count(&self) -> usize {
        self.shape.iter().product()
    }
}

/// Reads an `.npy` file: version 1.0 or 2.0, a header dict of `descr`, `fortran_order` and
/// `shape`, and data of exactly `product(shape) * itemsize` bytes. Refuses Fortran order,
/// big-endian and non-numeric dtypes, truncated or oversized data and malformed headers.
pub fn read_array(path: &Path) -> Result<Array> {
    let name = path.display();
    let bad = |m: String| Error::Parse(format!("{name}: {m}"));
    let mut file = File::open(path).map_err(|e| Error::io(path, e))?;
    let file_len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    let mut prefix = [0u8; 12];
    let fixed = 10u64.min(file_len) as usize;
    file.read_exact(&mut prefix[..fixed])
        .map_err(|e| Error::io(path, e))?;
    if fixed < 10 || &prefix[..6] != MAGIC {
        return Err(bad(
            "not an .npy file (it does not start with \\x93NUMPY)".into()
        ));
    }
    let (header_len, start) = match (prefix[6], prefix[7]) {
        (1, 0) => (u64::from(u16::from_le_bytes([prefix[8], prefix[9]])), 10),
        (2, 0) => {
            if file_len < 12 {
                return Err(bad("the header is cut short".into()));
            }
            file.read_exact(&mut prefix[10..12])
                .map_err(|e| Error::io(path, e))?;
            let len = u32::from_le_bytes([prefix[8], prefix[9], prefix[10], prefix[11]]);
            (u64::from(len), 12)
        }
        (major, minor) => {
            return Err(bad(format!(
                "format version {major}.{minor} is not supported (1.0 or 2.0)"
            )));
        }
    };
    if start + header_len > file_len {
        return Err(bad(format!(
            "the header is cut short ({header_len} bytes announced, {} in the file)",
            file_len - start
        )));
    }
    let mut header = vec![0u8; header_len as usize];
    file.read_exact(&mut header)
        .map_err(|e| Error::io(path, e))?;
    let header = parse_header(&header).map_err(|m| bad(format!("malformed header: {m}")))?;
    if header.fortran_order {
        return Err(bad(
            "fortran_order is True; save the array in C order (np.ascontiguousarray)".into(),
        ));
    }
    let itemsize = itemsize(&header.descr).map_err(bad)?;
    let expected = header
        .shape
        .iter()
        .try_fold(itemsize, |acc, &d| acc.checked_mul(d))
        .filter(|&b| b <= isize::MAX as usize)
        .ok_or_else(|| {
            bad(format!(
                "shape {} of '{}' is too large to read",
                shape_text(&header.shape),
                header.descr
            ))
        })?;
    let found = file_len - start - header_len;
    if found != expected as u64 {
        let what = if found < expected as u64 {
            "truncated"
        } else {
            "longer than its header says"
        };
        return Err(bad(format!(
            "{what}: shape {} of '{}' needs {expected} bytes of data, the file has {found}",
            shape_text(&header.shape),
            header.descr
        )));
    }
    let mut data = Vec::with_capacity(expected);
    file.take(expected as u64)
        .read_to_end(&mut data)
        .map_err(|e| Error::io(path, e))?;
    if data.len() != expected {
        return Err(bad(format!(
            "truncated: {} bytes of data read, {expected} expected",
            data.len()
        )));
    }
    Ok(Array {
        descr: header.descr,
        shape: header.shape,
        data,
    })
}

/// Reads points: float32 (`<f4`) or float64 (`<f8`) of shape (points, dim) with dim 1 to
/// 4, or (points,) for dim 1. Returns the dimension and the values, row-major, widened to
/// f64 (exactly, for float32).
pub fn read_points(path: &Path) -> Result<(usize, Vec<f64>)> {
    let array = read_array(path)?;
    let dim = match array.shape[..] {
        [_] => 1,
        [_, dim] => dim,
        _ => {
            return Err(Error::Parse(format!(
                "{}: expected shape (points, dim) or (points,), found {}",
                path.display(),
                shape_text(&array.shape)
            )));
        }
    };
    if !(1..=MAX_DIM).contains(&dim) {
        return Err(Error::Parse(format!(
            "{}: points have {dim} coordinates (shape {}); hermite takes 1 to {MAX_DIM}",
            path.display(),
            shape_text(&array.shape)
        )));
    }
    Ok((dim, floats(path, &array)?))
}

/// Reads the offsets of `total` points: a 1-D `<u8` or `<i8` array, each spline's first
/// point, starting at 0, strictly increasing and each below `total` (an empty array means
/// no spline, and needs `total` = 0). Returns the offsets with `total` appended.
pub fn read_offsets(path: &Path, total: usize) -> Result<Vec<usize>> {
    offsets(path, total, "points", true)
}

/// Reads a batch from `IN.npy` (see [`read_points`]) and its sibling `IN.offsets.npy` (see
/// [`read_offsets`]), every spline with the default end condition, and with the default
/// knots unless a sibling `IN.knots.npy` gives them (see [`read_knots`]).
pub fn read_batch(path: &Path, defaults: &crate::io::Defaults) -> Result<Batch> {
    let (dim, points) = read_points(path)?;
    let total = points.len() / dim;
    let offsets_path = sibling(path, "offsets");
    need(
        path,
        &offsets_path,
        "the index of each spline's first point",
    )?;
    let offsets = read_offsets(&offsets_path, total)?;
    let knots_path = sibling(path, "knots");
    let knots = match std::fs::metadata(&knots_path) {
        Ok(_) => Some(read_knots(&knots_path, total)?),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(Error::io(knots_path, e)),
    };
    let mut batch = Batch::new(dim)?;
    batch.reserve(offsets.len().saturating_sub(1), total);
    for pair in offsets.windows(2) {
        let closed = defaults.end.is_closed();
        let own = knots
            .as_ref()
            .map(|k| Knots::per_point(&k[pair[0]..pair[1]], closed));
        batch.push(
            &points[pair[0] * dim..pair[1] * dim],
            defaults.end.clone(),
            own.as_ref().unwrap_or(&defaults.knots),
        )?;
    }
    Ok(batch)
}

/// Reads `IN.knots.npy`: float64 (or float32), 1-D, one knot per point of `IN.npy`
/// (`total` of them), each spline's knots where its points are. A periodic spline's
/// closing knot follows [`Knots::per_point`]'s rule.
pub fn read_knots(path: &Path, total: usize) -> Result<Vec<f64>> {
    let array = read_array(path)?;
    if array.shape[..] != [total] {
        return Err(Error::Parse(format!(
            "{}: expected {total} knots (shape ({total},), one per point), found shape {}",
            path.display(),
            shape_text(&array.shape)
        )));
    }
    floats(path, &array)
}

/// Reads the parameters of `--at PARAMS.npy`: `PARAMS.npy`, float64 (or float32), 1-D, all
/// splines' parameters one after another (NaN and infinities are refused, naming the
/// spline, by [`Parameters::new`](crate::sampling::Parameters::new)); and its sibling `PARAMS.offsets.npy`,
/// each spline's first parameter, as for [`read_offsets`] except that a spline may have no
/// parameter (offsets non-decreasing, each at most the total). Returns the values and the
/// offsets with the total appended.
pub fn read_parameters(path: &Path) -> Result<(Vec<f64>, Vec<usize>)> {
    let array = read_array(path)?;
    if array.shape.len() != 1 {
        return Err(Error::Parse(format!(
            "{}: expected a 1-D array of parameters, found shape {}",
            path.display(),
            shape_text(&array.shape)
        )));
    }
    let values = floats(path, &array)?;
    let offsets_path = sibling(path, "offsets");
    need(
        path,
        &offsets_path,
        "the index of each spline's first parameter",
    )?;
    let offsets = offsets(&offsets_path, values.len(), "parameters", false)?;
    Ok((values, offsets))
}

/// `IN.suffix.npy` beside `IN.npy`.
fn sibling(path: &Path, suffix: &str) -> PathBuf {
    crate::io::npy_sibling(path, suffix)
}

/// Refuses a missing sibling `offsets` of `path`, saying what it must hold.
fn need(path: &Path, offsets: &Path, holds: &str) -> Result<()> {
    match std::fs::metadata(offsets) {
        Ok(_) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(Error::Parse(format!(
            "{}: its offsets file {} is missing (a 1-D int64 or uint64 array: {holds})",
            path.display(),
            offsets.display()
        ))),
        Err(e) => Err(Error::io(offsets, e)),
    }
}

/// The values of a float32 or float64 array, as f64.
fn floats(path: &Path, array: &Array) -> Result<Vec<f64>> {
    Ok(match array.descr.as_str() {
        "<f8" => array
            .data
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect(),
        "<f4" => array
            .data
            .chunks_exact(4)
            .map(|c| f64::from(f32::from_le_bytes(c.try_into().expect("4 bytes"))))
            .collect(),
        other => {
            return Err(Error::Parse(format!(
                "{}: expected float32 or float64, found '{other}'",
                path.display()
            )));
        }
    })
}

/// Reads and checks an offsets array indexing `total` `unit`s: 1-D int64 or uint64, first
/// 0, each below `total` and greater than the one before (`strict`), or else each at most
/// `total` and no less than the one before. Returns the offsets with `total` appended.
fn offsets(path: &Path, total: usize, unit: &str, strict: bool) -> Result<Vec<usize>> {
    let name = path.display();
    let bad = |m: String| Error::Parse(format!("{name}: {m}"));
    let array = read_array(path)?;
    if array.shape.len() != 1 {
        return Err(bad(format!(
            "expected a 1-D array of offsets, found shape {}",
            shape_text(&array.shape)
        )));
    }
    let signed = match array.descr.as_str() {
        "<i8" => true,
        "<u8" => false,
        other => {
            return Err(bad(format!(
                "expected int64 or uint64 offsets, found '{other}'"
            )));
        }
    };
    if array.data.is_empty() && total > 0 {
        return Err(bad(format!(
            "no offsets (so no spline), but there are {total} {unit}"
        )));
    }
    let mut out = Vec::with_capacity(array.count() + 1);
    let mut prev = 0usize;
    for (i, c) in array.data.chunks_exact(8).enumerate() {
        let bytes: [u8; 8] = c.try_into().expect("8 bytes");
        let value = if signed {
            let v = i64::from_le_bytes(bytes);
            if v < 0 {
                return Err(bad(format!("offset {i} ({v}) is negative")));
            }
            v as u64
        } else {
            u64::from_le_bytes(bytes)
        };
        let past = |v: u64| bad(format!("offset {i} ({v}) is past the end ({total} {unit})"));
        let v = usize::try_from(value).map_err(|_| past(value))?;
        if i == 0 && v != 0 {
            return Err(bad(format!("offset 0 ({v}) is not 0")));
        }
        if i > 0 && strict && v <= prev {
            return Err(bad(format!(
                "offset {i} ({v}) is not greater than offset {} ({prev})",
                i - 1
            )));
        }
        if i > 0 && v < prev {
            return Err(bad(format!(
                "offset {i} ({v}) is less than offset {} ({prev})",
                i - 1
            )));
        }
        if v > total || (strict && v == total) {
            return Err(past(value));
        }
        out.push(v);
        prev = v;
    }
    out.push(total);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::End;
    use crate::io::Defaults;
    use crate::knots::Knots;

    /// Writes `bytes` to `name` in `dir`, returning the path.
    fn put(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        path
    }

    /// An array in the writer's format (version 1.0): header, then `data`.
    fn npy(descr: &str, shape: &[usize], data: &[u8]) -> Vec<u8> {
        let mut v = Vec::new();
        crate::io::npy::header(&mut v, descr, shape).unwrap();
        v.extend_from_slice(data);
        v
    }

    /// A version 2.0 file with the dict `dict` (padded) and `data`.
    fn npy_v2(dict: &str, data: &[u8]) -> Vec<u8> {
        let mut dict = dict.to_owned();
        while !(12 + dict.len() + 1).is_multiple_of(64) {
            dict.push(' ');
        }
        dict.push('\n');
        let mut v = b"\x93NUMPY\x02\x00".to_vec();
        v.extend_from_slice(&(dict.len() as u32).to_le_bytes());
        v.extend_from_slice(dict.as_bytes());
        v.extend_from_slice(data);
        v
    }

    fn f8(values: &[f64]) -> Vec<u8> {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    fn f4(values: &[f32]) -> Vec<u8> {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    fn u8s(values: &[u64]) -> Vec<u8> {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    fn i8s(values: &[i64]) -> Vec<u8> {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    fn err<T: std::fmt::Debug>(r: Result<T>) -> String {
        let e = r.unwrap_err();
        assert!(matches!(e, Error::Parse(_)), "not a parse error: {e:?}");
        let text = e.to_string();
        assert_eq!(text.lines().count(), 1, "{text}");
        text
    }

    #[test]
    fn round_trips_f8_and_f4_in_one_and_two_dimensions() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let values = [0.0, 1.5, -2.25, 3.0, 1e300, -0.0];
        let p = put(d, "a.npy", &npy("<f8", &[3, 2], &f8(&values)));
        assert_eq!(read_points(&p).unwrap(), (2, values.to_vec()));
        let p = put(d, "b.npy", &npy("<f8", &[6], &f8(&values)));
        assert_eq!(read_points(&p).unwrap(), (1, values.to_vec()));
        let small = [0.1f32, -7.0, 3.4e38, f32::MIN_POSITIVE];
        let widened: Vec<f64> = small.iter().map(|&v| f64::from(v)).collect();
        let p = put(d, "c.npy", &npy("<f4", &[1, 4], &f4(&small)));
        assert_eq!(read_points(&p).unwrap(), (4, widened.clone()));
        let p = put(d, "d.npy", &npy("<f4", &[4], &f4(&small)));
        assert_eq!(read_points(&p).unwrap(), (1, widened));
        let p = put(d, "e.npy", &npy("<f8", &[0, 3], &[]));
        assert_eq!(read_points(&p).unwrap(), (3, vec![]));
        let a = read_array(&put(
            d,
            "f.npy",
            &npy("|u1", &[2, 1, 3], &[1, 2, 3, 4, 5, 6]),
        ))
        .unwrap();
        assert_eq!(
            (a.descr.as_str(), &a.shape[..], a.count()),
            ("|u1", &[2, 1, 3][..], 6)
        );
        assert_eq!(a.data, [1, 2, 3, 4, 5, 6]);
    }

    #[test]
    fn reads_version_2_and_loose_headers() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let values = [1.0, 2.0, 3.0, 4.0];
        let p = put(
            d,
            "v2.npy",
            &npy_v2(
                "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), }",
                &f8(&values),
            ),
        );
        assert_eq!(read_points(&p).unwrap(), (2, values.to_vec()));
        // Other key order, double quotes, no trailing comma, Python 2 longs.
        let p = put(
            d,
            "loose.npy",
            &npy_v2(
                "{\"shape\": (4L,), \"fortran_order\": False, \"descr\": \"<f8\"}",
                &f8(&values),
            ),
        );
        assert_eq!(read_points(&p).unwrap(), (1, values.to_vec()));
    }

    #[test]
    fn refusals_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let put = |name: &str, bytes: &[u8]| put(d, name, bytes);
        let one = f8(&[1.0, 2.0]);
        let cases: Vec<(PathBuf, &str)> = vec![
            (
                put("i4.npy", &npy("<i4", &[2], &[0; 8])),
                "expected float32 or float64, found '<i4'",
            ),
            (
                put(
                    "fortran.npy",
                    &npy_v2(
                        "{'descr': '<f8', 'fortran_order': True, 'shape': (2,), }",
                        &one,
                    ),
                ),
                "fortran_order is True",
            ),
            (put("big.npy", &npy(">f8", &[2], &one)), "big-endian"),
            (put("short.npy", &npy("<f8", &[3], &one)), "truncated"),
            (
                put("long.npy", &npy("<f8", &[1], &one)),
                "longer than its header",
            ),
            (
                put("magic.npy", b"PK\x03\x04 not numpy"),
                "not an .npy file",
            ),
            (put("tiny.npy", b"\x93NUM"), "not an .npy file"),
            (
                put("v3.npy", b"\x93NUMPY\x03\x00\x00\x00\x00\x00"),
                "format version 3.0",
            ),
            (
                put("cut.npy", b"\x93NUMPY\x01\x00\x40\x00{'descr'"),
                "header is cut short",
            ),
            (
                put(
                    "nokey.npy",
                    &npy_v2("{'descr': '<f8', 'fortran_order': False}", &one),
                ),
                "no 'shape' key",
            ),
            (
                put(
                    "extra.npy",
                    &npy_v2(
                        "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), 'x': True}",
                        &one,
                    ),
                ),
                "unexpected key 'x'",
            ),
            (
                put(
                    "twice.npy",
                    &npy_v2(
                        "{'descr': '<f8', 'descr': '<f8', 'fortran_order': False, 'shape': (2,)}",
                        &one,
                    ),
                ),
                "given twice",
            ),
            (
                put(
                    "noparen.npy",
                    &npy_v2(
                        "{'descr': '<f8', 'fortran_order': False, 'shape': (2)}",
                        &one,
                    ),
                ),
                "1-tuple",
            ),
            (
                put(
                    "garbage.npy",
                    &npy_v2(
                        "{'descr': '<f8', 'fortran_order': False, 'shape': (2,)} x",
                        &one,
                    ),
                ),
                "after the dict",
            ),
            (
                put(
                    "struct.npy",
                    &npy_v2(
                        "{'descr': [('a', '<f8')], 'fortran_order': False, 'shape': (2,)}",
                        &one,
                    ),
                ),
                "structured",
            ),
            (
                put("str.npy", &npy("<U3", &[2], &[0; 24])),
                "unsupported dtype '<U3'",
            ),
            (
                put("3d.npy", &npy("<f8", &[1, 1, 2], &one)),
                "expected shape (points, dim) or (points,), found (1, 1, 2)",
            ),
            (
                put("dim5.npy", &npy("<f8", &[0, 5], &[])),
                "points have 5 coordinates",
            ),
            (
                put("dim0.npy", &npy("<f8", &[2, 0], &[])),
                "points have 0 coordinates",
            ),
            (
                put("huge.npy", &npy("<f8", &[usize::MAX / 2, 4], &[])),
                "too large",
            ),
        ];
        for (path, want) in cases {
            let text = err(read_points(&path));
            let name = path.display().to_string();
            assert!(text.starts_with(&format!("{name}: ")), "{text}");
            assert!(text.contains(want), "{name}: {text:?} lacks {want:?}");
        }
    }

    #[test]
    fn offsets_are_checked() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let p = put(d, "o.offsets.npy", &npy("<u8", &[3], &u8s(&[0, 2, 5])));
        assert_eq!(read_offsets(&p, 6).unwrap(), [0, 2, 5, 6]);
        let p = put(d, "s.offsets.npy", &npy("<i8", &[2], &i8s(&[0, 4])));
        assert_eq!(read_offsets(&p, 600).unwrap(), [0, 4, 600]);
        let p = put(d, "e.offsets.npy", &npy("<u8", &[0], &[]));
        assert_eq!(read_offsets(&p, 0).unwrap(), [0]);
        let cases: Vec<(Vec<u8>, usize, &str)> = vec![
            (
                npy("<u8", &[5], &u8s(&[0, 4, 12, 10, 20])),
                30,
                "offset 3 (10) is not greater than offset 2 (12)",
            ),
            (
                npy("<u8", &[2], &u8s(&[0, 0])),
                30,
                "offset 1 (0) is not greater than offset 0 (0)",
            ),
            (
                npy("<u8", &[5], &u8s(&[0, 1, 2, 3, 900])),
                600,
                "offset 4 (900) is past the end (600 points)",
            ),
            (
                npy("<u8", &[2], &u8s(&[0, 600])),
                600,
                "offset 1 (600) is past the end (600 points)",
            ),
            (
                npy("<u8", &[2], &u8s(&[0, u64::MAX])),
                600,
                "offset 1 (18446744073709551615) is past the end (600 points)",
            ),
            (
                npy("<i8", &[3], &i8s(&[0, -1, 3])),
                6,
                "offset 1 (-1) is negative",
            ),
            (npy("<u8", &[2], &u8s(&[1, 3])), 6, "offset 0 (1) is not 0"),
            (
                npy("<u8", &[0], &[]),
                6,
                "no offsets (so no spline), but there are 6 points",
            ),
            (
                npy("<u8", &[1], &u8s(&[0])),
                0,
                "offset 0 (0) is past the end (0 points)",
            ),
            (
                npy("<i4", &[2], &[0; 8]),
                6,
                "expected int64 or uint64 offsets, found '<i4'",
            ),
            (
                npy("<f8", &[2], &f8(&[0.0, 1.0])),
                6,
                "expected int64 or uint64 offsets, found '<f8'",
            ),
            (
                npy("<u8", &[1, 2], &u8s(&[0, 1])),
                6,
                "expected a 1-D array of offsets, found shape (1, 2)",
            ),
        ];
        for (bytes, total, want) in cases {
            let p = put(d, "in.offsets.npy", &bytes);
            let text = err(read_offsets(&p, total));
            let name = p.display().to_string();
            assert_eq!(text, format!("{name}: {want}"));
        }
    }

    #[test]
    fn batch_from_points_and_offsets() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let points = [0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 0.0, 1.0, 2.0, 2.0];
        let p = put(d, "in.npy", &npy("<f8", &[5, 2], &f8(&points)));
        put(d, "in.offsets.npy", &npy("<i8", &[2], &i8s(&[0, 3])));
        let defaults = Defaults {
            end: End::NotAKnot,
            knots: Knots::Chordal,
        };
        let b = read_batch(&p, &defaults).unwrap();
        assert_eq!((b.dim(), b.len(), b.total_points()), (2, 2, 5));
        assert_eq!(b.points(1), &points[6..]);
        assert_eq!(b.end(0), &End::NotAKnot);
        assert_ne!(b.knots(0), [0.0, 1.0, 2.0]);
        // A spline of one point: the batch names it.
        put(d, "in.offsets.npy", &npy("<u8", &[2], &u8s(&[0, 4])));
        let e = read_batch(&p, &defaults).unwrap_err().to_string();
        assert_eq!(e, "spline 1: not-a-knot needs at least 2 points, got 1");
        // No offsets file: named, with what it must hold.
        std::fs::remove_file(d.join("in.offsets.npy")).unwrap();
        let e = err(read_batch(&p, &defaults));
        let (name, sib) = (p.display(), d.join("in.offsets.npy"));
        assert!(
            e.starts_with(&format!(
                "{name}: its offsets file {} is missing",
                sib.display()
            )),
            "{e}"
        );
        assert!(e.contains("first point"), "{e}");
        // Zero splines.
        let p = put(d, "empty.npy", &npy("<f4", &[0, 3], &[]));
        put(d, "empty.offsets.npy", &npy("<u8", &[0], &[]));
        let b = read_batch(&p, &defaults).unwrap();
        assert_eq!((b.dim(), b.len()), (3, 0));
    }

    #[test]
    fn parameters_may_leave_a_spline_empty_but_not_be_nan_naming_the_spline() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let p = put(d, "at.npy", &npy("<f8", &[3], &f8(&[0.5, -1.0, 9.0])));
        put(d, "at.offsets.npy", &npy("<u8", &[4], &u8s(&[0, 0, 2, 3])));
        let (values, offsets) = read_parameters(&p).unwrap();
        assert_eq!(values, [0.5, -1.0, 9.0]);
        assert_eq!(offsets, [0, 0, 2, 3, 3]);
        let p = put(d, "f.npy", &npy("<f4", &[2], &f4(&[0.25, 1.0])));
        put(d, "f.offsets.npy", &npy("<i8", &[1], &i8s(&[0])));
        assert_eq!(read_parameters(&p).unwrap(), (vec![0.25, 1.0], vec![0, 2]));
        // Zero parameters for two splines.
        let p = put(d, "z.npy", &npy("<f8", &[0], &[]));
        put(d, "z.offsets.npy", &npy("<u8", &[2], &u8s(&[0, 0])));
        assert_eq!(read_parameters(&p).unwrap(), (vec![], vec![0, 0, 0]));

        let mut values = vec![0.0; 9];
        values[7] = f64::NAN;
        let p = put(d, "nan.npy", &npy("<f8", &[9], &f8(&values)));
        put(d, "nan.offsets.npy", &npy("<u8", &[2], &u8s(&[0, 5])));
        assert_eq!(
            crate::io::read_parameters(&p).unwrap_err().to_string(),
            format!("{}: spline 1: parameter 2 is not finite (NaN)", p.display())
        );
        let p = put(d, "two.npy", &npy("<f8", &[1, 2], &f8(&[0.0, 1.0])));
        assert!(err(read_parameters(&p)).contains("expected a 1-D array of parameters"));
        let p = put(d, "q.npy", &npy("<f8", &[3], &f8(&[0.0, 1.0, 2.0])));
        let o = put(d, "q.offsets.npy", &npy("<u8", &[3], &u8s(&[0, 2, 1])));
        assert_eq!(
            err(read_parameters(&p)),
            format!("{}: offset 2 (1) is less than offset 1 (2)", o.display())
        );
        put(d, "q.offsets.npy", &npy("<u8", &[2], &u8s(&[0, 4])));
        assert_eq!(
            err(read_parameters(&p)),
            format!(
                "{}: offset 1 (4) is past the end (3 parameters)",
                o.display()
            )
        );
        std::fs::remove_file(&o).unwrap();
        let e = err(read_parameters(&p));
        assert!(
            e.contains("q.offsets.npy is missing") && e.contains("first parameter"),
            "{e}"
        );
    }
}
