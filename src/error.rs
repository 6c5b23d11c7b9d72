//! The one error type of the library: bad input, files, and GPU faults.

use std::path::PathBuf;

/// Everything that can go wrong in `hermite`. Every message is one line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// One spline of the input is invalid; `spline` is its index in input order.
    #[error("spline {spline}: {problem}")]
    Spline {
        /// Index of the spline in the batch (input order).
        spline: usize,
        /// What is wrong with it.
        problem: Problem,
    },
    /// The input file could not be parsed (the message names the line, and column where known).
    #[error("{0}")]
    Parse(String),
    /// An argument or option has a value the library cannot use.
    #[error("{0}")]
    Invalid(String),
    /// The output would not fit in memory (or in the address space); refused before allocating.
    #[error("output too large: {what} needs {}", bytes_needed(*bytes))]
    TooLarge {
        /// What was being sized.
        what: String,
        /// How many bytes it would need (`u128::MAX`: more than can be counted).
        bytes: u128,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// No GPU adapter could be found (`--backend gpu`).
    #[error(
        "no GPU adapter found{0}; install a Vulkan driver (for a software one: apt-get install mesa-vulkan-drivers) or use --backend cpu"
    )]
    NoAdapter(String),
    /// The GPU reported an error (validation, out of memory, device lost, a wait past its
    /// bound). `message` is one line and already includes the source's own message.
    #[error("GPU: {message}")]
    Gpu {
        /// What failed, and why, on one line.
        message: String,
        /// wgpu's error, where there is one.
        #[source]
        source: Option<Box<dyn std::error::Error + Send + Sync>>,
    },
}

/// What is wrong with one spline (see [`Error::Spline`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Problem {
    /// Fewer points than the end condition needs.
    #[error("{end} needs at least {min} points, got {found}")]
    TooFewPoints {
        /// Points given.
        found: usize,
        /// Points needed.
        min: usize,
        /// The end condition that needs them.
        end: &'static str,
    },
    /// A point has a dimension other than the batch's, or outside 1 to 4.
    #[error("point {point} has {found} coordinates, expected {expected}")]
    Dimension {
        /// Index of the point.
        point: usize,
        /// Its coordinate count.
        found: usize,
        /// The batch's dimension (or "1 to 4").
        expected: String,
    },
    /// A NaN or infinite number.
    #[error("{what} {index} is not finite ({value})")]
    NotFinite {
        /// "point", "tangent", "knot", "start_tangent", "end_tangent".
        what: &'static str,
        /// Its index.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A value (or, after solving, a slope) too large for the f32 arithmetic of the
    /// evaluators: its samples would overflow.
    #[error("{what} {index} ({value:e}) is beyond the f32 range samples are computed in (|v| <= {limit:e})", limit = F32_LIMIT)]
    OutOfRange {
        /// "point", "tangent", "slope at point", ...
        what: &'static str,
        /// Its index.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// Explicit knots that do not increase strictly.
    #[error("knots not increasing: knot {index} ({value}) <= knot {prev} ({prev_value})", prev = index - 1)]
    KnotsNotIncreasing {
        /// Index of the knot that fails to increase.
        index: usize,
        /// Its value.
        value: f64,
        /// The value before it.
        prev_value: f64,
    },
    /// Two knots so close that the solve would lose all precision.
    #[error("knots {index} and {next} are too close ({gap:e} apart, span {span:e})", next = index + 1)]
    KnotsTooClose {
        /// Index of the first knot.
        index: usize,
        /// Their distance.
        gap: f64,
        /// The spline's whole knot span.
        span: f64,
    },
    /// Coincident consecutive points with chordal or centripetal knots.
    #[error("points {index} and {next} coincide, so {knots} knots are undefined")]
    ZeroChord {
        /// Index of the first point (for the closing chord of a periodic spline, the last point).
        index: usize,
        /// Index of the second (0 for the closing chord of a periodic spline).
        next: usize,
        /// "chordal" or "centripetal".
        knots: &'static str,
    },
    /// Wrong number of explicit knots.
    #[error("{found} knots given, expected {expected}")]
    KnotCount {
        /// Knots given.
        found: usize,
        /// Knots needed (points, or points + 1 for periodic).
        expected: usize,
    },
    /// Wrong number of explicit tangents.
    #[error("{found} tangents given for {expected} points")]
    TangentCount {
        /// Tangents given.
        found: usize,
        /// Points in the spline.
        expected: usize,
    },
    /// An `end` name the library does not know.
    #[error(
        "unknown end '{}' (expected natural, clamped, not-a-knot, periodic, catmull-rom, pchip, \
         akima, makima or a [START, END] pair)",
        clip(.0)
    )]
    UnknownEnd(String),
    /// A `knots` name the library does not know.
    #[error(
        "unknown knots '{}' (expected uniform, chordal, centripetal or an array)",
        clip(.0)
    )]
    UnknownKnots(String),
    /// Keys that cannot go together.
    #[error("{0}")]
    Conflict(String),
    /// A piecewise polynomial ([`crate::PPoly`]) or a question put to it that cannot be
    /// answered: wrong shapes, unsorted breakpoints.
    #[error("{0}")]
    Polynomial(String),
}

/// The largest magnitude a coordinate, slope or scaled slope may have: samples are
/// computed in f32, and sums of up to four such terms (and slopes times `1/h`) must not
/// overflow `f32::MAX`.
pub const F32_LIMIT: f64 = (f32::MAX / 64.0) as f64;

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An error about spline `spline`.
    pub fn spline(spline: usize, problem: Problem) -> Self {
        Error::Spline { spline, problem }
    }

    /// A GPU fault with no underlying wgpu error (a wait past its bound, say).
    pub fn gpu(message: impl Into<String>) -> Self {
        Error::Gpu {
            message: message.into(),
            source: None,
        }
    }

    /// A GPU fault while doing `what`, caused by wgpu's error `source` (kept as the source;
    /// its text, made one line, ends the message).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn gpu_from(
        what: impl std::fmt::Display,
        source: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        Error::Gpu {
            message: format!("{what}: {}", one_line(&source)),
            source: Some(Box::new(source)),
        }
    }

    /// A GPU fault while doing `what`, caused by wgpu's error `source`, whose text, made
    /// one line, ends the message. On wasm32 wgpu's errors are neither `Send` nor `Sync`,
    /// so their text is kept, not the error.
    #[cfg(target_arch = "wasm32")]
    pub fn gpu_from(what: impl std::fmt::Display, source: impl std::error::Error) -> Self {
        Error::Gpu {
            message: format!("{what}: {}", one_line(&source)),
            source: None,
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// One line, whatever the message looks like: wgpu's validation errors span several.
pub(crate) fn one_line(message: impl std::fmt::Display) -> String {
    message
        .to_string()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// Text from the input, cut to at most 24 characters so that the error stays one short line.
fn clip(text: &str) -> String {
    match text.char_indices().nth(24) {
        Some((at, _)) => format!("{}...", &text[..at]),
        None => text.to_owned(),
    }
}

/// `N bytes`, or, saturated, that the count is past counting.
fn bytes_needed(bytes: u128) -> String {
    if bytes == u128::MAX {
        "more bytes than can be counted".into()
    } else {
        format!("{bytes} bytes")
    }
}

/// A number in its shortest form that reads back the same: `0.25`, `1e-300` (not 300
/// decimal digits), `1e20`.
pub fn shortest(x: f64) -> String {
    let plain = x.to_string();
    let exponent = format!("{x:e}");
    if exponent.len() < plain.len() {
        exponent
    } else {
        plain
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn shortest_numbers() {
        for (x, text) in [
            (0.25, "0.25"),
            (1e-300, "1e-300"),
            (5e-324, "5e-324"),
            (1e20, "1e20"),
            (-3.5, "-3.5"),
            (f64::INFINITY, "inf"),
            (123456.0, "123456"),
        ] {
            assert_eq!(super::shortest(x), text);
            assert_eq!(super::shortest(x).parse::<f64>().ok(), Some(x));
        }
    }
}
