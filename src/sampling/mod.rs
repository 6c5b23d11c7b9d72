//! How a batch is sampled ([`Sampling`], [`Derivatives`], [`Extrapolate`]) and where each
//! sample lands ([`Layout`]): the description every evaluator produces and every consumer
//! checks. The files, each using only those before it: `parameters.rs` (the caller's
//! [`Parameters`]) ← `tolerance.rs` (the placement within a tolerance and the bound it
//! proves; the f64 twin of `shaders/place.wgsl`) ← this file (the rules) ← `layout.rs`.

mod layout;
mod parameters;
pub mod tolerance;

use std::sync::Arc;

use crate::error::{Error, Result};

pub use layout::{Layout, segment_of};
pub use parameters::Parameters;
pub use tolerance::Placement;

/// Where along each spline the samples are taken (DESIGN.md §3, "Sampling"). Each rule
/// gives a [`Layout`] that records what it chose.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Sampling {
    /// `S` samples per segment at `u = j / S` (`j = 0..S`), then each spline's final knot:
    /// a spline of `m` segments gives `m·S + 1` samples.
    PerSegment(u32),
    /// The caller's knot parameters, per spline, in their order; outside a spline's knot
    /// range `extrapolate` decides (periodic splines always wrap).
    At {
        /// The parameters of every spline.
        parameters: Arc<Parameters>,
        /// What happens outside the knots.
        extrapolate: Extrapolate,
    },
    /// As many samples per segment as keep the polyline through a spline's samples within
    /// this distance (points' units) of the curve, placed by curvature (see
    /// [`tolerance`]); the final knot ends each spline.
    Tolerance(f64),
}

/// What a parameter outside an open spline's knot range gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Extrapolate {
    /// The end cubic continues (SciPy's `extrapolate=True`).
    #[default]
    Extend,
    /// The spline at its nearest end (value and derivatives there).
    Clamp,
    /// NaN, for values and derivatives alike.
    Nan,
}

impl Extrapolate {
    /// `extend`, `clamp` or `nan`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "extend" => Some(Extrapolate::Extend),
            "clamp" => Some(Extrapolate::Clamp),
            "nan" => Some(Extrapolate::Nan),
            _ => None,
        }
    }

    /// Where parameter `t` of a spline with knots `x` is evaluated: wrapped into the
    /// knot range for a closed spline, clamped to it for `Clamp`, `None` outside it for
    /// `Nan`, and `t` itself otherwise.
    pub fn place(self, x: &[f64], closed: bool, t: f64) -> Option<f64> {
        let (first, last) = (x[0], x[x.len() - 1]);
        if closed {
            return Some(first + (t - first).rem_euclid(last - first));
        }
        match self {
            Extrapolate::Extend => Some(t),
            Extrapolate::Clamp => Some(t.clamp(first, last)),
            Extrapolate::Nan => (first..=last).contains(&t).then_some(t),
        }
    }
}

impl Sampling {
    /// `S` samples per segment.
    pub fn per_segment(samples: u32) -> Self {
        Sampling::PerSegment(samples)
    }

    /// At the caller's parameters.
    pub fn at(parameters: Parameters, extrapolate: Extrapolate) -> Self {
        Sampling::At {
            parameters: Arc::new(parameters),
            extrapolate,
        }
    }

    /// Refuses a sampling that cannot produce samples (`S = 0`).
    pub fn validate(&self) -> Result<()> {
        match *self {
            Sampling::PerSegment(0) => Err(Error::Invalid(
                "samples per segment must be at least 1".into(),
            )),
            Sampling::PerSegment(_) | Sampling::At { .. } => Ok(()),
            Sampling::Tolerance(t) => tolerance::validate(t),
        }
    }
}

impl std::fmt::Display for Sampling {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Sampling::PerSegment(s) => write!(f, "{s} samples per segment"),
            Sampling::At { parameters, .. } => {
                write!(f, "{} given parameters", parameters.values().len())
            }
            Sampling::Tolerance(t) => write!(f, "tolerance {}", crate::error::shortest(*t)),
        }
    }
}

/// Which derivatives each sample carries besides its position.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Derivatives {
    /// Positions only.
    #[default]
    None,
    /// Positions and first derivatives with respect to the knot parameter.
    First,
    /// Positions, first and second derivatives.
    Second,
}

impl Derivatives {
    /// Whether first derivatives are included.
    pub fn first(self) -> bool {
        matches!(self, Derivatives::First | Derivatives::Second)
    }

    /// Whether second derivatives are included.
    pub fn second(self) -> bool {
        self == Derivatives::Second
    }

    /// The highest order included: 0, 1 or 2.
    pub fn order(self) -> u32 {
        match self {
            Derivatives::None => 0,
            Derivatives::First => 1,
            Derivatives::Second => 2,
        }
    }

    /// Arrays per evaluation: positions and one per order of derivatives.
    pub fn arrays(self) -> usize {
        1 + self.order() as usize
    }

    /// The derivatives up to `order` (0, 1 or 2).
    pub fn from_order(order: u32) -> Option<Self> {
        match order {
            0 => Some(Derivatives::None),
            1 => Some(Derivatives::First),
            2 => Some(Derivatives::Second),
            _ => None,
        }
    }

    /// `First` when `yes`, else `None`.
    pub fn from_flag(yes: bool) -> Self {
        if yes {
            Derivatives::First
        } else {
            Derivatives::None
        }
    }
}
