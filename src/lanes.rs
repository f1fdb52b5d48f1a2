//! SIMD lanes: the contact law is written once over [`Lanes`] and runs on one contact at
//! a time (`f64`) or on several ([`F2`]: two f64 lanes in one SSE2/AVX register, what the
//! particle stage uses; [`F4`] measured slower, its vectors spill registers).
//!
//! Every lane operation is the IEEE operation of `f64` (add, subtract, multiply, divide,
//! square root, comparisons, selections; no fused multiply–add), so a contact gives the
//! same bits whichever lane, and whichever width, evaluates it.

use crate::math::DVec3;
use std::ops::{Add, AddAssign, BitAnd, BitOr, Div, Mul, Neg, Not, Sub, SubAssign};

/// A floating-point value of one or more lanes.
pub trait Lanes: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self> {
    /// Per-lane truth values.
    type Mask: Copy + BitAnd<Output = Self::Mask> + BitOr<Output = Self::Mask> + Not<Output = Self::Mask>;
    /// Lanes in one value.
    const LANES: usize;
    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// √x per lane.
    fn sqrt(self) -> Self;
    /// |x| per lane.
    fn abs(self) -> Self;
    /// |x| with the sign of `sign`, per lane.
    fn copysign(self, sign: Self) -> Self;
    /// `self < o` per lane.
    fn lt(self, o: Self) -> Self::Mask;
    /// `self <= o` per lane.
    fn le(self, o: Self) -> Self::Mask;
    /// `self == o` per lane.
    fn eq(self, o: Self) -> Self::Mask;
    /// `a` where `m`, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// True when any lane of `m` is.
    fn any(m: Self::Mask) -> bool;
    /// Lane k set to `f(k)`.
    fn gather(f: impl Fn(usize) -> f64) -> Self;
    /// Lane `k`.
    fn lane(self, k: usize) -> f64;

    /// `self > o` per lane.
    #[inline(always)]
    fn gt(self, o: Self) -> Self::Mask {
        o.lt(self)
    }
    /// The larger of the two (`o` when they are equal or either is NaN).
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Self::select(self.gt(o), self, o)
    }
    /// The smaller of the two (`o` when they are equal or either is NaN).
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        Self::select(self.lt(o), self, o)
    }
    /// True per lane when finite (not NaN, not ±∞).
    #[inline(always)]
    fn is_finite(self) -> Self::Mask {
        self.abs().lt(Self::splat(f64::INFINITY))
    }
}

impl Lanes for f64 {
    type Mask = bool;
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        f64::copysign(self, sign)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn eq(self, o: Self) -> bool {
        self == o
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn gather(f: impl Fn(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
}

/// N f64 lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct F<const N: usize>(pub [f64; N]);

/// Two lanes: one SSE2 register.
pub type F2 = F<2>;
/// Four lanes: one AVX register.
pub type F4 = F<4>;

/// N lane masks (all bits set: true).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct M<const N: usize>(pub [u64; N]);

#[inline(always)]
fn map<const N: usize>(f: impl Fn(usize) -> f64) -> F<N> {
    F(std::array::from_fn(f))
}

#[inline(always)]
fn mask<const N: usize>(f: impl Fn(usize) -> bool) -> M<N> {
    M(std::array::from_fn(|k| if f(k) { u64::MAX } else { 0 }))
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const N: usize> $tr for F<N> {
            type Output = F<N>;
            #[inline(always)]
            fn $f(self, o: F<N>) -> F<N> {
                map(|k| self.0[k] $op o.0[k])
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl<const N: usize> Neg for F<N> {
    type Output = F<N>;
    #[inline(always)]
    fn neg(self) -> F<N> {
        map(|k| -self.0[k])
    }
}

macro_rules! mask_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const N: usize> $tr for M<N> {
            type Output = M<N>;
            #[inline(always)]
            fn $f(self, o: M<N>) -> M<N> {
                M(std::array::from_fn(|k| self.0[k] $op o.0[k]))
            }
        }
    };
}
mask_op!(BitAnd, bitand, &);
mask_op!(BitOr, bitor, |);

impl<const N: usize> Not for M<N> {
    type Output = M<N>;
    #[inline(always)]
    fn not(self) -> M<N> {
        M(std::array::from_fn(|k| !self.0[k]))
    }
}

impl<const N: usize> Lanes for F<N> {
    type Mask = M<N>;
    const LANES: usize = N;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        F([v; N])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        map(|k| self.0[k].sqrt())
    }
    #[inline(always)]
    fn abs(self) -> Self {
        map(|k| f64::from_bits(self.0[k].to_bits() & !(1 << 63)))
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        map(|k| f64::from_bits((self.0[k].to_bits() & !(1 << 63)) | (sign.0[k].to_bits() & (1 << 63))))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M<N> {
        mask(|k| self.0[k] < o.0[k])
    }
    #[inline(always)]
    fn le(self, o: Self) -> M<N> {
        mask(|k| self.0[k] <= o.0[k])
    }
    #[inline(always)]
    fn eq(self, o: Self) -> M<N> {
        mask(|k| self.0[k] == o.0[k])
    }
    #[inline(always)]
    fn select(m: M<N>, a: Self, b: Self) -> Self {
        map(|k| f64::from_bits((a.0[k].to_bits() & m.0[k]) | (b.0[k].to_bits() & !m.0[k])))
    }
    #[inline(always)]
    fn any(m: M<N>) -> bool {
        m.0.iter().fold(0, |a, &b| a | b) != 0
    }
    #[inline(always)]
    fn gather(f: impl Fn(usize) -> f64) -> Self {
        map(f)
    }
    #[inline(always)]
    fn lane(self, k: usize) -> f64 {
        self.0[k]
    }
}

/// A 3-vector of lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V3<T> {
    /// x component.
    pub x: T,
    /// y component.
    pub y: T,
    /// z component.
    pub z: T,
}

impl<T: Lanes> V3<T> {
    /// (x, y, z).
    #[inline(always)]
    pub fn new(x: T, y: T, z: T) -> Self {
        V3 { x, y, z }
    }
    /// The zero vector.
    #[inline(always)]
    pub fn zero() -> Self {
        let z = T::splat(0.0);
        V3 { x: z, y: z, z }
    }
    /// a·b.
    #[inline(always)]
    pub fn dot(self, o: Self) -> T {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// a × b.
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        V3 { x: self.y * o.z - self.z * o.y, y: self.z * o.x - self.x * o.z, z: self.x * o.y - self.y * o.x }
    }
    /// ‖a‖².
    #[inline(always)]
    pub fn length_squared(self) -> T {
        self.dot(self)
    }
    /// ‖a‖.
    #[inline(always)]
    pub fn length(self) -> T {
        self.length_squared().sqrt()
    }
    /// `a` where `m`, else `b`.
    #[inline(always)]
    pub fn select(m: T::Mask, a: Self, b: Self) -> Self {
        V3 { x: T::select(m, a.x, b.x), y: T::select(m, a.y, b.y), z: T::select(m, a.z, b.z) }
    }
    /// The part orthogonal to the unit vector `n`: v − (v·n) n.
    #[inline(always)]
    pub fn tangential(self, n: Self) -> Self {
        self - n * self.dot(n)
    }

    /// Rotated into the plane orthogonal to the unit vector `n`, keeping its length (step
    /// 1 of the tangential and rolling spring updates, `docs/physics.md` §3); zero when it lies
    /// along `n`.
    ///
    /// # Example
    /// ```
    /// use sypka::lanes::V3;
    /// let x = V3::new(3.0, 0.0, 4.0).rotated_into_plane(V3::new(0.0, 0.0, 1.0));
    /// assert!((x.length() - 5.0).abs() < 1e-12 && x.z == 0.0);
    /// ```
    #[inline(always)]
    pub fn rotated_into_plane(self, n: Self) -> Self {
        let len2 = self.length_squared();
        let c = self.dot(n);
        let t2 = len2 - c * c;
        let along_n = t2.le(T::splat(1e-30) * len2);
        Self::select(along_n, Self::zero(), self.tangential(n) * (len2 / t2).sqrt())
    }
}

impl<T: Lanes> Add for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V3 { x: self.x + o.x, y: self.y + o.y, z: self.z + o.z }
    }
}
impl<T: Lanes> Sub for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V3 { x: self.x - o.x, y: self.y - o.y, z: self.z - o.z }
    }
}
impl<T: Lanes> Mul<T> for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: T) -> Self {
        V3 { x: self.x * s, y: self.y * s, z: self.z * s }
    }
}
impl<T: Lanes> Div<T> for V3<T> {
    type Output = Self;
    /// Each component divided by `s`.
    #[inline(always)]
    fn div(self, s: T) -> Self {
        V3 { x: self.x / s, y: self.y / s, z: self.z / s }
    }
}
impl<T: Lanes> Neg for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        V3 { x: -self.x, y: -self.y, z: -self.z }
    }
}
impl<T: Lanes> AddAssign for V3<T> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl<T: Lanes> SubAssign for V3<T> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

impl From<DVec3> for V3<f64> {
    #[inline(always)]
    fn from(v: DVec3) -> Self {
        V3 { x: v.x, y: v.y, z: v.z }
    }
}
impl From<V3<f64>> for DVec3 {
    #[inline(always)]
    fn from(v: V3<f64>) -> Self {
        DVec3::new(v.x, v.y, v.z)
    }
}
impl From<[f64; 3]> for V3<f64> {
    #[inline(always)]
    fn from(v: [f64; 3]) -> Self {
        V3 { x: v[0], y: v[1], z: v[2] }
    }
}
impl V3<f64> {
    /// As an array.
    #[inline(always)]
    pub fn to_array(self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
}

impl<T: Lanes> V3<T> {
    /// Lane k set to `v[idx[k]]` (the first `T::LANES` are read).
    #[inline(always)]
    pub fn gather_from(v: &[DVec3], idx: &[usize; 4]) -> Self {
        V3 { x: T::gather(|k| v[idx[k]].x), y: T::gather(|k| v[idx[k]].y), z: T::gather(|k| v[idx[k]].z) }
    }
    /// Lane `k`.
    #[inline(always)]
    pub fn lane(self, k: usize) -> DVec3 {
        DVec3::new(self.x.lane(k), self.y.lane(k), self.z.lane(k))
    }
    /// Lane `k` as an array.
    #[inline(always)]
    pub fn lane_array(self, k: usize) -> [f64; 3] {
        [self.x.lane(k), self.y.lane(k), self.z.lane(k)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every lane operation gives the bits of the f64 operation, special values included.
    #[test]
    fn lanes_give_the_bits_of_f64() {
        let vals = [0.0, -0.0, 1.5, -2.25, 1e-310, 3.7e300, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 0.1];
        for &a in &vals {
            for &b in &vals {
                let (fa, fb): (F4, F4) = (F([a, b, a, 1.0]), F([b, a, 2.0, b]));
                let pairs = [(a, b), (b, a), (a, 2.0), (1.0, b)];
                for (k, &(x, y)) in pairs.iter().enumerate() {
                    let same = |l: F4, s: f64| assert_eq!(l.0[k].to_bits(), s.to_bits(), "{x} {y}");
                    same(fa + fb, x + y);
                    same(fa - fb, x - y);
                    same(fa * fb, x * y);
                    same(fa / fb, x / y);
                    same(fa.sqrt(), Lanes::sqrt(x));
                    same(fa.max(fb), Lanes::max(x, y));
                    same(fa.min(fb), Lanes::min(x, y));
                    same(fa.abs(), Lanes::abs(x));
                    same(fa.copysign(fb), Lanes::copysign(x, y));
                    same(F4::select(fa.lt(fb), fa, fb), f64::select(x < y, x, y));
                    assert_eq!(fa.le(fb).0[k] != 0, x <= y);
                    assert_eq!(fa.eq(fb).0[k] != 0, x == y);
                    assert_eq!(fa.is_finite().0[k] != 0, x.is_finite());
                }
            }
        }
    }
}
