//! Systems of first-order equations typed as text, `NAME' = EXPR`, and algebraic
//! equations `0 = EXPR` (an index-1 differential-algebraic system): the state's names
//! in the order written, each right side parsed once against one symbol table
//! (state, parameters, `t`), in time linear in the number of equations.

use crate::{excerpt, Expr, Symbols};
use std::collections::{HashMap, HashSet};

/// Why equations or initial values were refused, as a message naming the equation
/// (by its number and an excerpt) and the offending token or name, phrased for the
/// command line (`--init`, `--param`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct EquationError(pub String);

/// Parsed equations: `exprs[i]` is the right side of `names[i]'` (or, where
/// `algebraic[i]`, of `0 = exprs[i]`), over the slots `[state..., params..., t]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Equations {
    /// State variables, in the order of their equations. An algebraic equation's place
    /// holds an algebraic variable: the names the equations use that are neither
    /// differential variables nor parameters, in order of first use.
    pub names: Vec<String>,
    /// Right sides.
    pub exprs: Vec<Expr>,
    /// Which equations are algebraic (`0 = EXPR`): their rows of the mass matrix are
    /// zero.
    pub algebraic: Vec<bool>,
    /// Parameter names, in slot order after the state.
    pub param_names: Vec<String>,
    /// Parameter values.
    pub params: Vec<f64>,
}

impl Equations {
    /// Parses `eqs` (`"x' = v"`, one per state variable, or `"0 = g"` for an
    /// algebraic equation) with the named constants `params`.
    ///
    /// ```
    /// let eq = tangent_expr::Equations::parse(&["x' = v", "v' = -k*x"], &[("k".into(), 4.0)]).unwrap();
    /// assert_eq!(eq.names, ["x", "v"]);
    /// // Slots: x, v, k, t.
    /// assert_eq!(eq.exprs[1].eval(&[0.5, 0.0, 4.0, 0.0]), -2.0);
    /// // An algebraic equation: z is the variable no equation differentiates.
    /// let dae = tangent_expr::Equations::parse(&["x' = -x + z", "0 = z - x^2"], &[]).unwrap();
    /// assert_eq!((dae.names, dae.algebraic), (vec!["x".into(), "z".into()], vec![false, true]));
    /// ```
    pub fn parse(eqs: &[impl AsRef<str>], params: &[(String, f64)]) -> Result<Self, EquationError> {
        let eqs: Vec<String> = eqs.iter().map(|e| e.as_ref().to_string()).collect();
        let mut names: Vec<String> = Vec::new();
        let mut defined = HashSet::new();
        let mut rhs = Vec::new();
        let mut algebraic = Vec::new();
        for (k, eq) in eqs.iter().enumerate() {
            let shown = excerpt(eq);
            let (lhs, r) = eq.split_once('=').ok_or_else(|| {
                EquationError(format!(
                    "equation {} \"{shown}\": expected NAME' = EXPR or 0 = EXPR",
                    k + 1
                ))
            })?;
            let lhs = lhs.trim();
            if lhs == "0" {
                // Named below, once every differential variable is known.
                names.push(String::new());
                algebraic.push(true);
                rhs.push((eq.clone(), r.to_string(), lhs.len() + 1));
                continue;
            }
            algebraic.push(false);
            let name = lhs.strip_suffix('\'').map(str::trim).unwrap_or("");
            if name.is_empty()
                || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                || name.starts_with(|c: char| c.is_ascii_digit())
            {
                return Err(EquationError(format!(
                    "equation {} \"{shown}\": the left side must be NAME' (got '{}')",
                    k + 1,
                    excerpt(lhs)
                )));
            }
            if !defined.insert(name) {
                return Err(EquationError(format!(
                    "equation {} \"{shown}\": {name}' is defined twice",
                    k + 1
                )));
            }
            if name == "t" || name == "pi" {
                return Err(EquationError(format!(
                    "equation {} \"{shown}\": '{name}' is reserved",
                    k + 1
                )));
            }
            names.push(name.to_string());
            rhs.push((eq.clone(), r.to_string(), lhs.len() + 1));
        }
        for (p, _) in params {
            if defined.contains(p.as_str()) {
                return Err(EquationError(format!(
                    "--param {p}: {p} is also a state variable"
                )));
            }
        }
        let n_alg = algebraic.iter().filter(|&&a| a).count();
        if n_alg > 0 {
            let known: HashSet<&str> = defined
                .iter()
                .copied()
                .chain(params.iter().map(|(p, _)| p.as_str()))
                .chain(["t", "pi"])
                .collect();
            let mut free: Vec<String> = Vec::new();
            for (_, r, _) in &rhs {
                for name in crate::parse::free_names(r) {
                    if !known.contains(name.as_str()) && !free.contains(&name) {
                        free.push(name);
                    }
                }
            }
            if free.len() != n_alg {
                return Err(EquationError(format!(
                    "{n_alg} algebraic equation{} (0 = EXPR) but {} algebraic variable{} (names \
                     with no NAME' = equation and not parameters{}): each algebraic equation \
                     determines one",
                    if n_alg == 1 { "" } else { "s" },
                    free.len(),
                    if free.len() == 1 { "" } else { "s" },
                    if free.is_empty() {
                        String::new()
                    } else {
                        format!(": {}", free.join(", "))
                    }
                )));
            }
            let mut next = free.into_iter();
            for (name, &a) in names.iter_mut().zip(&algebraic) {
                if a {
                    *name = next.next().expect("as many as the algebraic equations");
                }
            }
        }
        let mut table: Vec<&str> = names.iter().map(String::as_str).collect();
        table.extend(params.iter().map(|(n, _)| n.as_str()));
        table.push("t");
        let symbols = Symbols::new(&table);
        let mut exprs = Vec::new();
        for (k, (eq, r, offset)) in rhs.iter().enumerate() {
            let shown = excerpt(eq);
            let e = Expr::parse_in(r, &symbols).map_err(|e| {
                EquationError(format!(
                    "equation {} \"{shown}\": {} at column {} (token '{}')",
                    k + 1,
                    e.message,
                    e.position + offset + 1,
                    e.token
                ))
            })?;
            exprs.push(e);
        }
        Ok(Self {
            names,
            exprs,
            algebraic,
            param_names: params.iter().map(|p| p.0.clone()).collect(),
            params: params.iter().map(|p| p.1).collect(),
        })
    }
}

/// The initial state of the variables `names` from NAME=VALUE pairs: every variable
/// needs one, and every name must be a variable.
pub fn initial_state(names: &[String], init: &[(String, f64)]) -> Result<Vec<f64>, EquationError> {
    let all = names;
    let names: HashSet<&str> = all.iter().map(String::as_str).collect();
    let given: HashMap<&str, f64> = init.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    for (n, _) in init {
        if !names.contains(n.as_str()) {
            return Err(EquationError(format!(
                "--init {n}: '{n}' is not a state variable (have: {})",
                some_of(all)
            )));
        }
    }
    all.iter()
        .map(|n| {
            given.get(n.as_str()).copied().ok_or_else(|| {
                EquationError(format!(
                    "missing initial value for '{n}' (add --init {n}=VALUE)"
                ))
            })
        })
        .collect()
}

/// The first names of a long list, for a message.
fn some_of(names: &[String]) -> String {
    const SHOWN: usize = 8;
    if names.len() <= SHOWN {
        return names.join(", ");
    }
    format!("{}, … ({} in all)", names[..SHOWN].join(", "), names.len())
}
