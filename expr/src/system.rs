//! Typed equations as an [`ode::System`]: the right sides compiled into a [`Tape`],
//! their symbolic Jacobian (sparse, built when a method first asks), and autonomy read
//! off whether `t` occurs. One implementation for every front end (the command line,
//! the Python package), so that each runs typed equations at the same speed.

use crate::{EquationError, Equations, Expr, Registers, Tape};
use std::sync::OnceLock;

/// Equations compiled once, shared by any number of systems (one per thread of an
/// ensemble): the tapes are read-only, each [`TypedSystem`] has its own registers.
pub struct Compiled {
    eq: Equations,
    rhs: Tape,
    /// Built by the first system that needs it: explicit methods never pay for it.
    jac: OnceLock<Option<SymbolicJacobian>>,
    /// ∂f/∂t, compiled when a Rosenbrock method first asks (None past
    /// [`JACOBIAN_NODES`]; boxed: most solves never ask).
    dt: OnceLock<Option<Box<Tape>>>,
    autonomous: bool,
    /// Zero rows for the algebraic equations; None for an ODE (boxed: most
    /// equations have none).
    mass: Option<Box<ode::problem::Mass>>,
}

/// The symbolic Jacobian of typed equations.
struct SymbolicJacobian {
    /// (row, col) of each non-zero entry, column by column (the pattern's order).
    entries: Vec<(usize, usize)>,
    /// The entries' derivatives, compiled together (they share most of their nodes).
    tape: Tape,
    pattern: Option<ode::Sparsity>,
}

/// The most expression nodes the symbolic Jacobian may hold (about 32 bytes each):
/// a derivative can grow quadratically in its expression's depth (a power tower's does).
const JACOBIAN_NODES: usize = 4_000_000;

impl Compiled {
    /// Compiles the right sides over the slots [state…, parameters…, t].
    ///
    /// ```
    /// use ode::System;
    /// let eq = tangent_expr::Equations::parse(&["x' = v", "v' = -k*x"], &[("k".into(), 4.0)])?;
    /// let c = tangent_expr::Compiled::new(eq);
    /// let mut sys = c.system();
    /// let mut dx = vec![0.0; 2];
    /// sys.rhs(0.0, &vec![0.5, 1.0], &mut dx);
    /// assert_eq!(dx, [1.0, -2.0]);
    /// # Ok::<(), tangent_expr::EquationError>(())
    /// ```
    pub fn new(eq: Equations) -> Self {
        let tslot = eq.names.len() + eq.params.len();
        let rhs = Tape::compile(&eq.exprs, tslot + 1);
        let autonomous = !eq.exprs.iter().any(|e| e.uses(tslot));
        let mass = eq.algebraic.iter().any(|&a| a).then(|| {
            let d: Vec<f64> = eq
                .algebraic
                .iter()
                .map(|&a| if a { 0.0 } else { 1.0 })
                .collect();
            Box::new(ode::problem::Mass::diagonal(&d).expect("a finite, non-empty diagonal"))
        });
        Self {
            eq,
            rhs,
            jac: OnceLock::new(),
            dt: OnceLock::new(),
            autonomous,
            mass,
        }
    }

    /// The parsed equations.
    pub fn equations(&self) -> &Equations {
        &self.eq
    }

    /// A system with the equations' own parameter values.
    pub fn system(&self) -> TypedSystem<'_> {
        self.with_params(&self.eq.params)
    }

    /// A system with other parameter values, in the order of
    /// [`Equations::param_names`]; refused when their number differs.
    pub fn system_with(&self, params: &[f64]) -> Result<TypedSystem<'_>, EquationError> {
        if params.len() != self.eq.params.len() {
            return Err(EquationError(format!(
                "{} parameter values given for {} parameters ({})",
                params.len(),
                self.eq.params.len(),
                self.eq.param_names.join(", ")
            )));
        }
        Ok(self.with_params(params))
    }

    fn with_params(&self, params: &[f64]) -> TypedSystem<'_> {
        let n = self.eq.names.len();
        let mut rhs_regs = self.rhs.registers();
        rhs_regs.vars()[n..n + params.len()].copy_from_slice(params);
        TypedSystem {
            c: self,
            rhs_regs,
            jac_regs: None,
            dt_regs: None,
            values: Vec::new(),
        }
    }

    /// ∂fᵢ/∂t of every equation, differentiated once and compiled together.
    fn time_derivative(&self) -> Option<&Tape> {
        self.dt
            .get_or_init(|| {
                let tslot = self.eq.names.len() + self.eq.params.len();
                let d: Vec<Expr> = self.eq.exprs.iter().map(|e| e.derivative(tslot)).collect();
                (d.iter().map(Expr::size).sum::<usize>() <= JACOBIAN_NODES)
                    .then(|| Box::new(Tape::compile(&d, tslot + 1)))
            })
            .as_deref()
    }

    fn symbolic(&self) -> Option<&SymbolicJacobian> {
        self.jac.get_or_init(|| self.symbolic_jacobian()).as_ref()
    }

    /// Each ∂fᵢ/∂xⱼ that does not vanish identically, differentiated and simplified
    /// once, column by column with rows increasing (the sparsity pattern's order): only
    /// the variables each equation uses are tried, so that n equations of bounded size
    /// take O(n log n), not O(n²). `None` when the derivatives outgrow
    /// [`JACOBIAN_NODES`] (the methods then difference f instead).
    fn symbolic_jacobian(&self) -> Option<SymbolicJacobian> {
        let n = self.eq.names.len();
        let mut pairs: Vec<(usize, usize)> = Vec::new();
        for (i, e) in self.eq.exprs.iter().enumerate() {
            pairs.extend(e.variables().into_iter().filter(|&j| j < n).map(|j| (j, i)));
        }
        pairs.sort_unstable();
        let mut entries = Vec::new();
        let mut dexprs = Vec::new();
        let mut nodes = 0;
        for (j, i) in pairs {
            let d = self.eq.exprs[i].derivative(j);
            if !matches!(d, Expr::Num(v) if v == 0.0) {
                nodes += d.size();
                if nodes > JACOBIAN_NODES {
                    return None;
                }
                entries.push((i, j));
                dexprs.push(d);
            }
        }
        Some(SymbolicJacobian {
            pattern: ode::Sparsity::from_entries(n, &entries).ok(),
            entries,
            tape: Tape::compile(&dexprs, n + self.eq.params.len() + 1),
        })
    }
}

/// Compiled equations as a system: its own registers over the shared tapes.
pub struct TypedSystem<'a> {
    c: &'a Compiled,
    /// The slots [state, params, t] (the parameters set once), then the tape's own.
    rhs_regs: Registers,
    jac_regs: Option<Registers>,
    dt_regs: Option<Registers>,
    /// The Jacobian's values in the order of its entries, before they are placed.
    values: Vec<f64>,
}

impl TypedSystem<'_> {
    /// The symbolic Jacobian and its values at (t, x), in the order of its entries;
    /// None when there is none.
    fn jacobian_values(&mut self, t: f64, x: &[f64]) -> Option<(&SymbolicJacobian, &[f64])> {
        let sj = self.c.symbolic()?;
        let regs = loaded(&sj.tape, &mut self.jac_regs, &mut self.rhs_regs, t, x);
        self.values.resize(sj.entries.len(), 0.0);
        sj.tape.run(regs, &mut self.values);
        Some((sj, &self.values))
    }
}

/// The registers of a derived tape (the Jacobian's, ∂f/∂t's), made on first use with
/// the right side's parameter values, loaded with (t, x).
fn loaded<'r>(
    tape: &Tape, regs: &'r mut Option<Registers>, rhs: &mut Registers, t: f64, x: &[f64],
) -> &'r mut Registers {
    let regs = regs.get_or_insert_with(|| {
        let mut r = tape.registers();
        r.vars().copy_from_slice(rhs.vars());
        r
    });
    load(regs.vars(), t, x);
    regs
}

/// Puts the state and t into their slots (the parameters' stay).
fn load(slots: &mut [f64], t: f64, x: &[f64]) {
    slots[..x.len()].copy_from_slice(x);
    if let Some(last) = slots.last_mut() {
        *last = t;
    }
}

/// Over any state type: a small system on a static array (`[f64; 4]`) saves the
/// heap state's indirections in every stage update, as built-in problems do.
impl<S: ode::State<f64>> ode::System<f64, S> for TypedSystem<'_> {
    fn rhs(&mut self, t: f64, x: &S, dx: &mut S) {
        load(self.rhs_regs.vars(), t, x.as_slice());
        self.c.rhs.run(&mut self.rhs_regs, dx.as_mut_slice());
    }
    fn jacobian(&mut self, t: f64, x: &S, jac: &mut [f64]) -> bool {
        let n = x.dim();
        let Some((sj, values)) = self.jacobian_values(t, x.as_slice()) else {
            return false;
        };
        for (&(i, j), &v) in sj.entries.iter().zip(values) {
            jac[j * n + i] = v;
        }
        true
    }
    fn is_autonomous(&self) -> bool {
        self.c.autonomous
    }
    fn time_derivative(&mut self, t: f64, x: &S, dfdt: &mut S) -> bool {
        let Some(tape) = self.c.time_derivative() else {
            return false;
        };
        let regs = loaded(tape, &mut self.dt_regs, &mut self.rhs_regs, t, x.as_slice());
        tape.run(regs, dfdt.as_mut_slice());
        true
    }
    fn sparsity(&self) -> Option<ode::Sparsity> {
        self.c.symbolic().and_then(|sj| sj.pattern.clone())
    }
    fn sparse_jacobian(&mut self, t: f64, x: &S, values: &mut [f64]) -> bool {
        // `entries` is column by column with rows increasing within a column, which is
        // the pattern's own order (and the solver asks only when there is a pattern).
        match self.jacobian_values(t, x.as_slice()) {
            Some((sj, v)) if sj.pattern.is_some() => {
                values.iter_mut().zip(v).for_each(|(o, &v)| *o = v);
                true
            }
            _ => false,
        }
    }
    fn mass(&self) -> Option<&ode::problem::Mass> {
        self.c.mass.as_deref()
    }
}
