//! A pack of [`LANES`] configurations evaluated in lock-step: plain arrays with element-wise
//! operators, which the compiler turns into SIMD instructions. This is how the CPU twin runs the
//! shader's per-invocation code on many configurations at once.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Configurations per pack.
pub const LANES: usize = 8;

/// f32 or f64: the arithmetic the kernels are generic over.
pub trait Scalar:
    Copy
    + Send
    + Sync
    + Default
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + bytemuck::Pod
    + 'static
{
    /// Machine epsilon.
    const EPSILON: Self;
    /// Not a number.
    const NAN: Self;
    /// Rounds an f64 to this type.
    fn of(x: f64) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// self · a + b, fused where the CPU can.
    fn mul_add(self, a: Self, b: Self) -> Self;
}

impl Scalar for f32 {
    const EPSILON: f32 = f32::EPSILON;
    const NAN: f32 = f32::NAN;
    #[inline(always)]
    fn of(x: f64) -> f32 {
        x as f32
    }
    #[inline(always)]
    fn sqrt(self) -> f32 {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn mul_add(self, a: f32, b: f32) -> f32 {
        f32::mul_add(self, a, b)
    }
}

impl Scalar for f64 {
    const EPSILON: f64 = f64::EPSILON;
    const NAN: f64 = f64::NAN;
    #[inline(always)]
    fn of(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn mul_add(self, a: f64, b: f64) -> f64 {
        f64::mul_add(self, a, b)
    }
}

/// [`LANES`] values of one variable, one per configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pack<T>(pub [T; LANES]);

impl<T: Scalar> Default for Pack<T> {
    fn default() -> Self {
        Pack([T::default(); LANES])
    }
}

impl<T: Scalar> Pack<T> {
    /// Every lane `x`.
    #[inline(always)]
    pub fn splat(x: T) -> Self {
        Pack([x; LANES])
    }

    /// Element-wise map.
    #[inline(always)]
    pub fn map(self, f: impl Fn(T) -> T) -> Self {
        Pack(self.0.map(f))
    }

    /// Element-wise square root.
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        self.map(T::sqrt)
    }

    /// Element-wise self · a + b.
    #[inline(always)]
    pub fn mul_add(self, a: Self, b: Self) -> Self {
        let mut out = self;
        for l in 0..LANES {
            out.0[l] = self.0[l].mul_add(a.0[l], b.0[l]);
        }
        out
    }

    /// NaN in the lanes where `a ≤ b`, `self` elsewhere.
    #[inline(always)]
    pub fn nan_where_le(self, a: Self, b: Self) -> Self {
        let mut out = self;
        for l in 0..LANES {
            if a.0[l] <= b.0[l] {
                out.0[l] = T::NAN;
            }
        }
        out
    }
}

macro_rules! elementwise {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<T: Scalar> $trait for Pack<T> {
            type Output = Pack<T>;
            #[inline(always)]
            fn $method(self, rhs: Pack<T>) -> Pack<T> {
                let mut out = self;
                for l in 0..LANES {
                    out.0[l] = self.0[l] $op rhs.0[l];
                }
                out
            }
        }
    };
}

elementwise!(Add, add, +);
elementwise!(Sub, sub, -);
elementwise!(Mul, mul, *);
elementwise!(Div, div, /);

impl<T: Scalar> Neg for Pack<T> {
    type Output = Pack<T>;
    #[inline(always)]
    fn neg(self) -> Pack<T> {
        self.map(|x| -x)
    }
}

/// The number a closed-form kernel computes with: a [`Pack`] of f32 or f64 lanes on the map
/// engines, or any other type with the same arithmetic (a dual number carries derivatives
/// through the same code). Comparisons look at values only.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The type of the kernel's constants (f32 or f64).
    type Scalar: Scalar;
    /// A constant.
    fn splat(x: Self::Scalar) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// self · a + b, fused where the CPU can.
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// `yes` where a > b, `no` elsewhere (lane by lane; NaN compares false).
    fn select_gt(a: Self, b: Self, yes: Self, no: Self) -> Self;
}

impl<T: Scalar> Real for Pack<T> {
    type Scalar = T;
    #[inline(always)]
    fn splat(x: T) -> Self {
        Pack::splat(x)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Pack::sqrt(self)
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        Pack::mul_add(self, a, b)
    }
    #[inline(always)]
    fn select_gt(a: Self, b: Self, yes: Self, no: Self) -> Self {
        let mut out = no;
        for l in 0..LANES {
            if a.0[l] > b.0[l] {
                out.0[l] = yes.0[l];
            }
        }
        out
    }
}
