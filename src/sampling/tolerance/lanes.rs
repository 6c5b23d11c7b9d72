//! The 2-D walk of [`Local::place`] eight segments at a time, one segment a SIMD lane: the
//! same arithmetic, operation for operation, so the same parameters, and each sample's
//! point as the walk formed it. A walk's every try waits on the one before it (its step
//! comes from the last piece's bound), so one walk alone leaves the processor mostly
//! waiting; eight in lanes (two vectors of four, whose operations interleave), with no
//! branch on any piece's outcome, keep it busy. A lane whose segment ends takes the next
//! one. Where the processor has AVX2 the walk is compiled for it (chosen at run time).

use wide::{f32x8, f64x8};

use super::{
    AIM_ROOT, GROWTH, Local, MAX_PER_SEGMENT, MAX_TRIES, Poly, SHRINK, SPREAD, checked_against,
    first_step,
};

/// Segments walked side by side.
const LANES: usize = 8;

/// A sample a walk placed: its local parameter `u` and its point `(c(u) - p0) scale`
/// (`Poly`'s).
pub(super) type Sample = [f64; 3];

/// What one segment's walk left: in lane `lane`'s buffer from `start`, `len` samples,
/// or `None` where the walk stopped unfinished ([`MAX_PER_SEGMENT`] samples or
/// [`MAX_TRIES`] tries), for [`Local::place`] to decide.
#[derive(Clone, Copy, Default)]
pub(super) struct Walked {
    pub lane: usize,
    pub start: usize,
    pub len: Option<usize>,
}

/// Each lane's samples, kept from one walk to the next so that a thread's walks reuse
/// their memory: a buffer never shrinks, and only its first `lens[l]` samples are the last
/// walk's.
#[derive(Default)]
pub(super) struct Buffers {
    samples: [Vec<Sample>; LANES],
    lens: [usize; LANES],
}

impl Buffers {
    /// The samples of a walk that finished, from its first (at `u = 0`).
    pub fn placed(&self, w: &Walked) -> Option<&[Sample]> {
        w.len
            .map(|len| &self.samples[w.lane][w.start..w.start + len])
    }
}

/// The walks of `segments` within `tolerance`: each segment's record, pointing into
/// `buffers`.
pub(super) fn walk(segments: &[Local<2>], tolerance: f64, buffers: &mut Buffers) -> Vec<Walked> {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        #[allow(unsafe_code)]
        // SAFETY: the CPU has AVX2, the one feature `walk_avx2` is compiled for.
        return unsafe { walk_avx2(segments, tolerance, buffers) };
    }
    walk_lanes(segments, tolerance, buffers)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn walk_avx2(segments: &[Local<2>], tolerance: f64, buffers: &mut Buffers) -> Vec<Walked> {
    walk_lanes(segments, tolerance, buffers)
}

#[inline(always)]
fn walk_lanes(segments: &[Local<2>], tolerance: f64, buffers: &mut Buffers) -> Vec<Walked> {
    let tolerance = checked_against(tolerance);
    let scale = (1.0 / tolerance).min(1.0);
    let unit = tolerance * scale;
    let squared = f64x8::splat(unit * unit);
    let mut walked = vec![Walked::default(); segments.len()];
    let Buffers {
        samples: buffers,
        lens,
    } = buffers;
    *lens = [0; LANES];
    let mut state = State::default();
    // Per lane: its segment, where that segment's parameters start, its tries.
    let mut owner = [usize::MAX; LANES];
    let mut tried = [0usize; LANES];
    let mut next = 0;
    let mut live = 0;
    for l in 0..LANES {
        if next < segments.len() {
            state.load(l, &segments[next], scale, unit);
            owner[l] = next;
            walked[next] = begin(l, &mut buffers[l], &mut lens[l]);
            next += 1;
            live += 1;
        }
    }
    'rounds: while live > 0 {
        let tried_now = state.try_pieces(squared);
        let (keep, ended) = (tried_now.keep, tried_now.ended);
        let (u, x, y) = (
            tried_now.u.to_array(),
            tried_now.point[0].to_array(),
            tried_now.point[1].to_array(),
        );
        for l in 0..LANES {
            if owner[l] == usize::MAX {
                continue;
            }
            let buffer = &mut buffers[l];
            if lens[l] == buffer.len() {
                buffer.resize(2 * lens[l] + 64, [0.0; 3]);
            }
            buffer[lens[l]] = [u[l], x[l], y[l]];
            lens[l] += usize::from(keep & (1 << l) != 0);
            tried[l] += 1;
            let w = &mut walked[owner[l]];
            let placed = lens[l] - w.start;
            let done = ended & (1 << l) != 0;
            if placed > MAX_PER_SEGMENT {
                // Refused: by `Local::place` when it walks this one again, which ends
                // the task; the other lanes' segments, unfinished, are walked there too.
                break 'rounds;
            }
            if done || tried[l] >= MAX_TRIES {
                w.len = done.then_some(placed);
                tried[l] = 0;
                if next < segments.len() {
                    state.load(l, &segments[next], scale, unit);
                    owner[l] = next;
                    walked[next] = begin(l, buffer, &mut lens[l]);
                    next += 1;
                } else {
                    owner[l] = usize::MAX;
                    state.park(l);
                    live -= 1;
                }
            }
        }
    }
    walked
}

/// A segment's record as its walk begins in lane `l`, its first parameter 0 written.
fn begin(l: usize, buffer: &mut Vec<Sample>, len: &mut usize) -> Walked {
    if *len == buffer.len() {
        buffer.resize(2 * *len + 64, [0.0; 3]);
    }
    buffer[*len] = [0.0; 3];
    *len += 1;
    Walked {
        lane: l,
        start: *len - 1,
        len: None,
    }
}

/// Eight segments in the power basis (`Poly`) and each one's last sample (`Ends`), lane by
/// lane.
#[derive(Default)]
struct State {
    c1: [f64x8; 2],
    c2: [f64x8; 2],
    c3: [f64x8; 2],
    u: f64x8,
    point: [f64x8; 2],
    d1: [f64x8; 2],
    d2: [f64x8; 2],
    d2_squared: f64x8,
    step: f64x8,
}

/// One round's outcome: each lane's tried parameter, and as bit masks the lanes whose
/// piece passed short of the segment's end (a sample) and those whose last piece passed.
struct Tried {
    u: f64x8,
    point: [f64x8; 2],
    keep: u32,
    ended: u32,
}

fn set(v: &mut f64x8, l: usize, x: f64) {
    v.as_mut_array()[l] = x;
}

impl State {
    /// Lane `l` at the start of `segment`.
    fn load(&mut self, l: usize, segment: &Local<2>, scale: f64, unit: f64) {
        let poly = Poly::of(segment, scale);
        let a = poly.ends(0.0);
        for c in 0..2 {
            set(&mut self.c1[c], l, poly.c1[c]);
            set(&mut self.c2[c], l, poly.c2[c]);
            set(&mut self.c3[c], l, poly.c3[c]);
            set(&mut self.point[c], l, a.point[c]);
            set(&mut self.d1[c], l, a.d1[c]);
            set(&mut self.d2[c], l, a.d2[c]);
        }
        set(&mut self.u, l, a.u);
        set(&mut self.d2_squared, l, a.d2_squared);
        set(&mut self.step, l, first_step(poly.normal(&a), unit));
    }

    /// Lane `l` idle: a straight segment that ends at once (its results unused).
    fn park(&mut self, l: usize) {
        for c in 0..2 {
            for v in [&mut self.c1[c], &mut self.c2[c], &mut self.c3[c]] {
                set(v, l, 0.0);
            }
        }
        set(&mut self.step, l, 1.0);
    }

    /// One piece tried in every lane: [`Local::place`]'s try, and its
    /// `Poly::bound_ratio` for dim 2, each operation as there.
    #[inline(always)]
    fn try_pieces(&mut self, squared: f64x8) -> Tried {
        let one = f64x8::splat(1.0);
        let zero = f64x8::splat(0.0);
        let u = self
            .step
            .simd_ge(one - self.u)
            .select(one, self.u + self.step);
        // Poly::ends(u).
        let point: [f64x8; 2] =
            std::array::from_fn(|c| ((self.c3[c] * u + self.c2[c]) * u + self.c1[c]) * u);
        let d1: [f64x8; 2] = std::array::from_fn(|c| {
            (f64x8::splat(3.0) * self.c3[c] * u + f64x8::splat(2.0) * self.c2[c]) * u + self.c1[c]
        });
        let d2: [f64x8; 2] = std::array::from_fn(|c| {
            f64x8::splat(6.0) * self.c3[c] * u + f64x8::splat(2.0) * self.c2[c]
        });
        let d2_squared = d2[0] * d2[0] + d2[1] * d2[1];
        // Poly::bound_ratio(a, b).
        let delta = u - self.u;
        let k = delta * delta;
        let d = [point[0] - self.point[0], point[1] - self.point[1]];
        let dd = d[0] * d[0] + d[1] * d[1];
        let dot = |v: [f64x8; 2]| d[0] * v[0] + d[1] * v[1];
        let (ga, gb) = (dot(self.d2), dot(d2));
        let (qa, qb) = (dot(self.d1), dot(d1));
        let turns = qa.simd_lt(zero)
            | qb.simd_lt(zero)
            | (ga.simd_lt(zero)
                & gb.simd_gt(zero)
                & (f64x8::splat(2.0) * qa * (gb - ga)).simd_lt(delta * ga * ga));
        let use_full = dd.is_nan() | dd.simd_le(zero) | turns;
        let cross = |v: [f64x8; 2]| (v[0] * d[1] - v[1] * d[0]).abs();
        let normal = k * spread(cross(self.d2), cross(d2));
        let normal = normal * normal;
        let (num, den) = if use_full.any() {
            let full = k * spread(self.d2_squared.sqrt(), d2_squared.sqrt());
            (
                use_full.select(full * full, normal),
                use_full.select(one, dd),
            )
        } else {
            (normal, dd)
        };
        let passes = num.simd_le(squared * den);
        // next_step(num / (squared den)).
        let ratio = (num / (squared * den)).to_array().map(|r| r as f32);
        let factor = f32x8::splat(AIM_ROOT) / f32x8::new(ratio).sqrt().sqrt();
        let (shrink, growth) = (f32x8::splat(SHRINK), f32x8::splat(GROWTH));
        let factor = factor.simd_ge(shrink).select(factor, shrink);
        let factor = factor.simd_ge(growth).select(growth, factor);
        self.step = delta * f64x8::new(factor.to_array().map(f64::from));
        let at_end = u.simd_eq(one);
        let keep = passes & !at_end;
        let ended = (passes & at_end).to_bitmask();
        self.u = keep.select(u, self.u);
        self.d2_squared = keep.select(d2_squared, self.d2_squared);
        for c in 0..2 {
            self.point[c] = keep.select(point[c], self.point[c]);
            self.d1[c] = keep.select(d1[c], self.d1[c]);
            self.d2[c] = keep.select(d2[c], self.d2[c]);
        }
        Tried {
            u,
            point,
            keep: keep.to_bitmask(),
            ended,
        }
    }
}

/// `spread` of tolerance.rs, lane by lane.
#[inline(always)]
fn spread(la: f64x8, lb: f64x8) -> f64x8 {
    (la + lb) * f64x8::splat(1.0 / 16.0) + (lb - la).abs() * f64x8::splat(SPREAD)
}
