//! Second-order forward-mode differentiation in `N` variables: a value carried with its exact
//! gradient and Hessian. Used for small energies of a few vectors (the crease fold angle) whose
//! hand-derived Hessians would be long and error-prone; the result is exact, not a finite
//! difference.
//!
//! For `f = g ∘ h`: `∇f = g' ∇h`, `∇²f = g' ∇²h + g'' ∇h ∇hᵀ`; products
//! `∇(ab) = a ∇b + b ∇a`, `∇²(ab) = a ∇²b + b ∇²a + ∇a ∇bᵀ + ∇b ∇aᵀ`.

use std::ops::{Add, Mul, Neg, Sub};

/// A scalar with its gradient and Hessian with respect to `N` independent variables.
#[derive(Clone, Copy, Debug)]
pub struct HyperDual<const N: usize> {
    pub value: f64,
    pub gradient: [f64; N],
    pub hessian: [[f64; N]; N],
}

impl<const N: usize> HyperDual<N> {
    /// A constant (zero derivatives).
    pub fn constant(value: f64) -> Self {
        HyperDual {
            value,
            gradient: [0.0; N],
            hessian: [[0.0; N]; N],
        }
    }

    /// The independent variable number `index` at `value`.
    pub fn variable(index: usize, value: f64) -> Self {
        let mut v = Self::constant(value);
        v.gradient[index] = 1.0;
        v
    }

    /// `g(self)` given `g`, `g'` and `g''` at `self.value` (chain rule).
    pub fn chain(&self, g: f64, dg: f64, ddg: f64) -> Self {
        let mut out = Self::constant(g);
        for i in 0..N {
            out.gradient[i] = dg * self.gradient[i];
            for j in 0..N {
                out.hessian[i][j] =
                    dg * self.hessian[i][j] + ddg * self.gradient[i] * self.gradient[j];
            }
        }
        out
    }

    pub fn sqrt(&self) -> Self {
        let s = self.value.sqrt();
        self.chain(s, 0.5 / s, -0.25 / (s * self.value))
    }

    pub fn recip(&self) -> Self {
        let r = 1.0 / self.value;
        self.chain(r, -r * r, 2.0 * r * r * r)
    }

    pub fn scale(&self, s: f64) -> Self {
        let mut out = *self;
        out.value *= s;
        for i in 0..N {
            out.gradient[i] *= s;
            for j in 0..N {
                out.hessian[i][j] *= s;
            }
        }
        out
    }
}

impl<const N: usize> Add for HyperDual<N> {
    type Output = Self;
    fn add(mut self, o: Self) -> Self {
        self.value += o.value;
        for i in 0..N {
            self.gradient[i] += o.gradient[i];
            for j in 0..N {
                self.hessian[i][j] += o.hessian[i][j];
            }
        }
        self
    }
}

impl<const N: usize> Sub for HyperDual<N> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        self + (-o)
    }
}

impl<const N: usize> Neg for HyperDual<N> {
    type Output = Self;
    fn neg(self) -> Self {
        self.scale(-1.0)
    }
}

impl<const N: usize> Mul for HyperDual<N> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let mut out = Self::constant(self.value * o.value);
        for i in 0..N {
            out.gradient[i] = self.value * o.gradient[i] + o.value * self.gradient[i];
            for j in 0..N {
                out.hessian[i][j] = self.value * o.hessian[i][j]
                    + o.value * self.hessian[i][j]
                    + self.gradient[i] * o.gradient[j]
                    + o.gradient[i] * self.gradient[j];
            }
        }
        out
    }
}

/// A 3-vector of hyper-dual numbers.
pub type DualVec3<const N: usize> = [HyperDual<N>; 3];

pub fn dual_dot<const N: usize>(a: &DualVec3<N>, b: &DualVec3<N>) -> HyperDual<N> {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn dual_cross<const N: usize>(a: &DualVec3<N>, b: &DualVec3<N>) -> DualVec3<N> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `a / |a|`.
pub fn dual_normalize<const N: usize>(a: &DualVec3<N>) -> DualVec3<N> {
    let inv = dual_dot(a, a).sqrt().recip();
    [a[0] * inv, a[1] * inv, a[2] * inv]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// f(x, y) = sqrt(x^2 + x y) / y: gradient and Hessian against closed forms.
    #[test]
    fn derivatives_of_a_composite_function_are_exact() {
        let (x0, y0) = (1.3, 0.7);
        let x = HyperDual::<2>::variable(0, x0);
        let y = HyperDual::<2>::variable(1, y0);
        let f = (x * x + x * y).sqrt() * y.recip();
        let s = (x0 * x0 + x0 * y0).sqrt();
        assert!((f.value - s / y0).abs() < 1e-15);
        // central differences of the analytic value as an independent check
        let val = |a: f64, b: f64| (a * a + a * b).sqrt() / b;
        let h = 1e-5;
        let fx = (val(x0 + h, y0) - val(x0 - h, y0)) / (2.0 * h);
        let fy = (val(x0, y0 + h) - val(x0, y0 - h)) / (2.0 * h);
        assert!((f.gradient[0] - fx).abs() < 1e-9);
        assert!((f.gradient[1] - fy).abs() < 1e-9);
        let fxy = (val(x0 + h, y0 + h) - val(x0 + h, y0 - h) - val(x0 - h, y0 + h)
            + val(x0 - h, y0 - h))
            / (4.0 * h * h);
        let fxx = (val(x0 + h, y0) - 2.0 * val(x0, y0) + val(x0 - h, y0)) / (h * h);
        assert!(
            (f.hessian[0][1] - fxy).abs() < 1e-5,
            "{} {fxy}",
            f.hessian[0][1]
        );
        assert!((f.hessian[1][0] - fxy).abs() < 1e-5);
        assert!((f.hessian[0][0] - fxx).abs() < 1e-5);
    }
}
