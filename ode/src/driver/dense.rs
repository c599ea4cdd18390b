//! A solve's dense output kept for after it: every step's interpolant, whatever the
//! method, stored as its values at Chebyshev–Lobatto points of the step and evaluated
//! by the barycentric formula. Every interpolant the methods have is a polynomial in
//! the step's fraction of degree at most [`DEGREE`], so these values reproduce it to
//! rounding (a test checks each method against its own interpolant), and evaluation is
//! well conditioned at any degree up to that.

use crate::{Real, State};

/// The highest degree of a method's interpolant (Verner 9(8)'s is 9).
pub(crate) const DEGREE: usize = 9;
const NODES: usize = DEGREE + 1;

/// The dense output of a whole solve: `y(t)` anywhere in the span integrated, from the
/// interpolant of the step that holds t (outside the span, the nearest step's,
/// extrapolated; before any step, the initial state). Asked for with
/// [`crate::Options::with_dense_output`].
///
/// ```
/// use ode::{solve, Options, Problem, erk::DOPRI5};
/// let mut p = Problem::new(|_t, x: &Vec<f64>, d: &mut Vec<f64>| d[0] = -x[0], 0.0, 2.0, vec![1.0]);
/// let sol = solve(&mut p, &DOPRI5, &Options::tol(1e-10, 1e-12).with_dense_output()).unwrap();
/// let dense = sol.dense.as_ref().unwrap();
/// assert!((dense.at(0.7)[0] - (-0.7f64).exp()).abs() < 1e-9);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct DenseOutput<T, S> {
    /// Each step's start and end (an event may end it early: the end is where it was
    /// cut, the nodes span the whole step).
    starts: Vec<T>,
    ends: Vec<T>,
    /// Each step's full length, for the node positions.
    lengths: Vec<T>,
    /// NODES values of the n components per step, node by node.
    values: Vec<T>,
    /// The initial state: the output everywhere before any step (a span of length 0).
    start: S,
}

/// A [`DenseOutput`]'s stored numbers, for saving it and reading it back
/// ([`DenseOutput::to_parts`], [`DenseOutput::from_parts`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DenseParts<T> {
    /// The initial state.
    pub start: Vec<T>,
    /// Each step's start, end (where an event cut it) and full length.
    pub starts: Vec<T>,
    /// See `starts`.
    pub ends: Vec<T>,
    /// See `starts`.
    pub lengths: Vec<T>,
    /// Each step's values at its ten nodes, node by node, n components each.
    pub values: Vec<T>,
}

/// Position of node j on [0, 1]: (1 − cos(πj/m))/2, so node 0 is the step's start.
fn node<T: Real>(j: usize) -> T {
    let m = (NODES - 1) as f64;
    T::lit((1.0 - (std::f64::consts::PI * j as f64 / m).cos()) / 2.0)
}

/// The step's polynomial at x outside [0, 1] (before the span, or past its end), from
/// its Chebyshev series with the coefficients at rounding level dropped: the ten nodes
/// carry a polynomial of the method's own degree plus rounding, and only the degree it
/// really has may be extrapolated (degree 9 amplifies rounding by ~(4x)⁹ out there).
fn extrapolate<T: Real>(values: &[T], x: T, out: &mut [T]) {
    let n = out.len();
    let m = NODES - 1;
    // Node j sits at u = 2x_j − 1 = −cos(πj/m): the Chebyshev–Lobatto point m − j.
    let coef = |c: usize, k: usize| -> T {
        let mut acc = T::zero();
        for i in 0..=m {
            let w = if i == 0 || i == m {
                T::lit(0.5)
            } else {
                T::one()
            };
            let ang = std::f64::consts::PI * (k * i) as f64 / m as f64;
            acc = acc + w * values[(m - i) * n + c] * T::lit(ang.cos());
        }
        let half = if k == 0 || k == m {
            T::lit(0.5)
        } else {
            T::one()
        };
        acc * T::lit(2.0 / m as f64) * half
    };
    let u = x + x - T::one();
    for (c, o) in out.iter_mut().enumerate() {
        let mut cs = [T::zero(); NODES];
        for (k, v) in cs.iter_mut().enumerate() {
            *v = coef(c, k);
        }
        let big = cs.iter().fold(T::zero(), |a, v| a.max(v.abs()));
        let degree = cs
            .iter()
            .rposition(|v| v.abs() > T::lit(1e-13) * big)
            .unwrap_or(0);
        // Clenshaw's recurrence for Σ c_k T_k(u), k ≤ degree.
        let (mut b1, mut b2) = (T::zero(), T::zero());
        for k in (1..=degree).rev() {
            let b = cs[k] + (u + u) * b1 - b2;
            b2 = b1;
            b1 = b;
        }
        *o = cs[0] + u * b1 - b2;
    }
}

impl<T: Real, S: State<T>> DenseOutput<T, S> {
    pub(crate) fn new(start: &S) -> Self {
        Self {
            starts: Vec::new(),
            ends: Vec::new(),
            lengths: Vec::new(),
            values: Vec::new(),
            start: start.clone(),
        }
    }

    /// Records the step [ta, tb], its interpolant given by `dense`, the state at tb by
    /// `end` (so that the output at a step's end is the step's own value).
    pub(crate) fn record(
        &mut self, ta: T, tb: T, end: &S, buf: &mut S, mut dense: impl FnMut(T, &mut S),
    ) {
        let h = tb - ta;
        for j in 0..NODES {
            if j == NODES - 1 {
                self.values.extend_from_slice(end.as_slice());
            } else {
                dense(ta + h * node::<T>(j), buf);
                self.values.extend_from_slice(buf.as_slice());
            }
        }
        self.starts.push(ta);
        self.ends.push(tb);
        self.lengths.push(h);
    }

    /// Ends the last step recorded at `t` (an event stopped or restarted there).
    pub(crate) fn cut(&mut self, t: T) {
        if let Some(e) = self.ends.last_mut() {
            *e = t;
        }
    }

    /// The stored numbers.
    pub fn to_parts(&self) -> DenseParts<T> {
        DenseParts {
            start: self.start.as_slice().to_vec(),
            starts: self.starts.clone(),
            ends: self.ends.clone(),
            lengths: self.lengths.clone(),
            values: self.values.clone(),
        }
    }

    /// The number of steps recorded.
    pub fn steps(&self) -> usize {
        self.starts.len()
    }

    /// The span covered: the first step's start and the last one's end (None before any
    /// step).
    pub fn span(&self) -> Option<(T, T)> {
        Some((*self.starts.first()?, *self.ends.last()?))
    }

    /// y(t) into `out` (of the solve's state shape). Where a restart left two values at
    /// one time (an event's action), the later step's is given.
    pub fn eval(&self, t: T, out: &mut S) {
        self.eval_into(t, out.as_mut_slice());
    }

    /// y(t) into a slice of the state's length (for callers that hold no `S`).
    pub fn eval_into(&self, t: T, out: &mut [T]) {
        let n = out.len();
        let Some(k) = self.step_of(t) else {
            out.copy_from_slice(self.start.as_slice());
            return;
        };
        let values = &self.values[k * NODES * n..(k + 1) * NODES * n];
        let x = (t - self.starts[k]) / self.lengths[k];
        if !(x.is_finite()) || self.lengths[k] == T::zero() {
            out.copy_from_slice(&values[(NODES - 1) * n..]);
            return;
        }
        if x < T::zero() || x > T::one() {
            extrapolate(values, x, out);
            return;
        }
        // Barycentric formula of the second kind; weights (−1)^j, halved at the ends.
        let mut den = T::zero();
        out.iter_mut().for_each(|o| *o = T::zero());
        for j in 0..NODES {
            let d = x - node::<T>(j);
            let row = &values[j * n..(j + 1) * n];
            if d == T::zero() {
                out.copy_from_slice(row);
                return;
            }
            let mut w = if j % 2 == 0 { T::one() } else { -T::one() };
            if j == 0 || j == NODES - 1 {
                w = w * T::lit(0.5);
            }
            let c = w / d;
            den = den + c;
            for (o, &v) in out.iter_mut().zip(row) {
                *o = *o + c * v;
            }
        }
        out.iter_mut().for_each(|o| *o = *o / den);
    }

    /// y(t) as a new state.
    pub fn at(&self, t: T) -> S {
        let mut out = self.start.clone();
        self.eval(t, &mut out);
        out
    }

    /// The step holding t: the last whose start is not past t in the direction of
    /// integration, clamped to the first and last (None before any step).
    fn step_of(&self, t: T) -> Option<usize> {
        let last = self.starts.len().checked_sub(1)?;
        let forward = self.ends[last] >= self.starts[0];
        let past = |s: T| if forward { s > t } else { s < t };
        // Starts are monotone in the direction of integration.
        let k = self.starts.partition_point(|&s| !past(s));
        Some(k.saturating_sub(1).min(last))
    }
}

impl<T: Real> DenseOutput<T, Vec<T>> {
    /// A dense output from its stored numbers (over `Vec` states, whatever the state
    /// type of the solve that made them), refused when their lengths disagree.
    ///
    /// ```
    /// use ode::{solve, DenseOutput, Options, Problem, erk::DOPRI5};
    /// let mut p = Problem::new(|_t, x: &[f64; 1], d: &mut [f64; 1]| d[0] = -x[0], 0.0, 1.0, [1.0]);
    /// let sol = solve(&mut p, &DOPRI5, &Options::tol(1e-9, 1e-12).with_dense_output()).unwrap();
    /// let kept = sol.dense.unwrap();
    /// let back = DenseOutput::from_parts(kept.to_parts()).unwrap();
    /// assert_eq!(back.at(0.3)[0], kept.at(0.3)[0]);
    /// ```
    pub fn from_parts(p: DenseParts<T>) -> Result<Self, crate::SolveError> {
        let steps = p.starts.len();
        let n = p.start.len();
        if p.ends.len() != steps || p.lengths.len() != steps || p.values.len() != steps * NODES * n
        {
            return Err(crate::SolveError::DimensionMismatch {
                what: "dense output values",
                expected: steps * NODES * n,
                found: p.values.len(),
            });
        }
        Ok(Self {
            starts: p.starts,
            ends: p.ends,
            lengths: p.lengths,
            values: p.values,
            start: p.start,
        })
    }
}
