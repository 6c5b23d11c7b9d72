//! NumPy `.npy` files (DESIGN §3, "Input" and "Output"): the header, read and written
//! here ([`header`] writes one; the reader parses one, format versions 1.0 and 2.0,
//! little-endian, C order); `read.rs`, the points of a batch with their offsets (and their
//! knots, where given), and the parameters of `--at PARAMS.npy`; `write.rs`, the samples,
//! a [`Sink`](crate::Sink) written chunk by chunk. Both use only this file.

mod read;
mod write;

use std::io::Write;

pub use read::{
    Array, read_array, read_batch, read_knots, read_offsets, read_parameters, read_points,
};
pub use write::{Writer, write_data, write_f32, write_f64, write_u64};

/// The magic string every `.npy` file starts with.
const MAGIC: &[u8; 6] = b"\x93NUMPY";

/// Writes the `.npy` header for an array of `descr` (`<f4`, `<u8`) and `shape`.
pub fn header(
    out: &mut (impl Write + ?Sized),
    descr: &str,
    shape: &[usize],
) -> std::io::Result<()> {
    let shape = shape_text(shape);
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    // Magic (6) + version (2) + length (2) + dict + newline, padded to a multiple of 64.
    let total = (10 + dict.len() + 1).div_ceil(64) * 64;
    dict.extend(std::iter::repeat_n(' ', total - 10 - dict.len() - 1));
    dict.push('\n');
    out.write_all(MAGIC)?;
    out.write_all(&[1, 0])?;
    out.write_all(&(dict.len() as u16).to_le_bytes())?;
    out.write_all(dict.as_bytes())
}

/// A shape as Python writes it: `(3, 2)`, `(5,)`, `()`.
fn shape_text(shape: &[usize]) -> String {
    match shape {
        [d] => format!("({d},)"),
        _ => {
            let dims: Vec<String> = shape.iter().map(usize::to_string).collect();
            format!("({})", dims.join(", "))
        }
    }
}

/// The size in bytes of one element of a little-endian (`<`) or byte-order-free (`|`)
/// numeric dtype (`b`, `i`, `u`, `f`, `c` kinds, with their byte count).
fn itemsize(descr: &str) -> Result<usize, String> {
    let mut chars = descr.chars();
    let order = chars.next();
    let kind = chars.next();
    let size = chars.as_str();
    match order {
        Some('<' | '|') => {}
        Some('>') => {
            return Err(format!(
                "big-endian data ('{descr}') is not supported; save it little-endian (arr.astype('<{}'))",
                descr.get(1..).unwrap_or("")
            ));
        }
        _ => return Err(format!("unsupported dtype '{descr}'")),
    }
    match (kind, size.parse::<usize>()) {
        (Some('b' | 'i' | 'u' | 'f' | 'c'), Ok(n @ (1 | 2 | 4 | 8 | 16)))
            if size.bytes().all(|b| b.is_ascii_digit()) =>
        {
            Ok(n)
        }
        _ => Err(format!("unsupported dtype '{descr}'")),
    }
}

/// What the header dict says.
#[derive(Debug)]
struct Header {
    descr: String,
    fortran_order: bool,
    shape: Vec<usize>,
}

/// A value of the header dict.
enum Value {
    Str(String),
    Bool(bool),
    Tuple(Vec<usize>),
}

/// Parses the header: a Python dict literal with exactly the keys `descr` (a string),
/// `fortran_order` (True or False) and `shape` (a tuple of integers), then white space.
fn parse_header(bytes: &[u8]) -> Result<Header, String> {
    let mut p = Parser { bytes, at: 0 };
    let (mut descr, mut fortran_order, mut shape) = (None, None, None);
    p.expect(b'{')?;
    loop {
        p.space();
        if p.eat(b'}') {
            break;
        }
        let key = p.string()?;
        p.space();
        p.expect(b':')?;
        p.space();
        let value = p.value()?;
        let slot_taken = match (key.as_str(), value) {
            ("descr", Value::Str(s)) => descr.replace(s).is_some(),
            ("fortran_order", Value::Bool(b)) => fortran_order.replace(b).is_some(),
            ("shape", Value::Tuple(t)) => shape.replace(t).is_some(),
            ("descr", _) => return Err("'descr' is not a string".into()),
            ("fortran_order", _) => return Err("'fortran_order' is not True or False".into()),
            ("shape", _) => return Err("'shape' is not a tuple of integers".into()),
            (other, _) => return Err(format!("unexpected key '{other}'")),
        };
        if slot_taken {
            return Err(format!("key '{key}' given twice"));
        }
        p.space();
        if p.eat(b'}') {
            break;
        }
        p.expect(b',')?;
    }
    if p.bytes[p.at..].iter().any(|b| !b.is_ascii_whitespace()) {
        return Err(format!("unexpected text after the dict at byte {}", p.at));
    }
    Ok(Header {
        descr: descr.ok_or("no 'descr' key")?,
        fortran_order: fortran_order.ok_or("no 'fortran_order' key")?,
        shape: shape.ok_or("no 'shape' key")?,
    })
}

/// A cursor over the header's bytes.
struct Parser<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<u8> {
        self.bytes.get(self.at).copied()
    }

    fn space(&mut self) {
        while self.peek().is_some_and(|b| b.is_ascii_whitespace()) {
            self.at += 1;
        }
    }

    fn eat(&mut self, b: u8) -> bool {
        let hit = self.peek() == Some(b);
        self.at += usize::from(hit);
        hit
    }

    fn expect(&mut self, b: u8) -> Result<(), String> {
        if self.eat(b) {
            return Ok(());
        }
        Err(match self.peek() {
            Some(found) => format!(
                "expected '{}' at byte {}, found {:?}",
                b as char, self.at, found as char
            ),
            None => format!(
                "expected '{}' at byte {}, found the end",
                b as char, self.at
            ),
        })
    }

    /// A quoted string without escapes.
    fn string(&mut self) -> Result<String, String> {
        let quote = match self.peek() {
            Some(q @ (b'\'' | b'"')) => q,
            _ => return Err(format!("expected a quoted string at byte {}", self.at)),
        };
        let start = self.at + 1;
        let len = self.bytes[start..]
            .iter()
            .position(|&b| b == quote)
            .ok_or("a string is not closed")?;
        let text = &self.bytes[start..start + len];
        if text.contains(&b'\\') || !text.is_ascii() {
            return Err(format!(
                "unsupported characters in a string at byte {start}"
            ));
        }
        self.at = start + len + 1;
        Ok(String::from_utf8_lossy(text).into_owned())
    }

    fn value(&mut self) -> Result<Value, String> {
        match self.peek() {
            Some(b'\'' | b'"') => self.string().map(Value::Str),
            Some(b'(') => self.tuple().map(Value::Tuple),
            Some(b'[') => Err("structured dtypes (descr as a list) are not supported".into()),
            _ => {
                for (word, value) in [("True", true), ("False", false)] {
                    if self.bytes[self.at..].starts_with(word.as_bytes()) {
                        self.at += word.len();
                        return Ok(Value::Bool(value));
                    }
                }
                Err(format!("unexpected value at byte {}", self.at))
            }
        }
    }

    /// `()`, `(5,)`, `(3, 2)`, `(3, 2,)`; Python 2's `3L` too. `(5)` is an integer in
    /// Python, not a tuple, and is refused.
    fn tuple(&mut self) -> Result<Vec<usize>, String> {
        self.expect(b'(')?;
        let mut dims = Vec::new();
        let mut comma_last = false;
        loop {
            self.space();
            if self.eat(b')') {
                break;
            }
            let start = self.at;
            while self.peek().is_some_and(|b| b.is_ascii_digit()) {
                self.at += 1;
            }
            let digits = std::str::from_utf8(&self.bytes[start..self.at]).expect("ASCII digits");
            let dim = digits
                .parse::<usize>()
                .map_err(|_| format!("expected a dimension at byte {start}"))?;
            self.eat(b'L');
            dims.push(dim);
            comma_last = false;
            self.space();
            if self.eat(b')') {
                break;
            }
            self.expect(b',')?;
            comma_last = true;
        }
        if dims.len() == 1 && !comma_last {
            return Err("'shape' (n) lacks the comma of a 1-tuple".into());
        }
        Ok(dims)
    }
}
