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
    /// Machine epsilon, as an f64 (exact: a power of two).
    const EPSILON: f64;
    /// Not a number.
    const NAN: Self;
    /// Rounds an f64 to this type.
    fn of(x: f64) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// self · a + b, fused where the CPU can.
    fn mul_add(self, a: Self, b: Self) -> Self;
}

macro_rules! scalar {
    ($t:ident) => {
        impl Scalar for $t {
            const EPSILON: f64 = $t::EPSILON as f64;
            const NAN: $t = $t::NAN;
            #[inline(always)]
            fn of(x: f64) -> $t {
                x as $t
            }
            #[inline(always)]
            fn sqrt(self) -> $t {
                $t::sqrt(self)
            }
            #[inline(always)]
            fn mul_add(self, a: $t, b: $t) -> $t {
                $t::mul_add(self, a, b)
            }
        }
    };
}

scalar!(f32);
scalar!(f64);

/// W values of one variable, one per configuration ([`LANES`] unless a kernel picks its width).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pack<T, const W: usize = LANES>(pub [T; W]);

impl<T: Scalar, const W: usize> Default for Pack<T, W> {
    fn default() -> Self {
        Pack([T::default(); W])
    }
}

impl<T: Scalar, const W: usize> Pack<T, W> {
    /// Element-wise map.
    #[inline(always)]
    pub fn map(self, f: impl Fn(T) -> T) -> Self {
        Pack(self.0.map(f))
    }

    /// NaN in the lanes where `a ≤ b`, `self` elsewhere.
    #[inline(always)]
    pub fn nan_where_le(self, a: Self, b: Self) -> Self {
        let mut out = self;
        for l in 0..W {
            if a.0[l] <= b.0[l] {
                out.0[l] = T::NAN;
            }
        }
        out
    }
}

macro_rules! elementwise {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<T: Scalar, const W: usize> $trait for Pack<T, W> {
            type Output = Pack<T, W>;
            #[inline(always)]
            fn $method(self, rhs: Pack<T, W>) -> Pack<T, W> {
                let mut out = self;
                for l in 0..W {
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

impl<T: Scalar, const W: usize> Neg for Pack<T, W> {
    type Output = Pack<T, W>;
    #[inline(always)]
    fn neg(self) -> Pack<T, W> {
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

/// Lane by lane.
impl<T: Scalar, const W: usize> Real for Pack<T, W> {
    type Scalar = T;
    #[inline(always)]
    fn splat(x: T) -> Self {
        Pack([x; W])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(T::sqrt)
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        let mut out = self;
        for l in 0..W {
            out.0[l] = self.0[l].mul_add(a.0[l], b.0[l]);
        }
        out
    }
    #[inline(always)]
    fn select_gt(a: Self, b: Self, yes: Self, no: Self) -> Self {
        let mut out = no;
        for l in 0..W {
            if a.0[l] > b.0[l] {
                out.0[l] = yes.0[l];
            }
        }
        out
    }
}

/// A [`Real`] made of lanes a tile loop fills and reads one by one.
pub trait Lanes: Real {
    /// Configurations per value.
    const WIDTH: usize;
    /// Lane `i`.
    fn lane(&self, i: usize) -> Self::Scalar;
    /// Sets lane `i`.
    fn set_lane(&mut self, i: usize, x: Self::Scalar);
}

impl<T: Scalar, const W: usize> Lanes for Pack<T, W> {
    const WIDTH: usize = W;
    #[inline(always)]
    fn lane(&self, i: usize) -> T {
        self.0[i]
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, x: T) {
        self.0[i] = x;
    }
}

/// The pack the spatial kernel runs on for a precision: 16 lanes in both (64 bytes of f32, 128
/// of f64). `drmap bench`'s spatial shapes chose the width: 8 and 32 lanes of f32 ran slower
/// than 16, and 8 lanes of f64 slower than 16 (the kernel's long dependency chains, Newton's
/// iterations among them, need independent lanes in flight more than registers).
pub trait Wide: Scalar {
    /// The pack (its default is 0).
    type Pack: Lanes<Scalar = Self> + Default;
}

impl Wide for f32 {
    type Pack = Pack<f32, 16>;
}

impl Wide for f64 {
    type Pack = Pack<f64, 16>;
}

macro_rules! real_scalar {
    ($t:ty) => {
        /// One configuration at a time.
        impl Real for $t {
            type Scalar = $t;
            #[inline(always)]
            fn splat(x: $t) -> $t {
                x
            }
            #[inline(always)]
            fn sqrt(self) -> $t {
                <$t>::sqrt(self)
            }
            #[inline(always)]
            fn mul_add(self, a: $t, b: $t) -> $t {
                <$t>::mul_add(self, a, b)
            }
            #[inline(always)]
            fn select_gt(a: $t, b: $t, yes: $t, no: $t) -> $t {
                if a > b { yes } else { no }
            }
        }
    };
}

real_scalar!(f32);
real_scalar!(f64);
