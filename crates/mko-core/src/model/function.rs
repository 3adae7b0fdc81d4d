//! Scalar functions that drive elementary motions and dependent coordinates.
//!
//! Each function maps its arguments (coordinate values, rad or m) to a value (rad or m) and
//! returns its gradient. The closed set of variants is dispatched by `match`.

use super::expr::{Expr, MAX_ARGS};

/// A scalar function of zero or more coordinates.
#[derive(Clone, Debug, PartialEq)]
pub enum ScalarFn {
    /// `value`, no arguments.
    Constant(f64),
    /// `slope * x + intercept`, one argument.
    Linear { slope: f64, intercept: f64 },
    /// `c[0] + c[1] x + c[2] x^2 + ...`, one argument.
    Polynomial(Vec<f64>),
    /// A cubic spline through knots, one argument.
    Spline(Spline),
    /// `scale * inner(x)`.
    Multiplier { scale: f64, inner: Box<ScalarFn> },
    /// An arithmetic expression of any number of arguments.
    Expr(Expr),
    /// A polynomial of several arguments.
    MultivariatePolynomial(MultivariatePolynomial),
}

impl ScalarFn {
    /// Number of arguments the function takes.
    pub fn arity(&self) -> usize {
        match self {
            ScalarFn::Constant(_) => 0,
            ScalarFn::Linear { .. } | ScalarFn::Polynomial(_) | ScalarFn::Spline(_) => 1,
            ScalarFn::Multiplier { inner, .. } => inner.arity(),
            ScalarFn::Expr(e) => e.arity(),
            ScalarFn::MultivariatePolynomial(p) => p.dimension,
        }
    }

    /// Value at `x` (`arity()` entries); writes the partial derivatives into `grad[..arity()]`.
    pub fn eval(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        match self {
            ScalarFn::Constant(c) => *c,
            ScalarFn::Linear { slope, intercept } => {
                grad[0] = *slope;
                slope * x[0] + intercept
            }
            ScalarFn::Polynomial(c) => {
                // Horner for value and derivative.
                let mut v = 0.0;
                let mut d = 0.0;
                for &ci in c.iter().rev() {
                    d = d * x[0] + v;
                    v = v * x[0] + ci;
                }
                grad[0] = d;
                v
            }
            ScalarFn::Spline(s) => {
                let (v, d) = s.eval(x[0]);
                grad[0] = d;
                v
            }
            ScalarFn::Multiplier { scale, inner } => {
                let v = inner.eval(x, grad);
                for g in grad[..inner.arity()].iter_mut() {
                    *g *= scale;
                }
                scale * v
            }
            ScalarFn::Expr(e) => e.eval(x, grad),
            ScalarFn::MultivariatePolynomial(p) => p.eval(x, grad),
        }
    }
}

/// `sum_t c_t x_1^e_t1 ... x_n^e_tn` over every exponent tuple of total degree at most `order`,
/// in OpenSim's `MultivariatePolynomialFunction` order: tuples sorted lexicographically with the
/// first argument's exponent the slowest (for two arguments and order 2: `1, y, y^2, x, x y, x^2`).
#[derive(Clone, Debug, PartialEq)]
pub struct MultivariatePolynomial {
    dimension: usize,
    order: usize,
    coefficients: Vec<f64>,
    /// Exponents, `dimension` per term.
    exponents: Vec<u32>,
}

impl MultivariatePolynomial {
    /// A polynomial of `dimension` arguments (1 to [`MAX_ARGS`]) and total degree `order`;
    /// `coefficients` holds one finite value per term, `(order + dimension)! / (order! dimension!)`.
    pub fn new(dimension: usize, order: usize, coefficients: Vec<f64>) -> Result<MultivariatePolynomial, String> {
        if dimension == 0 || dimension > MAX_ARGS {
            return Err(format!("dimension {dimension} must be between 1 and {MAX_ARGS}"));
        }
        if order > 20 {
            return Err(format!("order {order} is above 20"));
        }
        let mut exponents = Vec::new();
        let mut e = vec![0u32; dimension];
        exponent_tuples(&mut e, 0, order as u32, &mut exponents);
        let terms = exponents.len() / dimension;
        if coefficients.len() != terms {
            return Err(format!(
                "{} coefficients, but a polynomial of {dimension} arguments and order {order} has {terms} terms",
                coefficients.len()
            ));
        }
        if coefficients.iter().any(|c| !c.is_finite()) {
            return Err("coefficients must be finite".into());
        }
        Ok(MultivariatePolynomial { dimension, order, coefficients, exponents })
    }

    /// Number of arguments.
    pub fn dimension(&self) -> usize {
        self.dimension
    }
    /// Largest total degree of a term.
    pub fn order(&self) -> usize {
        self.order
    }
    /// Coefficients, one per term in OpenSim's order.
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients
    }

    /// Value at `x` (`dimension` entries); writes the partial derivatives into `grad`.
    pub fn eval(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        let n = self.dimension;
        let mut v = 0.0;
        grad[..n].fill(0.0);
        for (c, e) in self.coefficients.iter().zip(self.exponents.chunks_exact(n)) {
            if *c == 0.0 {
                continue;
            }
            let mut term = *c;
            for k in 0..n {
                term *= x[k].powi(e[k] as i32);
            }
            v += term;
            for k in 0..n {
                if e[k] == 0 {
                    continue;
                }
                // d/dx_k of c prod x_j^e_j, without dividing by x_k (which may be zero)
                let mut d = *c * e[k] as f64 * x[k].powi(e[k] as i32 - 1);
                for j in (0..n).filter(|&j| j != k) {
                    d *= x[j].powi(e[j] as i32);
                }
                grad[k] += d;
            }
        }
        v
    }
}

/// Appends, from argument `k` on, every exponent tuple whose remaining total is at most `left`,
/// argument `k`'s exponent the slowest.
fn exponent_tuples(e: &mut Vec<u32>, k: usize, left: u32, out: &mut Vec<u32>) {
    if k == e.len() {
        out.extend_from_slice(e);
        return;
    }
    for p in 0..=left {
        e[k] = p;
        exponent_tuples(e, k + 1, left - p, out);
    }
    e[k] = 0;
}

/// End conditions of a cubic spline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SplineKind {
    /// Zero second derivative at both ends.
    Natural,
    /// Third derivative at each end matched to the cubic through the four end knots
    /// (Forsythe, Malcolm and Moler's end conditions; what SIMM-style splines use).
    EndCubic,
}

/// A piecewise cubic `y_i + b_i t + c_i t^2 + d_i t^3`, `t = x - x_i`; linear extrapolation
/// with the end slopes outside `[x_0, x_last]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Spline {
    pub kind: SplineKind,
    x: Vec<f64>,
    y: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
}

impl Spline {
    /// Fits a spline through `(x, y)`; `x` strictly increasing, at least two knots.
    pub fn new(kind: SplineKind, x: Vec<f64>, y: Vec<f64>) -> Result<Spline, String> {
        let n = x.len();
        if n != y.len() {
            return Err(format!("{} x values but {} y values", n, y.len()));
        }
        if n < 2 {
            return Err("a spline needs at least two knots".into());
        }
        if x.iter().chain(y.iter()).any(|v| !v.is_finite()) {
            return Err("knots must be finite".into());
        }
        if x.windows(2).any(|w| w[1] <= w[0]) {
            return Err("x values must be strictly increasing".into());
        }
        let (b, c, d) = match (kind, n) {
            (_, 2) => {
                let s = (y[1] - y[0]) / (x[1] - x[0]);
                (vec![s; 2], vec![0.0; 2], vec![0.0; 2])
            }
            (SplineKind::Natural, _) => natural(&x, &y),
            (SplineKind::EndCubic, _) => end_cubic(&x, &y),
        };
        Ok(Spline { kind, x, y, b, c, d })
    }

    /// Knot abscissae.
    pub fn x(&self) -> &[f64] {
        &self.x
    }
    /// Knot ordinates.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// Value and derivative at `x` (NaN for NaN).
    pub fn eval(&self, x: f64) -> (f64, f64) {
        let n = self.x.len();
        if x.is_nan() {
            return (f64::NAN, f64::NAN);
        }
        if x <= self.x[0] {
            let s = self.b[0];
            return (self.y[0] + s * (x - self.x[0]), s);
        }
        if x >= self.x[n - 1] {
            let t = self.x[n - 1] - self.x[n - 2];
            let i = n - 2;
            let s = self.b[i] + t * (2.0 * self.c[i] + 3.0 * t * self.d[i]);
            return (self.y[n - 1] + s * (x - self.x[n - 1]), s);
        }
        let i = match self.x.binary_search_by(|v| v.total_cmp(&x)) {
            Ok(i) => i.min(n - 2),
            Err(i) => i - 1,
        };
        let t = x - self.x[i];
        let v = self.y[i] + t * (self.b[i] + t * (self.c[i] + t * self.d[i]));
        let dv = self.b[i] + t * (2.0 * self.c[i] + 3.0 * t * self.d[i]);
        (v, dv)
    }
}

/// Natural cubic spline coefficients (tridiagonal solve for the second derivatives).
fn natural(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = x.len();
    let h: Vec<f64> = (0..n - 1).map(|i| x[i + 1] - x[i]).collect();
    // m = second derivatives / 2 (= c), m[0] = m[n-1] = 0.
    let mut c = vec![0.0; n];
    let mut diag = vec![0.0; n];
    let mut rhs = vec![0.0; n];
    for i in 1..n - 1 {
        diag[i] = 2.0 * (h[i - 1] + h[i]);
        rhs[i] = 3.0 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1]);
    }
    // Thomas algorithm on rows 1..n-2, sub/super diagonal h.
    for i in 2..n - 1 {
        let w = h[i - 1] / diag[i - 1];
        diag[i] -= w * h[i - 1];
        rhs[i] -= w * rhs[i - 1];
    }
    for i in (1..n - 1).rev() {
        c[i] = (rhs[i] - h[i] * c[i + 1]) / diag[i];
    }
    let mut b = vec![0.0; n];
    let mut d = vec![0.0; n];
    for i in 0..n - 1 {
        b[i] = (y[i + 1] - y[i]) / h[i] - h[i] * (2.0 * c[i] + c[i + 1]) / 3.0;
        d[i] = (c[i + 1] - c[i]) / (3.0 * h[i]);
    }
    b[n - 1] = b[n - 2] + h[n - 2] * (2.0 * c[n - 2] + 3.0 * h[n - 2] * d[n - 2]);
    (b, c, d)
}

/// Cubic spline whose end third derivatives match the cubics through the four end knots.
fn end_cubic(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = x.len();
    let nm1 = n - 1;
    let mut b = vec![0.0; n];
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    // Tridiagonal system for sigma (proportional to second derivatives), with off-diagonal d.
    d[0] = x[1] - x[0];
    c[1] = (y[1] - y[0]) / d[0];
    for i in 1..nm1 {
        d[i] = x[i + 1] - x[i];
        b[i] = 2.0 * (d[i - 1] + d[i]);
        c[i + 1] = (y[i + 1] - y[i]) / d[i];
        c[i] = c[i + 1] - c[i];
    }
    b[0] = -d[0];
    b[nm1] = -d[n - 2];
    c[0] = 0.0;
    c[nm1] = 0.0;
    if n > 3 {
        c[0] = c[2] / (x[3] - x[1]) - c[1] / (x[2] - x[0]);
        c[nm1] = c[n - 2] / (x[nm1] - x[n - 3]) - c[n - 3] / (x[n - 2] - x[n - 4]);
        c[0] = c[0] * d[0] * d[0] / (x[3] - x[0]);
        c[nm1] = -c[nm1] * d[n - 2] * d[n - 2] / (x[nm1] - x[n - 4]);
    }
    for i in 1..n {
        let t = d[i - 1] / b[i - 1];
        b[i] -= t * d[i - 1];
        c[i] -= t * c[i - 1];
    }
    c[nm1] /= b[nm1];
    for i in (0..nm1).rev() {
        c[i] = (c[i] - d[i] * c[i + 1]) / b[i];
    }
    b[nm1] = (y[nm1] - y[n - 2]) / d[n - 2] + d[n - 2] * (c[n - 2] + 2.0 * c[nm1]);
    for i in 0..nm1 {
        b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i]);
        d[i] = (c[i + 1] - c[i]) / d[i];
        c[i] *= 3.0;
    }
    c[nm1] *= 3.0;
    d[nm1] = d[n - 2];
    (b, c, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_fd(f: &ScalarFn, x: &[f64]) {
        let n = f.arity();
        let mut g = vec![0.0; n];
        f.eval(x, &mut g);
        for k in 0..n {
            let h = 1e-6;
            let mut xp = x.to_vec();
            let mut xm = x.to_vec();
            xp[k] += h;
            xm[k] -= h;
            let mut s = vec![0.0; n];
            let fd = (f.eval(&xp, &mut s) - f.eval(&xm, &mut s)) / (2.0 * h);
            assert!((fd - g[k]).abs() < 1e-7 * (1.0 + fd.abs()), "{f:?} k={k}: {fd} vs {}", g[k]);
        }
    }

    #[test]
    fn splines_interpolate_and_differentiate() {
        let x: Vec<f64> = (0..7).map(|i| -2.0 + 0.7 * i as f64).collect();
        let y: Vec<f64> = x.iter().map(|v| v.sin()).collect();
        for kind in [SplineKind::Natural, SplineKind::EndCubic] {
            let s = Spline::new(kind, x.clone(), y.clone()).unwrap();
            for (xi, yi) in x.iter().zip(&y) {
                assert!((s.eval(*xi).0 - yi).abs() < 1e-12);
            }
            let f = ScalarFn::Spline(s);
            for t in [-2.5, -1.9, -0.3, 0.1, 1.5, 2.1, 3.0] {
                check_fd(&f, &[t]);
            }
        }
        // the end-cubic spline reproduces a cubic exactly
        let x: Vec<f64> = vec![0.0, 0.5, 1.2, 2.0, 2.4, 3.0];
        let y: Vec<f64> = x.iter().map(|v| 1.0 - v + 0.5 * v * v - 0.2 * v * v * v).collect();
        let s = Spline::new(SplineKind::EndCubic, x, y).unwrap();
        let t = 1.7f64;
        assert!((s.eval(t).0 - (1.0 - t + 0.5 * t * t - 0.2 * t * t * t)).abs() < 1e-12);
        assert!(Spline::new(SplineKind::Natural, vec![0.0, 0.0], vec![1.0, 2.0]).is_err());
    }

    #[test]
    fn multivariate_polynomial_terms_in_opensims_order() {
        // OpenSim's documented order for three arguments and order 3: index 6 is y z^2
        let mut c = vec![0.0; 20];
        c[6] = 1.0;
        let p = MultivariatePolynomial::new(3, 3, c).unwrap();
        let mut g = [0.0; 3];
        assert_eq!(p.eval(&[2.0, 3.0, 5.0], &mut g), 75.0);
        assert_eq!(g, [0.0, 25.0, 30.0]);
        // two arguments, order 2: 1, y, y^2, x, x y, x^2
        let p = MultivariatePolynomial::new(2, 2, vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6]).unwrap();
        let (x, y) = (0.3, 0.2);
        let v = p.eval(&[x, y], &mut [0.0; 2]);
        assert!((v - (0.1 + 0.2 * y + 0.3 * y * y + 0.4 * x + 0.5 * x * y + 0.6 * x * x)).abs() < 1e-15);
        let coefficients: Vec<f64> = (0..35).map(|i| 0.1 * (i as f64 - 17.0)).collect();
        let f = ScalarFn::MultivariatePolynomial(MultivariatePolynomial::new(3, 4, coefficients).unwrap());
        check_fd(&f, &[0.3, -0.7, 1.1]);
        check_fd(&f, &[0.0, 0.0, 0.0]);
        assert!(MultivariatePolynomial::new(2, 2, vec![1.0; 5]).unwrap_err().contains("6 terms"));
        assert!(MultivariatePolynomial::new(0, 2, vec![1.0]).is_err());
    }

    #[test]
    fn polynomial_linear_multiplier() {
        check_fd(&ScalarFn::Polynomial(vec![0.1, -0.3, 0.7, 0.2]), &[0.4]);
        check_fd(&ScalarFn::Linear { slope: -2.0, intercept: 0.3 }, &[1.0]);
        let (e, _) = Expr::parse("sin(a) * b").unwrap();
        check_fd(&ScalarFn::Multiplier { scale: 3.0, inner: Box::new(ScalarFn::Expr(e)) }, &[0.3, 0.9]);
    }
}
