//! Events: functions g(t, y) whose sign changes the driver locates on the dense output
//! between steps (scanning a few samples a step, then Brent's method), with an action
//! for each (stop, or change the state and restart).

use super::solve::{Lent, Solution};
use crate::control::Options;
use crate::{Real, SecondOrder, SolveError, State};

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

pub(super) enum EventOutcome {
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
pub(super) fn scan_events<T: Real, S: State<T>, F: SecondOrder<T, S>>(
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
        event_values(events, te, buf, gvals)?;
        return Ok(EventOutcome::Restarted);
    }
    Ok(EventOutcome::None)
}

/// g of every event at (t, y) into `gvals` (one per event), refusing a value that is not
/// finite: at the start, and after an action or an after-step map changed the state.
pub(super) fn event_values<T: Real, S: State<T>>(
    events: &mut [Event<'_, T, S>], t: T, y: &S, gvals: &mut [T],
) -> Result<(), SolveError> {
    for (k, (ev, gv)) in events.iter_mut().zip(gvals.iter_mut()).enumerate() {
        let g = (ev.g)(t, y);
        if !g.is_finite() {
            return Err(SolveError::NonFiniteEvent {
                index: k,
                t: t.as_f64(),
            });
        }
        *gv = g;
    }
    Ok(())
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
