//! Piecewise polynomials of any degree in SciPy's `PPoly` layout (DESIGN.md §1, §6): the
//! calculus of the Python package's `PPoly` and of [`Curves`]' integrals, antiderivatives
//! and roots, in f64.
//!
//! A [`PPoly`] of order `k` (degree `k - 1`) on `m` intervals holds `columns` polynomials
//! per interval: coefficient `j` (highest power first) of interval `i`, column `col` at
//! `c[(j * m + i) * columns + col]`, in the local variable `t - x[i]`. The breakpoints `x`
//! increase or decrease (not strictly: an interval may be a point). Evaluation, interval
//! search, extrapolation, integrals, antiderivatives (continuity fixed interval after
//! interval) and real roots (a sign change across a breakpoint counted as one, an
//! identically zero interval reported as its start followed by NaN) follow SciPy's
//! `_ppoly` module; the roots of a degree above 2 are bracketed between the roots of its
//! derivative and refined by safeguarded Newton steps instead of a companion matrix's
//! eigenvalues. Work over many points or columns runs on rayon's threads.

use rayon::prelude::*;

use crate::curves::Curves;
use crate::error::{Error, Problem, Result};

/// A piecewise polynomial: `order` coefficients per interval and column (see the module).
#[derive(Debug, Clone, PartialEq)]
pub struct PPoly {
    c: Vec<f64>,
    x: Vec<f64>,
    order: usize,
    columns: usize,
}

/// Real roots of many polynomials, ragged: column `j`'s at `values[offsets[j]..offsets[j + 1]]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Roots {
    /// All roots, column after column, each column's in increasing order of interval.
    pub values: Vec<f64>,
    /// `columns + 1` offsets into `values`.
    pub offsets: Vec<usize>,
}

impl Roots {
    /// Column `j`'s roots.
    pub fn of(&self, j: usize) -> &[f64] {
        &self.values[self.offsets[j]..self.offsets[j + 1]]
    }

    fn from_columns(columns: Vec<Vec<f64>>) -> Roots {
        let mut offsets = Vec::with_capacity(columns.len() + 1);
        offsets.push(0);
        let mut values = Vec::with_capacity(columns.iter().map(Vec::len).sum());
        for r in columns {
            values.extend_from_slice(&r);
            offsets.push(values.len());
        }
        Roots { values, offsets }
    }
}

fn bad(message: String) -> Error {
    Error::Invalid(format!("piecewise polynomial: {message}"))
}

/// `x!/(x-n)!` as f64: the factor the `n`-th derivative puts before `s^(x-n)`.
fn falling(x: usize, n: usize) -> f64 {
    (0..n).fold(1.0, |f, i| f * (x - i) as f64)
}

/// Evaluates the polynomial `c` (highest power first, `c.len()` coefficients) or its
/// `nu`-th derivative (`nu > 0`) or antiderivative (`nu < 0`, zero constants) at `s`,
/// as SciPy's `evaluate_poly1`.
pub fn poly(c: &[f64], s: f64, nu: i32) -> f64 {
    let k = c.len();
    if k == 0 {
        return 0.0;
    }
    if nu >= 0 {
        let nu = nu as usize;
        if nu >= k {
            return 0.0;
        }
        // Horner on the differentiated coefficients (from the leading one, so that an
        // infinite `s` gives the infinity SciPy's sum of powers gives).
        let d = |j: usize| c[j] * falling(k - 1 - j, nu);
        (1..k - nu).fold(d(0), |r, j| r * s + d(j))
    } else {
        let nu = (-nu) as usize;
        let a = |j: usize| c[j] / falling(k - 1 - j + nu, nu);
        (1..k).fold(a(0), |r, j| r * s + a(j)) * s.powi(nu as i32)
    }
}

impl PPoly {
    /// A piecewise polynomial from SciPy's layout: `c` of `order * (x.len() - 1) * columns`
    /// values. Refused: no interval, order 0, a `c` of the wrong length, breakpoints that
    /// are NaN or neither non-decreasing nor non-increasing.
    pub fn new(c: Vec<f64>, x: Vec<f64>, order: usize, columns: usize) -> Result<PPoly> {
        if x.len() < 2 {
            return Err(bad(format!(
                "at least 2 breakpoints are needed, got {}",
                x.len()
            )));
        }
        if order == 0 {
            return Err(bad("polynomial must be at least of order 0".into()));
        }
        let m = x.len() - 1;
        let expected = order.checked_mul(m).and_then(|v| v.checked_mul(columns));
        if expected != Some(c.len()) {
            return Err(bad(format!(
                "{} coefficients, expected {order} x {m} x {columns}",
                c.len()
            )));
        }
        let up = x.windows(2).all(|w| w[1] >= w[0]);
        let down = x.windows(2).all(|w| w[1] <= w[0]);
        if !(up || down) {
            return Err(bad("`x` must be strictly increasing or decreasing.".into()));
        }
        Ok(PPoly {
            c,
            x,
            order,
            columns,
        })
    }

    /// The coefficients, SciPy's layout.
    pub fn coefficients(&self) -> &[f64] {
        &self.c
    }

    /// The breakpoints.
    pub fn breakpoints(&self) -> &[f64] {
        &self.x
    }

    /// Coefficients per polynomial (the degree plus one).
    pub fn order(&self) -> usize {
        self.order
    }

    /// Polynomials per interval.
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// Intervals.
    pub fn intervals(&self) -> usize {
        self.x.len() - 1
    }

    fn ascending(&self) -> bool {
        self.x[self.x.len() - 1] >= self.x[0]
    }

    /// Interval `i`'s coefficients of column `col`, highest power first.
    fn local(&self, i: usize, col: usize, into: &mut Vec<f64>) {
        let (m, n) = (self.intervals(), self.columns);
        into.clear();
        into.extend((0..self.order).map(|j| self.c[(j * m + i) * n + col]));
    }

    /// The interval of `t` as SciPy's `find_interval`: `x[i] <= t < x[i + 1]` (mirrored for
    /// decreasing breakpoints), the last interval closed at its far end; outside, the
    /// first or last interval with `extrapolate`, else (and for NaN) None.
    pub fn interval(&self, t: f64, extrapolate: bool) -> Option<usize> {
        let x = &self.x;
        let m = x.len() - 1;
        let (lo, hi) = if self.ascending() {
            (x[0], x[m])
        } else {
            (x[m], x[0])
        };
        if t.is_nan() {
            return None;
        }
        // Where t lies in the direction the breakpoints run: below the start, past the end.
        let before = if self.ascending() { t < lo } else { t > hi };
        let after = if self.ascending() { t > hi } else { t < lo };
        if before {
            return extrapolate.then_some(0);
        }
        if after {
            return extrapolate.then_some(m - 1);
        }
        if t == x[m] {
            return Some(m - 1);
        }
        // The last i with x[i] <= t (mirrored), among 0..m.
        let i = if self.ascending() {
            x[..m].partition_point(|&v| v <= t)
        } else {
            x[..m].partition_point(|&v| v >= t)
        };
        Some(i.saturating_sub(1).min(m - 1))
    }

    /// The `nu`-th derivative (`nu >= 0`) at every `t` into `out` (`t.len() * columns`,
    /// row after row); NaN where [`PPoly::interval`] gives none.
    pub fn eval(&self, t: &[f64], nu: usize, extrapolate: bool, out: &mut [f64]) -> Result<()> {
        let n = self.columns;
        if out.len() != t.len() * n {
            return Err(bad(format!(
                "out holds {} values, expected {} x {n}",
                out.len(),
                t.len()
            )));
        }
        if n == 0 {
            return Ok(());
        }
        out.par_chunks_mut(n)
            .zip(t.par_iter())
            .with_min_len(256)
            .for_each_init(Vec::new, |local, (row, &t)| {
                let Some(i) = self.interval(t, extrapolate) else {
                    row.fill(f64::NAN);
                    return;
                };
                let s = t - self.x[i];
                for (col, v) in row.iter_mut().enumerate() {
                    self.local(i, col, local);
                    *v = poly(local, s, nu as i32);
                }
            });
        Ok(())
    }

    /// The `nu`-th derivative as a new piecewise polynomial on the same breakpoints (SciPy's
    /// `derivative`: order `max(order - nu, 1)`).
    pub fn derivative(&self, nu: usize) -> PPoly {
        let (m, n, k) = (self.intervals(), self.columns, self.order);
        if nu == 0 {
            return self.clone();
        }
        let k2 = k.saturating_sub(nu).max(1);
        let mut c = vec![0.0; k2 * m * n];
        if nu < k {
            for j in 0..k2 {
                let f = falling(k - 1 - j, nu);
                let (src, dst) = (&self.c[j * m * n..][..m * n], &mut c[j * m * n..][..m * n]);
                for (d, s) in dst.iter_mut().zip(src) {
                    *d = s * f;
                }
            }
        }
        PPoly {
            c,
            x: self.x.clone(),
            order: k2,
            columns: n,
        }
    }

    /// The `nu`-th antiderivative as a new piecewise polynomial (SciPy's
    /// `antiderivative`): zero at `x[0]` and continuous, with its first `nu - 1`
    /// derivatives, across every breakpoint.
    pub fn antiderivative(&self, nu: usize) -> PPoly {
        if nu == 0 {
            return self.clone();
        }
        let (m, n, k) = (self.intervals(), self.columns, self.order);
        let k2 = k + nu;
        let mut c = vec![0.0; k2 * m * n];
        for j in 0..k {
            let f = falling(k - 1 - j + nu, nu);
            let (src, dst) = (&self.c[j * m * n..][..m * n], &mut c[j * m * n..][..m * n]);
            for (d, s) in dst.iter_mut().zip(src) {
                *d = s / f;
            }
        }
        let mut p = PPoly {
            c,
            x: self.x.clone(),
            order: k2,
            columns: n,
        };
        p.fix_continuity(nu - 1);
        p
    }

    /// Sets the lowest `order + 1` coefficients of every interval after the first so that
    /// derivatives `0..=order` are continuous at its start (SciPy's `fix_continuity`).
    fn fix_continuity(&mut self, order: usize) {
        let (m, n, k) = (self.intervals(), self.columns, self.order);
        if n == 0 {
            return;
        }
        // Column by column (each column's intervals depend on the previous ones).
        let mut cols: Vec<Vec<f64>> = (0..n)
            .into_par_iter()
            .map(|col| {
                let mut a: Vec<f64> = (0..k * m).map(|r| self.c[r * n + col]).collect();
                let mut local = vec![0.0; k];
                for ip in 1..m {
                    let s = self.x[ip] - self.x[ip - 1];
                    for dx in (0..=order).rev() {
                        for (j, v) in local.iter_mut().enumerate() {
                            *v = a[j * m + ip - 1];
                        }
                        let mut res = poly(&local, s, dx as i32);
                        for kp in 0..dx {
                            res /= (kp + 1) as f64;
                        }
                        a[(k - dx - 1) * m + ip] = res;
                    }
                }
                a
            })
            .collect();
        for (col, a) in cols.iter_mut().enumerate() {
            for (r, v) in a.iter().enumerate() {
                self.c[r * n + col] = *v;
            }
        }
    }

    /// The definite integral from `a` to `b` of every column into `out` (`columns`
    /// values), as SciPy's `integrate`: `b < a` gives the negated integral; outside the
    /// breakpoints the end polynomials continue with `extrapolate`, else NaN.
    pub fn integrate(&self, a: f64, b: f64, extrapolate: bool, out: &mut [f64]) -> Result<()> {
        self.check_columns(out)?;
        let (a, b, sign) = if b < a { (b, a, -1.0) } else { (a, b, 1.0) };
        let (Some(ia), Some(ib)) = (self.interval(a, extrapolate), self.interval(b, extrapolate))
        else {
            out.fill(f64::NAN);
            return Ok(());
        };
        let (first, last) = (ia.min(ib), ia.max(ib));
        let mut local = Vec::new();
        for (col, v) in out.iter_mut().enumerate() {
            let mut total = 0.0;
            for i in first..=last {
                let (x0, x1) = (self.x[i], self.x[i + 1]);
                // The part of [a, b] in interval i (the end intervals unbounded outward).
                let (lo, hi) = (x0.min(x1), x0.max(x1));
                let from = if i == ia { a } else { lo.max(a) };
                let to = if i == ib { b } else { hi.min(b) };
                self.local(i, col, &mut local);
                total += poly(&local, to - x0, -1) - poly(&local, from - x0, -1);
            }
            *v = sign * total;
        }
        Ok(())
    }

    /// [`PPoly::integrate`] with the polynomial repeated with the period of its breakpoints
    /// (SciPy's `extrapolate='periodic'`).
    pub fn integrate_periodic(&self, a: f64, b: f64, out: &mut [f64]) -> Result<()> {
        self.check_columns(out)?;
        let (a, b, sign) = if b < a { (b, a, -1.0) } else { (a, b, 1.0) };
        let (xs, xe) = (self.x[0], self.x[self.x.len() - 1]);
        let period = xe - xs;
        let interval = b - a;
        let n_periods = (interval / period).floor();
        let left = interval - n_periods * period;
        let n = self.columns;
        let mut part = vec![0.0; n];
        out.fill(0.0);
        if n_periods > 0.0 {
            self.integrate(xs, xe, false, &mut part)?;
            for (o, p) in out.iter_mut().zip(&part) {
                *o = p * n_periods;
            }
        }
        let a = xs + (a - xs).rem_euclid(period);
        let b = a + left;
        if b <= xe {
            self.integrate(a, b, false, &mut part)?;
            out.iter_mut().zip(&part).for_each(|(o, p)| *o += p);
        } else {
            self.integrate(a, xe, false, &mut part)?;
            out.iter_mut().zip(&part).for_each(|(o, p)| *o += p);
            self.integrate(xs, xs + left + a - xe, false, &mut part)?;
            out.iter_mut().zip(&part).for_each(|(o, p)| *o += p);
        }
        out.iter_mut().for_each(|o| *o *= sign);
        Ok(())
    }

    fn check_columns(&self, out: &[f64]) -> Result<()> {
        if out.len() != self.columns {
            return Err(bad(format!(
                "out holds {} values for {} columns",
                out.len(),
                self.columns
            )));
        }
        Ok(())
    }

    /// The real solutions of `p(t) = y` of every column (SciPy's `solve`): with
    /// `discontinuity`, a breakpoint across which `p - y` changes sign counts; with
    /// `extrapolate`, roots of the end polynomials beyond the breakpoints count. An
    /// interval where `p = y` identically gives its start followed by NaN.
    pub fn solve(&self, y: f64, discontinuity: bool, extrapolate: bool) -> Roots {
        let columns: Vec<Vec<f64>> = (0..self.columns)
            .into_par_iter()
            .map(|col| self.solve_column(col, y, discontinuity, extrapolate))
            .collect();
        Roots::from_columns(columns)
    }

    fn solve_column(&self, col: usize, y: f64, discontinuity: bool, extrapolate: bool) -> Vec<f64> {
        let m = self.intervals();
        let ascending = self.ascending();
        let mut roots = Vec::new();
        let mut last = f64::NAN;
        let mut local = Vec::new();
        let mut previous = Vec::new();
        let mut found = Vec::new();
        for i in 0..m {
            self.local(i, col, &mut local);
            let k = local.len();
            local[k - 1] -= y;
            if i > 0 && discontinuity {
                let va = poly(&previous, self.x[i] - self.x[i - 1], 0);
                let vb = local[k - 1];
                if (va < 0.0 && vb > 0.0) || (va > 0.0 && vb < 0.0) {
                    // A sign change across the breakpoint.
                    if self.x[i] != last {
                        last = self.x[i];
                        roots.push(last);
                    }
                }
            }
            std::mem::swap(&mut previous, &mut local);
            let local = &previous;
            if local.iter().all(|&v| v == 0.0) {
                if self.x[i] == self.x[i + 1] {
                    if self.x[i] != last {
                        last = self.x[i];
                        roots.push(last);
                    }
                } else {
                    roots.push(self.x[i]);
                    roots.push(f64::NAN);
                    last = f64::NAN;
                }
                continue;
            }
            found.clear();
            real_roots(local, &mut found);
            for &r in &found {
                let mut s = r;
                // One Newton step, as SciPy refines the eigenvalues.
                let (f, df) = (poly(local, s, 0), poly(local, s, 1));
                if df != 0.0 {
                    let dx = f / df;
                    if dx.abs() < s.abs() {
                        s -= dx;
                    }
                }
                let t = s + self.x[i];
                let (x0, x1) = (self.x[i], self.x[i + 1]);
                let inside = if i == 0 && extrapolate && m > 1 {
                    if ascending { t <= x1 } else { t >= x1 }
                } else if i == m - 1 && extrapolate && m > 1 {
                    if ascending { t >= x0 } else { t <= x0 }
                } else if m == 1 && extrapolate {
                    true
                } else if ascending {
                    x0 <= t && t <= x1
                } else {
                    x1 <= t && t <= x0
                };
                if inside && t != last {
                    last = t;
                    roots.push(t);
                }
            }
        }
        roots
    }
}

/// The sign of `p(s)` where `p(s)` is not finite (|s| so large that the leading term rules).
fn sign_at(c: &[f64], s: f64) -> f64 {
    let v = poly(c, s, 0);
    if v.is_finite() {
        return v;
    }
    let degree = c.len() - 1;
    let lead = c[0].signum();
    if s < 0.0 && degree % 2 == 1 {
        -lead
    } else {
        lead
    }
}

/// The real roots of the polynomial `c` (highest power first, not identically zero),
/// increasing, into `out`: closed forms up to degree 2 (SciPy's), above that each root
/// bracketed between consecutive roots of the derivative (or Cauchy's bound) and refined.
/// A root where the polynomial touches zero without changing sign is found only where the
/// derivative's root is an exact zero of the polynomial.
pub fn real_roots(c: &[f64], out: &mut Vec<f64>) {
    let Some(first) = c.iter().position(|&v| v != 0.0) else {
        return;
    };
    let c = &c[first..];
    let degree = c.len() - 1;
    match degree {
        0 => {}
        1 => out.push(-c[1] / c[0]),
        2 => {
            let (a0, a1, a2) = (c[0], c[1], c[2]);
            let d = a1 * a1 - 4.0 * a0 * a2;
            if d < 0.0 {
                return;
            }
            let d = d.sqrt();
            let (r0, r1) = if d == 0.0 {
                (-a1 / (2.0 * a0), -a1 / (2.0 * a0))
            } else if a1 < 0.0 {
                ((2.0 * a2) / (-a1 + d), (-a1 + d) / (2.0 * a0))
            } else {
                ((-a1 - d) / (2.0 * a0), (2.0 * a2) / (-a1 - d))
            };
            // In SciPy's order (not sorted), as its closed form gives them.
            out.push(r0);
            out.push(r1);
        }
        _ => {
            let bound = 1.0 + c[1..].iter().fold(0.0f64, |b, v| b.max((v / c[0]).abs()));
            let dc: Vec<f64> = c[..degree]
                .iter()
                .enumerate()
                .map(|(j, v)| v * (degree - j) as f64)
                .collect();
            let mut critical = Vec::new();
            real_roots(&dc, &mut critical);
            critical.sort_by(f64::total_cmp);
            let mut ends = Vec::with_capacity(critical.len() + 2);
            ends.push(-bound);
            ends.extend(critical.into_iter().filter(|v| v.abs() < bound));
            ends.push(bound);
            let start = out.len();
            for w in ends.windows(2) {
                let (l, r) = (w[0], w[1]);
                let (fl, fr) = (sign_at(c, l), sign_at(c, r));
                if fl == 0.0 {
                    out.push(l);
                } else if fl * fr < 0.0 {
                    out.push(refine(c, l, r, fl));
                }
            }
            if sign_at(c, bound) == 0.0 {
                out.push(bound);
            }
            out[start..].sort_by(f64::total_cmp);
        }
    }
}

/// The root of `c` in `[l, r]`, where `c` changes sign (`fl` its value at `l`): Newton steps
/// kept inside the bracket, bisection where they leave it, until the bracket stops shrinking.
fn refine(c: &[f64], mut l: f64, mut r: f64, fl: f64) -> f64 {
    let rising = fl < 0.0;
    let mut s = 0.5 * (l + r);
    for _ in 0..400 {
        let f = sign_at(c, s);
        if f == 0.0 {
            return s;
        }
        if (f < 0.0) == rising {
            l = s;
        } else {
            r = s;
        }
        let df = poly(c, s, 1);
        let newton = s - f / df;
        let next = if df != 0.0 && newton.is_finite() && newton > l && newton < r {
            newton
        } else {
            0.5 * (l + r)
        };
        if next == s || next <= l || next >= r {
            let mid = 0.5 * (l + r);
            if mid <= l || mid >= r {
                return s;
            }
            s = mid;
            continue;
        }
        s = next;
    }
    s
}

impl Curves {
    /// Spline `s` as a piecewise cubic in SciPy's layout: its knots as breakpoints and
    /// its `dim` coordinates as columns.
    pub fn ppoly(&self, s: usize) -> PPoly {
        let (x, p, m) = (self.knots(s), self.points(s), self.slopes(s));
        let d = self.dim();
        let intervals = x.len() - 1;
        let mut c = vec![0.0; 4 * intervals * d];
        for i in 0..intervals {
            let h = x[i + 1] - x[i];
            for k in 0..d {
                let (y0, y1, m0, m1) = (
                    p[i * d + k],
                    p[(i + 1) * d + k],
                    m[i * d + k],
                    m[(i + 1) * d + k],
                );
                let delta = (y1 - y0) / h;
                let at = |j: usize| (j * intervals + i) * d + k;
                c[at(0)] = (m0 + m1 - 2.0 * delta) / (h * h);
                c[at(1)] = (3.0 * delta - 2.0 * m0 - m1) / h;
                c[at(2)] = m0;
                c[at(3)] = y0;
            }
        }
        PPoly {
            c,
            x: x.to_vec(),
            order: 4,
            columns: d,
        }
    }

    /// The integral of spline `s`'s coordinates over the knot parameter from `a` to `b`
    /// (`dim` values; the end cubics continue beyond the knots).
    pub fn integrate(&self, s: usize, a: f64, b: f64) -> Result<Vec<f64>> {
        self.check_spline(s)?;
        let mut out = vec![0.0; self.dim()];
        self.ppoly(s).integrate(a, b, true, &mut out)?;
        Ok(out)
    }

    /// Spline `s`'s antiderivative over the knot parameter (zero at its first knot), a
    /// piecewise quartic.
    pub fn antiderivative(&self, s: usize) -> Result<PPoly> {
        self.check_spline(s)?;
        Ok(self.ppoly(s).antiderivative(1))
    }

    /// The knot parameters at which spline `s`'s coordinate `dim` equals `value`, within
    /// its knots, increasing (a segment lying on `value` gives its start then NaN).
    pub fn roots(&self, s: usize, value: f64, dim: usize) -> Result<Vec<f64>> {
        self.check_spline(s)?;
        if dim >= self.dim() {
            return Err(Error::Invalid(format!(
                "coordinate {dim}: the curves have {} coordinates",
                self.dim()
            )));
        }
        Ok(self.ppoly(s).solve(value, true, false).of(dim).to_vec())
    }

    fn check_spline(&self, s: usize) -> Result<()> {
        if s >= self.len() {
            return Err(Error::Invalid(format!(
                "spline {s}: there are {} splines",
                self.len()
            )));
        }
        Ok(())
    }
}

/// An error of [`PPoly::new`] (or a call) as one naming batch entry `b`.
pub fn entry(b: usize, e: Error) -> Error {
    match e {
        Error::Invalid(message) => Error::spline(b, Problem::Polynomial(message)),
        other => other,
    }
}
