//! The 2-D walk of [`Local::place`] eight segments at a time, one segment a SIMD lane: the
//! same arithmetic, operation for operation, so the same parameters, and each sample's
//! point as the walk formed it. A walk's every try waits on the one before it (its step
//! comes from the last piece's bound), so one walk alone leaves the processor mostly
//! waiting; eight in lanes (two vectors of four, whose operations interleave), with no
//! branch on any piece's outcome, keep it busy. A lane whose segment ends takes the next
//! one. The arithmetic is written once, over the [`Vector`] trait: `wide`'s vectors on any
//! processor, and AVX registers where the processor has AVX2 (`lanes/avx.rs`, chosen at
//! run time).

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

use wide::{f32x8, f64x8};

#[cfg(target_arch = "x86_64")]
mod avx;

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
    if let Some(walk) = avx::walk() {
        return walk(segments, tolerance, buffers);
    }
    walk_portable(segments, tolerance, buffers)
}

/// [`walk`] in `wide`'s vectors, for any processor.
pub(super) fn walk_portable(
    segments: &[Local<2>],
    tolerance: f64,
    buffers: &mut Buffers,
) -> Vec<Walked> {
    walk_lanes::<f64x8>(segments, tolerance, buffers)
}

/// The walk in lanes of `V`.
#[inline(always)]
fn walk_lanes<V: Vector>(
    segments: &[Local<2>],
    tolerance: f64,
    buffers: &mut Buffers,
) -> Vec<Walked> {
    let tolerance = checked_against(tolerance);
    let scale = (1.0 / tolerance).min(1.0);
    let unit = tolerance * scale;
    let squared = V::splat(unit * unit);
    let Buffers {
        samples: buffers,
        lens,
    } = buffers;
    *lens = [0; LANES];
    let mut lanes = Lanes {
        segments,
        scale,
        unit,
        walked: vec![Walked::default(); segments.len()],
        state: State::<V>::default(),
        owner: [usize::MAX; LANES],
        began: [0; LANES],
        next: 0,
        live: 0,
    };
    for l in 0..LANES {
        lanes.take_next(l, &mut buffers[l], &mut lens[l], 0);
    }
    let mut round = 0;
    while lanes.live != 0 {
        // Every CHECK rounds: room in every buffer for what the next CHECK rounds may
        // write (a sample a round, and one for each walk begun), and the walks past
        // MAX_TRIES stopped unfinished, for `Local::place` to decide.
        if round % CHECK == 0 {
            for l in 0..LANES {
                let room = lens[l] + 2 * CHECK + 1;
                if buffers[l].len() < room {
                    buffers[l].resize(2 * room, [0.0; 3]);
                }
                if lanes.live & (1 << l) != 0 && round - lanes.began[l] >= MAX_TRIES {
                    lanes.walked[lanes.owner[l]].len = None;
                    lanes.take_next(l, &mut buffers[l], &mut lens[l], round);
                }
            }
        }
        let tried = lanes.state.try_pieces(squared);
        let (keep, ended) = (tried.keep, tried.ended & lanes.live);
        let (u, x, y) = (
            tried.u.to_array(),
            tried.point[0].to_array(),
            tried.point[1].to_array(),
        );
        // Every lane writes its try where its next sample goes, and keeps it where it
        // passed short of the end (a parked lane ends at once, so keeps nothing).
        for l in 0..LANES {
            buffers[l][lens[l]] = [u[l], x[l], y[l]];
            lens[l] += usize::from(keep & (1 << l) != 0);
        }
        round += 1;
        if ended == 0 {
            continue;
        }
        for l in 0..LANES {
            if ended & (1 << l) != 0 {
                // Past MAX_PER_SEGMENT samples or MAX_TRIES tries a walk is left to
                // `Local::place`, which refuses it or falls back as a walk alone does.
                let w = &mut lanes.walked[lanes.owner[l]];
                let placed = lens[l] - w.start;
                w.len = (placed <= MAX_PER_SEGMENT && round - lanes.began[l] <= MAX_TRIES)
                    .then_some(placed);
                lanes.take_next(l, &mut buffers[l], &mut lens[l], round);
            }
        }
    }
    lanes.walked
}

/// Rounds between checks of the lanes' room and tries.
const CHECK: usize = 64;

/// The walks in progress: which segment each lane walks, since which round, and the
/// records of all.
struct Lanes<'a, V> {
    segments: &'a [Local<2>],
    scale: f64,
    unit: f64,
    walked: Vec<Walked>,
    state: State<V>,
    owner: [usize; LANES],
    began: [usize; LANES],
    /// The next segment to walk.
    next: usize,
    /// A bit per lane walking.
    live: u32,
}

impl<V: Vector> Lanes<'_, V> {
    /// Lane `l` (its buffer and its length) takes the next segment in round `round`, or
    /// parks where none is left.
    fn take_next(&mut self, l: usize, buffer: &mut Vec<Sample>, len: &mut usize, round: usize) {
        if self.next < self.segments.len() {
            self.state
                .load(l, &self.segments[self.next], self.scale, self.unit);
            self.owner[l] = self.next;
            self.began[l] = round;
            self.walked[self.next] = begin(l, buffer, len);
            self.next += 1;
            self.live |= 1 << l;
        } else {
            self.owner[l] = usize::MAX;
            self.state.park(l);
            self.live &= !(1 << l);
        }
    }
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
struct State<V> {
    c1: [V; 2],
    c2: [V; 2],
    c3: [V; 2],
    u: V,
    point: [V; 2],
    d1: [V; 2],
    d2: [V; 2],
    d2_squared: V,
    step: V,
}

/// One round's outcome: each lane's tried parameter, and as bit masks the lanes whose
/// piece passed short of the segment's end (a sample) and those whose last piece passed.
struct Tried<V> {
    u: V,
    point: [V; 2],
    keep: u32,
    ended: u32,
}

fn set<V: Vector>(v: &mut V, l: usize, x: f64) {
    v.lanes_mut()[l] = x;
}

impl<V: Vector> State<V> {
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
    fn try_pieces(&mut self, squared: V) -> Tried<V> {
        let one = V::splat(1.0);
        let zero = V::splat(0.0);
        let u = self.step.ge(one - self.u).select(one, self.u + self.step);
        // Poly::ends(u).
        let point: [V; 2] =
            std::array::from_fn(|c| ((self.c3[c] * u + self.c2[c]) * u + self.c1[c]) * u);
        let d1: [V; 2] = std::array::from_fn(|c| {
            (V::splat(3.0) * self.c3[c] * u + V::splat(2.0) * self.c2[c]) * u + self.c1[c]
        });
        let d2: [V; 2] =
            std::array::from_fn(|c| V::splat(6.0) * self.c3[c] * u + V::splat(2.0) * self.c2[c]);
        let d2_squared = d2[0] * d2[0] + d2[1] * d2[1];
        // Poly::bound_ratio(a, b).
        let delta = u - self.u;
        let k = delta * delta;
        let d = [point[0] - self.point[0], point[1] - self.point[1]];
        let dd = d[0] * d[0] + d[1] * d[1];
        let dot = |v: [V; 2]| d[0] * v[0] + d[1] * v[1];
        let (ga, gb) = (dot(self.d2), dot(d2));
        let (qa, qb) = (dot(self.d1), dot(d1));
        let turns = qa.lt(zero)
            | qb.lt(zero)
            | (ga.lt(zero) & gb.gt(zero) & (V::splat(2.0) * qa * (gb - ga)).lt(delta * ga * ga));
        let use_full = dd.is_nan() | dd.le(zero) | turns;
        let cross = |v: [V; 2]| (v[0] * d[1] - v[1] * d[0]).abs();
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
        let passes = num.le(squared * den);
        self.step = delta * (num / (squared * den)).next_step();
        let at_end = u.eq(one);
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
fn spread<V: Vector>(la: V, lb: V) -> V {
    (la + lb) * V::splat(1.0 / 16.0) + (lb - la).abs() * V::splat(SPREAD)
}

/// Eight f64 lanes, and the operations the walk takes on them, each rounding as the scalar
/// operation does: `wide`'s vectors everywhere, AVX2's where the processor has it
/// (`avx.rs`). A comparison gives a mask of the same type (lanes all ones or all zeros).
trait Vector:
    Copy
    + Default
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + BitAnd<Output = Self>
    + BitOr<Output = Self>
    + Not<Output = Self>
{
    fn splat(v: f64) -> Self;
    fn lanes_mut(&mut self) -> &mut [f64; LANES];
    fn to_array(self) -> [f64; LANES];
    fn abs(self) -> Self;
    fn sqrt(self) -> Self;
    fn is_nan(self) -> Self;
    fn lt(self, o: Self) -> Self;
    fn gt(self, o: Self) -> Self;
    fn le(self, o: Self) -> Self;
    fn ge(self, o: Self) -> Self;
    fn eq(self, o: Self) -> Self;
    /// `a` in the lanes of the mask `self`, `b` in the others.
    fn select(self, a: Self, b: Self) -> Self;
    /// Bit `l` set where lane `l` of the mask is.
    fn to_bitmask(self) -> u32;
    fn any(self) -> bool {
        self.to_bitmask() != 0
    }
    /// [`next_step`](super::next_step) lane by lane: in f32, `AIM_ROOT / sqrt(sqrt(r))`,
    /// at least `SHRINK` (also where it is NaN), at most `GROWTH`.
    fn next_step(self) -> Self;
}

impl Vector for f64x8 {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        f64x8::splat(v)
    }
    #[inline(always)]
    fn lanes_mut(&mut self) -> &mut [f64; LANES] {
        self.as_mut_array()
    }
    #[inline(always)]
    fn to_array(self) -> [f64; LANES] {
        f64x8::to_array(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64x8::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64x8::sqrt(self)
    }
    #[inline(always)]
    fn is_nan(self) -> Self {
        f64x8::is_nan(self)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Self {
        self.simd_lt(o)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> Self {
        self.simd_gt(o)
    }
    #[inline(always)]
    fn le(self, o: Self) -> Self {
        self.simd_le(o)
    }
    #[inline(always)]
    fn ge(self, o: Self) -> Self {
        self.simd_ge(o)
    }
    #[inline(always)]
    fn eq(self, o: Self) -> Self {
        self.simd_eq(o)
    }
    #[inline(always)]
    fn select(self, a: Self, b: Self) -> Self {
        f64x8::select(self, a, b)
    }
    #[inline(always)]
    fn to_bitmask(self) -> u32 {
        f64x8::to_bitmask(self)
    }
    #[inline(always)]
    fn any(self) -> bool {
        f64x8::any(self)
    }
    #[inline(always)]
    fn next_step(self) -> Self {
        let r = f32x8::new(self.to_array().map(|r| r as f32));
        let factor = f32x8::splat(AIM_ROOT) / r.sqrt().sqrt();
        let (shrink, growth) = (f32x8::splat(SHRINK), f32x8::splat(GROWTH));
        let factor = factor.simd_ge(shrink).select(factor, shrink);
        let factor = factor.simd_ge(growth).select(growth, factor);
        f64x8::new(factor.to_array().map(f64::from))
    }
}
