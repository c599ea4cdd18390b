//! # tangent-expr — equations typed as text
//!
//! Parses arithmetic expressions (`+ - * / ^`, unary minus, parentheses, numbers such
//! as `1e-4` and `.5`, named variables, `pi`, and the functions `sin cos tan exp ln
//! log log10 sqrt abs tanh sinh cosh asin acos atan atan2 min max pow`), resolves the
//! names against a symbol table, evaluates without allocating, differentiates
//! symbolically (for Jacobians of typed equations), and compiles expressions into a
//! [`Tape`]: a flat register program, shared subexpressions computed once, that gives
//! the tree's results to the bit at a fraction of its cost.
//!
//! Written here rather than taken from a crate because no maintained expression crate
//! offers both comma-separated multi-argument functions (`atan2(y, x)`, `min`, `max`,
//! `pow`) and symbolic derivatives, with errors that name the offending token.
//!
//! ```
//! use tangent_expr::Expr;
//! let e = Expr::parse("-k*x^2 + sin(t)", &["x", "k", "t"]).unwrap();
//! assert_eq!(e.eval(&[3.0, 2.0, 0.0]), -18.0);
//! let de = e.derivative(0); // ∂/∂x = -k·2x
//! assert_eq!(de.eval(&[3.0, 2.0, 0.0]), -12.0);
//! ```
#![deny(missing_docs)]
// Guards like `if z == 0.0` read clearer than float literal patterns and treat -0.0 alike.
#![allow(clippy::redundant_guards)]

mod calculus;
mod equations;
mod parse;
mod source;
mod system;
mod tape;
#[cfg(test)]
mod tests;

/// A parse error: what went wrong, the offending token and its byte offset.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message} at position {position} (token '{token}')")]
pub struct ParseError {
    /// What is wrong.
    pub message: String,
    /// The offending token (empty at the end of input).
    pub token: String,
    /// Byte offset in the source.
    pub position: usize,
}

pub use equations::{initial_state, EquationError, Equations};
pub use system::{Compiled, TypedSystem};
pub use tape::{Registers, Tape};

/// How deep an expression tree may nest: each operator of a chain (`a+b+c` is two
/// levels), each parenthesis, unary sign, power and function call is a level. The
/// parser refuses a deeper expression with a [`ParseError`]; within the limit, parsing,
/// simplifying, differentiating, evaluating and printing (all recursive) fit in a
/// 2 MiB thread stack (the default of a spawned Rust thread) in an optimised build;
/// an unoptimised build needs up to 16 MiB at the limit (its frames are about eight
/// times larger).
pub const MAX_DEPTH: usize = 1000;

/// A symbol table: the names an expression may use, each with its slot in the slice
/// handed to [`Expr::eval`]. Built once for many expressions over the same names, it
/// makes each lookup O(1), so that parsing n equations over n names takes O(n) time.
#[derive(Debug, Clone, Default)]
pub struct Symbols {
    slots: std::collections::HashMap<String, usize>,
}

impl Symbols {
    /// The table of `names`, slot `i` for `names[i]` (the first, for a name given twice).
    pub fn new(names: &[&str]) -> Self {
        let mut slots = std::collections::HashMap::with_capacity(names.len());
        for (i, n) in names.iter().enumerate() {
            slots.entry((*n).to_string()).or_insert(i);
        }
        Self { slots }
    }

    /// The slot of `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.slots.get(name).copied()
    }
}

/// A source text as an error message quotes it: whole up to 60 characters, else its
/// start and its length (a message names a long equation; it does not repeat it).
pub fn excerpt(text: &str) -> String {
    const SHOWN: usize = 60;
    match text.char_indices().nth(SHOWN) {
        None => text.to_string(),
        Some((cut, _)) => format!("{}… ({} characters)", &text[..cut], text.chars().count()),
    }
}

/// Built-in functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum Func {
    Sin,
    Cos,
    Tan,
    Exp,
    Ln,
    Log10,
    Sqrt,
    Abs,
    Tanh,
    Sinh,
    Cosh,
    Asin,
    Acos,
    Atan,
    Atan2,
    Min,
    Max,
    Pow,
}

/// Every function: its name, and its arity. `log` is an alias of `ln`.
const FUNCS: &[(&str, Func, usize)] = &[
    ("sin", Func::Sin, 1),
    ("cos", Func::Cos, 1),
    ("tan", Func::Tan, 1),
    ("exp", Func::Exp, 1),
    ("ln", Func::Ln, 1),
    ("log", Func::Ln, 1),
    ("log10", Func::Log10, 1),
    ("sqrt", Func::Sqrt, 1),
    ("abs", Func::Abs, 1),
    ("tanh", Func::Tanh, 1),
    ("sinh", Func::Sinh, 1),
    ("cosh", Func::Cosh, 1),
    ("asin", Func::Asin, 1),
    ("acos", Func::Acos, 1),
    ("atan", Func::Atan, 1),
    ("atan2", Func::Atan2, 2),
    ("min", Func::Min, 2),
    ("max", Func::Max, 2),
    ("pow", Func::Pow, 2),
];

impl Func {
    pub(crate) fn by_name(s: &str) -> Option<(Func, usize)> {
        FUNCS
            .iter()
            .find(|(n, _, _)| *n == s)
            .map(|&(_, f, a)| (f, a))
    }
    pub(crate) fn name(self) -> &'static str {
        // The first entry for a function is its canonical name.
        FUNCS
            .iter()
            .find(|(_, f, _)| *f == self)
            .map_or("?", |(n, _, _)| n)
    }
}

/// An expression tree over numbered variables.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    /// A constant.
    Num(f64),
    /// Variable `i` of the symbol table.
    Var(usize),
    /// −a.
    Neg(Box<Expr>),
    /// a + b.
    Add(Box<Expr>, Box<Expr>),
    /// a − b.
    Sub(Box<Expr>, Box<Expr>),
    /// a · b.
    Mul(Box<Expr>, Box<Expr>),
    /// a / b.
    Div(Box<Expr>, Box<Expr>),
    /// a ^ b.
    Pow(Box<Expr>, Box<Expr>),
    /// A function of one or two arguments.
    Call(Func, Vec<Expr>),
}

impl Expr {
    /// Parses `src`, resolving names against `vars` (a name's index is its slot in
    /// the slice handed to [`Expr::eval`]).
    pub fn parse(src: &str, vars: &[&str]) -> Result<Expr, ParseError> {
        Self::parse_in(src, &Symbols::new(vars))
    }

    /// Parses `src` against a prebuilt symbol table (for many expressions over the
    /// same names).
    pub fn parse_in(src: &str, vars: &Symbols) -> Result<Expr, ParseError> {
        parse::parse(src, vars).map(Expr::simplify)
    }

    /// Evaluates with variable values `v` (missing slots read as NaN). Allocates nothing.
    pub fn eval(&self, v: &[f64]) -> f64 {
        use Expr::*;
        match self {
            Num(x) => *x,
            Var(i) => v.get(*i).copied().unwrap_or(f64::NAN),
            Neg(a) => -a.eval(v),
            Add(a, b) => a.eval(v) + b.eval(v),
            Sub(a, b) => a.eval(v) - b.eval(v),
            Mul(a, b) => a.eval(v) * b.eval(v),
            Div(a, b) => a.eval(v) / b.eval(v),
            Pow(a, b) => pow(a.eval(v), b.eval(v)),
            Call(f, args) => {
                let x = args[0].eval(v);
                let y = args.get(1).map_or(f64::NAN, |a| a.eval(v));
                call(*f, x, y)
            }
        }
    }

    /// The variables that occur, each once, in increasing order.
    pub fn variables(&self) -> Vec<usize> {
        fn walk(e: &Expr, out: &mut Vec<usize>) {
            use Expr::*;
            match e {
                Num(_) => {}
                Var(j) => out.push(*j),
                Neg(a) => walk(a, out),
                Add(a, b) | Sub(a, b) | Mul(a, b) | Div(a, b) | Pow(a, b) => {
                    walk(a, out);
                    walk(b, out);
                }
                Call(_, args) => args.iter().for_each(|a| walk(a, out)),
            }
        }
        let mut out = Vec::new();
        walk(self, &mut out);
        out.sort_unstable();
        out.dedup();
        out
    }

    /// The number of nodes in the tree.
    pub fn size(&self) -> usize {
        use Expr::*;
        match self {
            Num(_) | Var(_) => 1,
            Neg(a) => 1 + a.size(),
            Add(a, b) | Sub(a, b) | Mul(a, b) | Div(a, b) | Pow(a, b) => 1 + a.size() + b.size(),
            Call(_, args) => 1 + args.iter().map(Expr::size).sum::<usize>(),
        }
    }

    /// Whether variable `i` occurs.
    pub fn uses(&self, i: usize) -> bool {
        use Expr::*;
        match self {
            Num(_) => false,
            Var(j) => *j == i,
            Neg(a) => a.uses(i),
            Add(a, b) | Sub(a, b) | Mul(a, b) | Div(a, b) | Pow(a, b) => a.uses(i) || b.uses(i),
            Call(_, args) => args.iter().any(|a| a.uses(i)),
        }
    }
}

/// x^y: x·x for y = 2, `powi` for other integers below 64 in magnitude, a square
/// root times `powi` for the halves up to 7.5 (x^1.5 = x·√x, x^-1.5 = 1/(x·√x)),
/// else `powf`. The tree and the tape share these rules, so that they agree to the bit.
///
/// A half exponent is strength-reduced because it is how distances are typed
/// (`(x^2 + y^2)^1.5`), and `powf` costs several times a square root; the reduced form is
/// within a few ulps of `powf` (about two at ±7.5, fewer below). It is taken for finite
/// positive x only: zeros, infinities, negatives and NaN go to `powf`, whose special
/// cases (`(-0)^0.5 = +0`, `(-∞)^1.5 = +∞`, …) a square root would get wrong.
#[inline]
pub(crate) fn pow(x: f64, y: f64) -> f64 {
    if y == 2.0 {
        x * x
    } else if y.fract() == 0.0 && y.abs() < 64.0 {
        x.powi(y as i32)
    } else if half(y) {
        half_pow(x, y)
    } else {
        x.powf(y)
    }
}

/// Whether y is a half exponent, ±(n + ½) with n < 8: beyond, `powi`'s repeated
/// squaring (its relative error grows as n) would cost more accuracy than `powf`.
#[inline]
pub(crate) fn half(y: f64) -> bool {
    y.abs() < 8.0 && y.fract().abs() == 0.5
}

/// x^y for a half exponent y ([`half`]): x^n·√x for y = n + ½, its reciprocal for
/// y = −(n + ½).
#[inline]
pub(crate) fn half_pow(x: f64, y: f64) -> f64 {
    if x > 0.0 && x < f64::INFINITY {
        // `powi` with an exponent known only here is a call and a loop; the two
        // exponents that distances and square roots use are spelled out (to the same
        // bits: x^1 = x, x^0 = 1).
        let m = match y.abs() as i32 {
            0 => x.sqrt(),
            1 => x * x.sqrt(),
            n => x.powi(n) * x.sqrt(),
        };
        if y > 0.0 {
            m
        } else {
            1.0 / m
        }
    } else {
        x.powf(y)
    }
}

/// A built-in function at x (and y, for those of two arguments).
#[inline]
pub(crate) fn call(f: Func, x: f64, y: f64) -> f64 {
    match f {
        Func::Sin => x.sin(),
        Func::Cos => x.cos(),
        Func::Tan => x.tan(),
        Func::Exp => x.exp(),
        Func::Ln => x.ln(),
        Func::Log10 => x.log10(),
        Func::Sqrt => x.sqrt(),
        Func::Abs => x.abs(),
        Func::Tanh => x.tanh(),
        Func::Sinh => x.sinh(),
        Func::Cosh => x.cosh(),
        Func::Asin => x.asin(),
        Func::Acos => x.acos(),
        Func::Atan => x.atan(),
        Func::Atan2 => x.atan2(y),
        Func::Min => x.min(y),
        Func::Max => x.max(y),
        Func::Pow => x.powf(y),
    }
}
