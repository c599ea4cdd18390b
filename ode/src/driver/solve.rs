//! The driver: integrate over a span, write output at requested times from dense output
//! (never by shortening steps), locate events, and return the solution with its
//! statistics — or, on failure, the error together with everything computed before it.

use crate::control::Options;
use crate::driver::stepper::Stepper;
use crate::methods::Method;
use crate::{Problem, Real, SecondOrder, SolveError, State, Stats};

/// Which points a solve returns.
#[derive(Debug, Clone, PartialEq)]
pub enum Output<T> {
    /// Only the end point.
    End,
    /// The start and every accepted step.
    Steps,
    /// These times (sorted in the direction of integration, inside the span), from
    /// dense output.
    At(Vec<T>),
}

impl<T: Real> Output<T> {
    /// Uniformly spaced times `t0, t0 + dt, …` up to and including `t1`.
    pub fn every(t0: T, t1: T, dt: T) -> Result<Self, SolveError> {
        if !(dt.is_finite() && dt > T::zero()) {
            return Err(SolveError::InvalidOption {
                name: "every",
                value: dt.as_f64(),
                reason: "the output interval must be finite and > 0",
            });
        }
        let span = (t1 - t0).abs();
        // Compared as a float first: a ratio beyond usize (1e300 / 1e-300) must not
        // turn into zero points.
        let points = (span / dt + T::lit(1e-9)).floor();
        let n = match points.to_usize() {
            Some(n) if points <= T::lit(1e8) => n,
            _ => {
                return Err(SolveError::InvalidOption {
                    name: "every",
                    value: dt.as_f64(),
                    reason: "more than 1e8 output points",
                })
            }
        };
        let dir = if t1 >= t0 { T::one() } else { -T::one() };
        let mut ts: Vec<T> = (0..=n).map(|i| t0 + dir * dt * T::lit(i as f64)).collect();
        if let Some(&last) = ts.last() {
            if (t1 - last).abs() > T::lit(1e-9) * dt {
                ts.push(t1);
            } else if let Some(l) = ts.last_mut() {
                *l = t1;
            }
        }
        Ok(Output::At(ts))
    }
}

/// Which sign changes of an event function count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Direction {
    /// Both.
    #[default]
    Any,
    /// From negative to non-negative.
    Rising,
    /// From positive to non-positive.
    Falling,
}

/// What happens after an event's action ran.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventAction {
    /// Continue from the (possibly modified) state.
    Continue,
    /// End the integration at the event.
    Stop,
}

/// The event callback types, named for readability.
pub type EventFn<'a, T, S> = Box<dyn FnMut(T, &S) -> T + 'a>;
/// An event's state-changing action.
pub type ActionFn<'a, T, S> = Box<dyn FnMut(T, &mut S) -> EventAction + 'a>;

/// An event: a root of g(t, x), with a direction, an optional state change and a
/// terminal flag.
pub struct Event<'a, T, S> {
    /// The event function.
    pub g: EventFn<'a, T, S>,
    /// Which crossings count.
    pub direction: Direction,
    /// End the integration at the first crossing.
    pub terminal: bool,
    /// Called at the crossing with the state there; may change it (a bounce) and
    /// decide whether to go on.
    pub action: Option<ActionFn<'a, T, S>>,
}

impl<'a, T, S> Event<'a, T, S> {
    /// A non-terminal event that only records crossings of `g`.
    pub fn new(g: impl FnMut(T, &S) -> T + 'a) -> Self {
        Self {
            g: Box::new(g),
            direction: Direction::Any,
            terminal: false,
            action: None,
        }
    }
    /// Only crossings in this direction.
    pub fn direction(mut self, d: Direction) -> Self {
        self.direction = d;
        self
    }
    /// Stop at the first crossing.
    pub fn terminal(mut self) -> Self {
        self.terminal = true;
        self
    }
    /// Run `f` at each crossing (it may change the state and continue or stop).
    pub fn action(mut self, f: impl FnMut(T, &mut S) -> EventAction + 'a) -> Self {
        self.action = Some(Box::new(f));
        self
    }
}

/// One located event.
#[derive(Debug, Clone, PartialEq)]
pub struct EventHit<T, S> {
    /// Index of the event in the list given.
    pub index: usize,
    /// Where it happened.
    pub t: T,
    /// The state there, before any action changed it.
    pub y: S,
}

/// The result of a solve.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution<T, S> {
    /// Output times.
    pub t: Vec<T>,
    /// States at those times.
    pub y: Vec<S>,
    /// Located events, in time order.
    pub events: Vec<EventHit<T, S>>,
    /// Work done.
    pub stats: Stats,
    /// Name of the method used.
    pub method: &'static str,
    /// Where `auto` switched method: (t, the method it switched to). Empty otherwise.
    pub switches: Vec<(T, &'static str)>,
}

/// A failed solve: the error and everything computed before it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{error}")]
pub struct Failure<T, S> {
    /// What went wrong.
    pub error: SolveError,
    /// Output and events produced before the failure.
    pub partial: Solution<T, S>,
}

/// Integrates `problem` with `method` (a registry [`Method`], an explicit tableau, or
/// an implicit or symplectic scheme): output at the times `opts.output` asks for, the
/// problem's events located and acted on, the statistics counted. On failure, the
/// error comes with everything computed before it.
///
/// ```
/// use ode::{solve, Options, Output, Problem, erk::DOPRI5};
/// let f = |_t: f64, x: &[f64; 2], dx: &mut [f64; 2]| { dx[0] = x[1]; dx[1] = -x[0]; };
/// let mut p = Problem::new(f, 0.0, 1.0, [1.0, 0.0]);
/// let sol = solve(&mut p, &DOPRI5, &Options::tol(1e-10, 1e-12)).unwrap();
/// assert!((sol.y[0][0] - 1f64.cos()).abs() < 1e-9);
/// ```
// The failure carries the partial solution by design; it is returned once per solve.
#[allow(clippy::result_large_err)]
pub fn solve<T: Real, S: State<T>, W: SecondOrder<T, S>>(
    problem: &mut Problem<'_, T, S, W>, method: impl Into<Method>, opts: &Options<T>,
) -> Result<Solution<T, S>, Failure<T, S>> {
    let method = method.into();
    let (t0, t1, y0) = (problem.t0, problem.t1, problem.x0.clone());
    let events = &mut problem.events[..];
    let sys = &mut problem.sys;
    let output = &opts.output;
    let name = method.name();
    let mut sol = Solution {
        t: Vec::new(),
        y: Vec::new(),
        events: Vec::new(),
        stats: Stats::default(),
        method: name,
        switches: Vec::new(),
    };
    let fail = |error, sol| Failure {
        error,
        partial: sol,
    };
    let dir = if t1 >= t0 { T::one() } else { -T::one() };
    let times: &[T] = match output {
        Output::At(ts) => ts,
        _ => &[],
    };
    if let Err(e) = check_times(times, t0, t1, dir) {
        return Err(fail(e, sol));
    }
    let mut it = match Stepper::second_order(method, sys, t0, y0, t1, opts) {
        Ok(st) => Lent { st, sys },
        Err(e) => return Err(fail(e, sol)),
    };
    let mut buf = it.y().clone();
    let mut next_out = 0;
    let emit_steps = matches!(output, Output::Steps);
    if emit_steps {
        sol.t.push(t0);
        sol.y.push(it.y().clone());
    }
    while next_out < times.len() && (times[next_out] - t0) * dir <= T::zero() {
        sol.t.push(times[next_out]);
        sol.y.push(it.y().clone());
        next_out += 1;
    }
    let mut gvals: Vec<T> = Vec::with_capacity(events.len());
    for (i, ev) in events.iter_mut().enumerate() {
        let g = (ev.g)(t0, it.y());
        if !g.is_finite() {
            return Err(fail(
                SolveError::NonFiniteEvent {
                    index: i,
                    t: t0.as_f64(),
                },
                sol,
            ));
        }
        gvals.push(g);
    }
    // Reused by every event scan, so that scanning a step allocates nothing new.
    let mut roots: Vec<(T, usize)> = Vec::with_capacity(4 * events.len());
    let substeps = opts.steps.substeps;
    let mut fresh_interval = true;
    loop {
        if let Some(m) = substeps {
            // Fixed substeps per output interval: march to the next output time (or
            // t1) in m equal steps, so output lands exactly on the grid.
            if fresh_interval || it.finished() {
                if (t1 - it.t()) * dir <= T::zero() {
                    break;
                }
                let now = it.t();
                let target = times
                    .iter()
                    .copied()
                    .find(|&tq| (tq - now) * dir > T::zero())
                    .unwrap_or(t1);
                it.set_end(target);
                it.set_step((target - now) / T::lit(m as f64));
                fresh_interval = false;
            }
        } else if it.finished() {
            break;
        }
        if let Err(e) = it.step() {
            sol.stats = it.stats();
            sol.switches = it.switches().to_vec();
            return Err(fail(e, sol));
        }
        let (ta, tb) = (it.t_prev(), it.t());
        // Events inside [ta, tb].
        let mut restarted = false;
        if !events.is_empty() {
            match scan_events(
                &mut it,
                events,
                &mut gvals,
                ta,
                tb,
                opts,
                &mut buf,
                &mut sol,
                times,
                &mut next_out,
                dir,
                &mut roots,
            ) {
                Ok(EventOutcome::None) => {}
                Ok(EventOutcome::Restarted) => restarted = true,
                Ok(EventOutcome::Stopped) => {
                    if matches!(output, Output::End) {
                        sol.t.push(it.t());
                        sol.y.push(it.y().clone());
                    }
                    sol.stats = it.stats();
                    sol.switches = it.switches().to_vec();
                    return Ok(sol);
                }
                Err(e) => {
                    sol.stats = it.stats();
                    sol.switches = it.switches().to_vec();
                    return Err(fail(e, sol));
                }
            }
        }
        if !restarted {
            while next_out < times.len() && (times[next_out] - tb) * dir <= T::zero() {
                let tq = times[next_out];
                it.dense(tq, &mut buf);
                sol.t.push(tq);
                sol.y.push(buf.clone());
                next_out += 1;
            }
            if emit_steps {
                sol.t.push(tb);
                sol.y.push(it.y().clone());
            }
        }
    }
    if matches!(output, Output::End) {
        sol.t.push(it.t());
        sol.y.push(it.y().clone());
    }
    sol.stats = it.stats();
    sol.switches = it.switches().to_vec();
    Ok(sol)
}

/// A stepper with the system it is lent, called as an integrator.
struct Lent<'s, T: Real, S: State<T>, F> {
    st: Stepper<T, S>,
    sys: &'s mut F,
}

impl<T: Real, S: State<T>, F: SecondOrder<T, S>> Lent<'_, T, S, F> {
    fn y(&self) -> &S {
        self.st.y()
    }
    fn t(&self) -> T {
        self.st.t()
    }
    fn t_prev(&self) -> T {
        self.st.t_prev()
    }
    fn finished(&self) -> bool {
        self.st.finished()
    }
    fn stats(&self) -> Stats {
        self.st.stats()
    }
    fn switches(&self) -> &[(T, &'static str)] {
        self.st.switches()
    }
    fn set_end(&mut self, t1: T) {
        self.st.set_end(t1)
    }
    fn set_step(&mut self, h: T) {
        self.st.set_step(h)
    }
    fn step(&mut self) -> Result<T, SolveError> {
        self.st.step_second_order(self.sys)
    }
    fn dense(&mut self, t: T, out: &mut S) {
        self.st.dense(self.sys, t, out)
    }
    fn restart(&mut self, t: T, y: &S) -> Result<(), SolveError> {
        self.st.restart(self.sys, t, y)
    }
}

fn check_times<T: Real>(times: &[T], t0: T, t1: T, dir: T) -> Result<(), SolveError> {
    let mut prev = t0;
    for &t in times {
        if !t.is_finite() {
            return Err(SolveError::InvalidOption {
                name: "output time",
                value: t.as_f64(),
                reason: "must be finite",
            });
        }
        if (t - prev) * dir < T::zero() {
            return Err(SolveError::InvalidOption {
                name: "output time",
                value: t.as_f64(),
                reason:
                    "output times must be sorted in the direction of integration and not before t0",
            });
        }
        if (t - t1) * dir > T::zero() {
            return Err(SolveError::InvalidOption {
                name: "output time",
                value: t.as_f64(),
                reason: "output times must not lie beyond t1",
            });
        }
        prev = t;
    }
    Ok(())
}

enum EventOutcome {
    None,
    Restarted,
    Stopped,
}

fn crosses<T: Real>(dir: Direction, ga: T, gb: T) -> bool {
    let rising = ga < T::zero() && gb >= T::zero();
    let falling = ga > T::zero() && gb <= T::zero();
    match dir {
        Direction::Any => rising || falling,
        Direction::Rising => rising,
        Direction::Falling => falling,
    }
}

/// Evaluates event `ev` at time `t` on the last step's dense output.
fn g_at<T: Real, S: State<T>, F: SecondOrder<T, S>>(
    it: &mut Lent<'_, T, S, F>, ev: &mut Event<'_, T, S>, index: usize, t: T, buf: &mut S,
) -> Result<T, SolveError> {
    it.dense(t, buf);
    let g = (ev.g)(t, buf);
    if g.is_finite() {
        Ok(g)
    } else {
        Err(SolveError::NonFiniteEvent {
            index,
            t: t.as_f64(),
        })
    }
}

/// Roots of one event inside `[a, b]` where g keeps its sign at both ends: if |g|
/// heads towards zero at `a` and away from it at `b`, a golden-section search for the
/// extremum between decides whether g dips through zero (two roots) or not. This is
/// what catches pairs of roots closer together than the sampling (SciPy misses them).
#[allow(clippy::too_many_arguments)]
fn dip_brackets<T: Real, S: State<T>, F: SecondOrder<T, S>>(
    it: &mut Lent<'_, T, S, F>, ev: &mut Event<'_, T, S>, index: usize, a: T, ga: T, b: T, gb: T,
    tol: T, buf: &mut S,
) -> Result<Option<(T, T, T)>, SolveError> {
    if ga == T::zero() || gb == T::zero() || (ga > T::zero()) != (gb > T::zero()) {
        return Ok(None);
    }
    let s = if ga > T::zero() { T::one() } else { -T::one() };
    let d = (b - a) * T::lit(1e-4);
    let ga2 = g_at(it, ev, index, a + d, buf)?;
    let gb2 = g_at(it, ev, index, b - d, buf)?;
    if s * ga2 <= T::zero() {
        return Ok(Some((a, a + d, ga2)));
    }
    if s * gb2 <= T::zero() {
        return Ok(Some((a, b - d, gb2)));
    }
    // Towards zero at a (s·g falls) and away at b (s·g rises): a minimum of s·g between.
    if !(s * (ga2 - ga) < T::zero() && s * (gb - gb2) > T::zero()) {
        return Ok(None);
    }
    let r = T::lit(0.618_033_988_749_894_9);
    let (mut lo, mut hi) = (a + d, b - d);
    let mut x1 = hi - r * (hi - lo);
    let mut x2 = lo + r * (hi - lo);
    let mut f1 = s * g_at(it, ev, index, x1, buf)?;
    let mut f2 = s * g_at(it, ev, index, x2, buf)?;
    for _ in 0..200 {
        if f1 <= T::zero() {
            return Ok(Some((a, x1, s * f1)));
        }
        if f2 <= T::zero() {
            return Ok(Some((a, x2, s * f2)));
        }
        if (hi - lo).abs() <= tol {
            break;
        }
        if f1 < f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - r * (hi - lo);
            f1 = s * g_at(it, ev, index, x1, buf)?;
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + r * (hi - lo);
            f2 = s * g_at(it, ev, index, x2, buf)?;
        }
    }
    Ok(None)
}

/// Finds every crossing of every event inside the last step `[ta, tb]`, then handles
/// them in time order: recording-only events are logged; the first event with an
/// action or a terminal flag ends the scan (restarting or stopping the integration).
#[allow(clippy::too_many_arguments)]
fn scan_events<T: Real, S: State<T>, F: SecondOrder<T, S>>(
    it: &mut Lent<'_, T, S, F>, events: &mut [Event<'_, T, S>], gvals: &mut [T], ta: T, tb: T,
    opts: &Options<T>, buf: &mut S, sol: &mut Solution<T, S>, times: &[T], next_out: &mut usize,
    dir: T, roots: &mut Vec<(T, usize)>,
) -> Result<EventOutcome, SolveError> {
    let m = opts.events.samples.max(1);
    let h = tb - ta;
    let tol = opts.events.tol * T::one().max(ta.abs().max(tb.abs()));
    roots.clear();
    for (e, ev) in events.iter_mut().enumerate() {
        let mut t_lo = ta;
        let mut g_lo = gvals[e];
        if g_lo == T::zero() {
            // Just after an event g sits on zero; take its sign from a point slightly
            // later, so a crossing back within the first sub-interval is not lost.
            t_lo = ta + h * T::lit(1e-6 / m as f64);
            g_lo = g_at(it, ev, e, t_lo, buf)?;
        }
        for j in 1..=m {
            let t_hi = if j == m {
                tb
            } else {
                ta + h * T::lit(j as f64 / m as f64)
            };
            let g_hi = g_at(it, ev, e, t_hi, buf)?;
            if crosses(ev.direction, g_lo, g_hi) {
                roots.push((locate(it, ev, e, t_lo, g_lo, t_hi, g_hi, opts, buf)?, e));
            } else if let Some((a, mid, gm)) =
                dip_brackets(it, ev, e, t_lo, g_lo, t_hi, g_hi, tol, buf)?
            {
                // g dips through zero at `mid`: one crossing on each side.
                if crosses(ev.direction, g_lo, gm) {
                    roots.push((locate(it, ev, e, a, g_lo, mid, gm, opts, buf)?, e));
                }
                if crosses(ev.direction, gm, g_hi) {
                    roots.push((locate(it, ev, e, mid, gm, t_hi, g_hi, opts, buf)?, e));
                }
            }
            t_lo = t_hi;
            g_lo = g_hi;
        }
        gvals[e] = g_lo;
    }
    roots.sort_by(|x, y| {
        (x.0 * dir)
            .partial_cmp(&(y.0 * dir))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    for &(te, e) in roots.iter() {
        // Output due before the event.
        while *next_out < times.len() && (times[*next_out] - te) * dir < T::zero() {
            let tq = times[*next_out];
            it.dense(tq, buf);
            sol.t.push(tq);
            sol.y.push(buf.clone());
            *next_out += 1;
        }
        it.dense(te, buf);
        sol.events.push(EventHit {
            index: e,
            t: te,
            y: buf.clone(),
        });
        let ev = &mut events[e];
        if !ev.terminal && ev.action.is_none() {
            continue;
        }
        let mut action = EventAction::Continue;
        if let Some(act) = ev.action.as_mut() {
            action = act(te, buf);
        }
        if ev.terminal || action == EventAction::Stop {
            while *next_out < times.len() && (times[*next_out] - te) * dir <= T::zero() {
                sol.t.push(times[*next_out]);
                sol.y.push(buf.clone());
                *next_out += 1;
            }
            it.restart(te, buf)?;
            it.set_end(te);
            return Ok(EventOutcome::Stopped);
        }
        it.restart(te, buf)?;
        for (k, ev) in events.iter_mut().enumerate() {
            let g = (ev.g)(te, buf);
            if !g.is_finite() {
                return Err(SolveError::NonFiniteEvent {
                    index: k,
                    t: te.as_f64(),
                });
            }
            gvals[k] = g;
        }
        return Ok(EventOutcome::Restarted);
    }
    Ok(EventOutcome::None)
}

/// Illinois (modified regula falsi) on g(t, dense(t)) over a bracket, to `event_tol`.
/// Returns the end of the final bracket on the far side of the crossing.
#[allow(clippy::too_many_arguments)]
fn locate<T: Real, S: State<T>, F: SecondOrder<T, S>>(
    it: &mut Lent<'_, T, S, F>, ev: &mut Event<'_, T, S>, index: usize, mut a: T, mut ga: T,
    mut b: T, mut gb: T, opts: &Options<T>, buf: &mut S,
) -> Result<T, SolveError> {
    let tol = opts.events.tol * T::one().max(a.abs().max(b.abs()));
    let mut side = 0i8;
    for _ in 0..200 {
        if (b - a).abs() <= tol || gb == T::zero() {
            break;
        }
        let mut c = (a * gb - b * ga) / (gb - ga);
        // Keep the secant point strictly inside; fall back to bisection otherwise.
        let lo = a.min(b);
        let hi = a.max(b);
        if !(c > lo && c < hi) {
            c = (a + b) / (T::one() + T::one());
        }
        let gc = g_at(it, ev, index, c, buf)?;
        if (gc < T::zero()) == (ga < T::zero()) && gc != T::zero() {
            a = c;
            ga = gc;
            if side == -1 {
                gb = gb / (T::one() + T::one());
            }
            side = -1;
        } else {
            b = c;
            gb = gc;
            if side == 1 {
                ga = ga / (T::one() + T::one());
            }
            side = 1;
        }
    }
    Ok(b)
}
