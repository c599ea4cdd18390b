//! # tangent-expr — equations typed as text
//!
//! Parses arithmetic expressions (`+ - * / ^`, unary minus, parentheses, numbers such
//! as `1e-4` and `.5`, named variables, `pi`, and the functions `sin cos tan exp ln
//! log log10 sqrt abs tanh sinh cosh asin acos atan atan2 min max pow`), resolves the
//! names against a symbol table, evaluates without allocating, and differentiates
//! symbolically (for Jacobians of typed equations).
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

use std::fmt;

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

/// Built-in functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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
    fn by_name(s: &str) -> Option<(Func, usize)> {
        FUNCS
            .iter()
            .find(|(n, _, _)| *n == s)
            .map(|&(_, f, a)| (f, a))
    }
    fn name(self) -> &'static str {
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

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Op(char),
}

fn lex(src: &str) -> Result<Vec<(Tok, usize, String)>, ParseError> {
    let b = src.as_bytes();
    let mut i = 0;
    let mut out = Vec::new();
    while i < b.len() {
        let c = b[i] as char;
        if c.is_ascii_whitespace() {
            i += 1;
        } else if c.is_ascii_digit()
            || (c == '.' && i + 1 < b.len() && (b[i + 1] as char).is_ascii_digit())
        {
            let start = i;
            while i < b.len() && ((b[i] as char).is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                let save = i;
                i += 1;
                if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
                    i += 1;
                }
                if i < b.len() && (b[i] as char).is_ascii_digit() {
                    while i < b.len() && (b[i] as char).is_ascii_digit() {
                        i += 1;
                    }
                } else {
                    i = save;
                }
            }
            let text = &src[start..i];
            let v: f64 = text.parse().map_err(|_| ParseError {
                message: "malformed number".into(),
                token: text.into(),
                position: start,
            })?;
            // Rust reads 1e400 as infinity; say so here rather than as a non-finite
            // derivative at the first step.
            if !v.is_finite() {
                return Err(ParseError {
                    message: "number out of range (larger than 1.8e308)".into(),
                    token: text.into(),
                    position: start,
                });
            }
            out.push((Tok::Num(v), start, text.to_string()));
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < b.len() && ((b[i] as char).is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            out.push((
                Tok::Ident(src[start..i].to_string()),
                start,
                src[start..i].to_string(),
            ));
        } else if "+-*/^(),".contains(c) {
            out.push((Tok::Op(c), i, c.to_string()));
            i += 1;
        } else {
            let ch = src[i..].chars().next().unwrap_or('?');
            return Err(ParseError {
                message: "unexpected character".into(),
                token: ch.to_string(),
                position: i,
            });
        }
    }
    Ok(out)
}

struct Parser<'a> {
    toks: Vec<(Tok, usize, String)>,
    pos: usize,
    vars: &'a [&'a str],
    end: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.0)
    }
    fn err(&self, message: impl Into<String>) -> ParseError {
        match self.toks.get(self.pos) {
            Some((_, p, s)) => ParseError {
                message: message.into(),
                token: s.clone(),
                position: *p,
            },
            None => ParseError {
                message: message.into(),
                token: String::new(),
                position: self.end,
            },
        }
    }
    fn expect(&mut self, c: char) -> Result<(), ParseError> {
        if self.peek() == Some(&Tok::Op(c)) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.err(format!("expected '{c}'")))
        }
    }
    fn expr(&mut self) -> Result<Expr, ParseError> {
        let mut a = self.term()?;
        while let Some(Tok::Op(c @ ('+' | '-'))) = self.peek().cloned() {
            self.pos += 1;
            let b = self.term()?;
            a = if c == '+' {
                Expr::Add(a.into(), b.into())
            } else {
                Expr::Sub(a.into(), b.into())
            };
        }
        Ok(a)
    }
    fn term(&mut self) -> Result<Expr, ParseError> {
        let mut a = self.unary()?;
        while let Some(Tok::Op(c @ ('*' | '/'))) = self.peek().cloned() {
            self.pos += 1;
            let b = self.unary()?;
            a = if c == '*' {
                Expr::Mul(a.into(), b.into())
            } else {
                Expr::Div(a.into(), b.into())
            };
        }
        Ok(a)
    }
    fn unary(&mut self) -> Result<Expr, ParseError> {
        match self.peek() {
            Some(Tok::Op('-')) => {
                self.pos += 1;
                Ok(Expr::Neg(self.unary()?.into()))
            }
            Some(Tok::Op('+')) => {
                self.pos += 1;
                self.unary()
            }
            _ => self.power(),
        }
    }
    fn power(&mut self) -> Result<Expr, ParseError> {
        let base = self.primary()?;
        if self.peek() == Some(&Tok::Op('^')) {
            self.pos += 1;
            // Right-associative, and binds tighter than unary minus on its left:
            // -x^2 = -(x^2), 2^-1 = 0.5.
            let exp = self.unary()?;
            return Ok(Expr::Pow(base.into(), exp.into()));
        }
        Ok(base)
    }
    fn primary(&mut self) -> Result<Expr, ParseError> {
        let Some((tok, _, text)) = self.toks.get(self.pos).cloned() else {
            return Err(self.err("unexpected end of expression"));
        };
        match tok {
            Tok::Num(v) => {
                self.pos += 1;
                Ok(Expr::Num(v))
            }
            Tok::Op('(') => {
                self.pos += 1;
                let e = self.expr()?;
                self.expect(')')?;
                Ok(e)
            }
            Tok::Ident(name) => {
                if self.toks.get(self.pos + 1).map(|t| &t.0) == Some(&Tok::Op('(')) {
                    let Some((f, arity)) = Func::by_name(&name) else {
                        return Err(self.err(format!("unknown function '{name}'")));
                    };
                    self.pos += 2;
                    let mut args = vec![self.expr()?];
                    while self.peek() == Some(&Tok::Op(',')) {
                        self.pos += 1;
                        args.push(self.expr()?);
                    }
                    if args.len() != arity {
                        return Err(self.err(format!(
                            "{name} takes {arity} argument(s), got {}",
                            args.len()
                        )));
                    }
                    self.expect(')')?;
                    return Ok(Expr::Call(f, args));
                }
                if let Some(i) = self.vars.iter().position(|v| *v == name) {
                    self.pos += 1;
                    return Ok(Expr::Var(i));
                }
                if name == "pi" {
                    self.pos += 1;
                    return Ok(Expr::Num(std::f64::consts::PI));
                }
                Err(self.err(format!("unknown variable '{name}'")))
            }
            Tok::Op(_) => Err(ParseError {
                message: "unexpected operator".into(),
                token: text,
                position: self.toks[self.pos].1,
            }),
        }
    }
}

impl Expr {
    /// Parses `src`, resolving names against `vars` (a name's index is its slot in
    /// the slice handed to [`Expr::eval`]).
    pub fn parse(src: &str, vars: &[&str]) -> Result<Expr, ParseError> {
        let toks = lex(src)?;
        let mut p = Parser {
            toks,
            pos: 0,
            vars,
            end: src.len(),
        };
        if p.toks.is_empty() {
            return Err(p.err("empty expression"));
        }
        let e = p.expr()?;
        if p.pos < p.toks.len() {
            return Err(p.err("unexpected token after a complete expression"));
        }
        Ok(e.simplify())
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
            Pow(a, b) => {
                let (x, y) = (a.eval(v), b.eval(v));
                if y == 2.0 {
                    x * x
                } else if y.fract() == 0.0 && y.abs() < 64.0 {
                    x.powi(y as i32)
                } else {
                    x.powf(y)
                }
            }
            Call(f, args) => {
                let x = args[0].eval(v);
                let y = || args.get(1).map_or(f64::NAN, |a| a.eval(v));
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
                    Func::Atan2 => x.atan2(y()),
                    Func::Min => x.min(y()),
                    Func::Max => x.max(y()),
                    Func::Pow => x.powf(y()),
                }
            }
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

    /// The symbolic partial derivative with respect to variable `i`, simplified.
    pub fn derivative(&self, i: usize) -> Expr {
        self.d(i).simplify()
    }

    fn d(&self, i: usize) -> Expr {
        use Expr::*;
        let bx = |e: Expr| Box::new(e);
        match self {
            Num(_) => Num(0.0),
            Var(j) => Num(if *j == i { 1.0 } else { 0.0 }),
            Neg(a) => Neg(bx(a.d(i))),
            Add(a, b) => Add(bx(a.d(i)), bx(b.d(i))),
            Sub(a, b) => Sub(bx(a.d(i)), bx(b.d(i))),
            Mul(a, b) => Add(
                bx(Mul(bx(a.d(i)), b.clone())),
                bx(Mul(a.clone(), bx(b.d(i)))),
            ),
            Div(a, b) => Div(
                bx(Sub(
                    bx(Mul(bx(a.d(i)), b.clone())),
                    bx(Mul(a.clone(), bx(b.d(i)))),
                )),
                bx(Pow(b.clone(), bx(Num(2.0)))),
            ),
            Pow(a, b) if !b.uses(i) => {
                // d(a^c) = c·a^(c−1)·a'
                Mul(
                    bx(Mul(
                        b.clone(),
                        bx(Pow(a.clone(), bx(Sub(b.clone(), bx(Num(1.0)))))),
                    )),
                    bx(a.d(i)),
                )
            }
            Pow(a, b) => {
                // d(a^b) = a^b·(b'·ln a + b·a'/a)
                Mul(
                    bx(self.clone()),
                    bx(Add(
                        bx(Mul(bx(b.d(i)), bx(Call(Func::Ln, vec![(**a).clone()])))),
                        bx(Div(bx(Mul(b.clone(), bx(a.d(i)))), a.clone())),
                    )),
                )
            }
            Call(f, args) => {
                let x = &args[0];
                let dx = x.d(i);
                let call = |g: Func, e: &Expr| Call(g, vec![e.clone()]);
                let one = || Num(1.0);
                let outer = match f {
                    Func::Sin => call(Func::Cos, x),
                    Func::Cos => Neg(bx(call(Func::Sin, x))),
                    Func::Tan => Div(bx(one()), bx(Pow(bx(call(Func::Cos, x)), bx(Num(2.0))))),
                    Func::Exp => call(Func::Exp, x),
                    Func::Ln => Div(bx(one()), bx(x.clone())),
                    Func::Log10 => Div(
                        bx(one()),
                        bx(Mul(bx(x.clone()), bx(Num(std::f64::consts::LN_10)))),
                    ),
                    Func::Sqrt => Div(bx(Num(0.5)), bx(call(Func::Sqrt, x))),
                    Func::Abs => Div(bx(x.clone()), bx(call(Func::Abs, x))),
                    Func::Tanh => Sub(bx(one()), bx(Pow(bx(call(Func::Tanh, x)), bx(Num(2.0))))),
                    Func::Sinh => call(Func::Cosh, x),
                    Func::Cosh => call(Func::Sinh, x),
                    Func::Asin => Div(
                        bx(one()),
                        bx(call(
                            Func::Sqrt,
                            &Sub(bx(one()), bx(Pow(bx(x.clone()), bx(Num(2.0))))),
                        )),
                    ),
                    Func::Acos => Neg(bx(Div(
                        bx(one()),
                        bx(call(
                            Func::Sqrt,
                            &Sub(bx(one()), bx(Pow(bx(x.clone()), bx(Num(2.0))))),
                        )),
                    ))),
                    Func::Atan => Div(
                        bx(one()),
                        bx(Add(bx(one()), bx(Pow(bx(x.clone()), bx(Num(2.0)))))),
                    ),
                    Func::Atan2 | Func::Min | Func::Max | Func::Pow => {
                        let y = &args[1];
                        let dy = y.d(i);
                        return match f {
                            // atan2(y, x) with arguments (a, b): (b·a' − a·b')/(a² + b²)
                            Func::Atan2 => Div(
                                bx(Sub(
                                    bx(Mul(bx(y.clone()), bx(dx))),
                                    bx(Mul(bx(x.clone()), bx(dy))),
                                )),
                                bx(Add(
                                    bx(Pow(bx(x.clone()), bx(Num(2.0)))),
                                    bx(Pow(bx(y.clone()), bx(Num(2.0)))),
                                )),
                            ),
                            Func::Pow => Pow(bx(x.clone()), bx(y.clone())).d(i),
                            // min/max: the derivative of the active branch (a subgradient at ties).
                            Func::Min => Add(
                                bx(Mul(bx(step_le(x, y)), bx(dx))),
                                bx(Mul(bx(Sub(bx(one()), bx(step_le(x, y)))), bx(dy))),
                            ),
                            _ => Add(
                                bx(Mul(bx(step_le(y, x)), bx(dx))),
                                bx(Mul(bx(Sub(bx(one()), bx(step_le(y, x)))), bx(dy))),
                            ),
                        };
                    }
                };
                Mul(bx(outer), bx(dx))
            }
        }
    }

    /// Folds constants and removes additions of 0 and multiplications by 0 or 1.
    ///
    /// Constant subtrees fold completely first, by IEEE arithmetic, so `0*e` and `0/e`
    /// become 0 only where `e` depends on a variable (as in symbolic algebra, which
    /// takes 0·e = 0 without asking whether e is finite).
    pub fn simplify(self) -> Expr {
        use Expr::*;
        match self {
            Neg(a) => match a.simplify() {
                Num(x) => Num(-x),
                Neg(b) => *b,
                a => Neg(a.into()),
            },
            Add(a, b) => match (a.simplify(), b.simplify()) {
                (Num(x), Num(y)) => Num(x + y),
                (Num(z), e) | (e, Num(z)) if z == 0.0 => e,
                (a, b) => Add(a.into(), b.into()),
            },
            Sub(a, b) => match (a.simplify(), b.simplify()) {
                (Num(x), Num(y)) => Num(x - y),
                (e, Num(z)) if z == 0.0 => e,
                (Num(z), e) if z == 0.0 => Neg(e.into()),
                (a, b) => Sub(a.into(), b.into()),
            },
            Mul(a, b) => match (a.simplify(), b.simplify()) {
                (Num(x), Num(y)) => Num(x * y),
                (Num(z), _) | (_, Num(z)) if z == 0.0 => Num(0.0),
                (Num(o), e) | (e, Num(o)) if o == 1.0 => e,
                (a, b) => Mul(a.into(), b.into()),
            },
            Div(a, b) => match (a.simplify(), b.simplify()) {
                // Constants fold with IEEE rules (1/0 = inf, 0/0 = NaN), so that the
                // solver reports them; 0/e = 0 only for an e that uses a variable.
                (Num(x), Num(y)) => Num(x / y),
                (Num(z), _) if z == 0.0 => Num(0.0),
                (e, Num(o)) if o == 1.0 => e,
                (a, b) => Div(a.into(), b.into()),
            },
            Pow(a, b) => match (a.simplify(), b.simplify()) {
                (Num(x), Num(y)) => Num(x.powf(y)),
                (_, Num(z)) if z == 0.0 => Num(1.0),
                (e, Num(o)) if o == 1.0 => e,
                (a, b) => Pow(a.into(), b.into()),
            },
            Call(f, args) => {
                let args: Vec<Expr> = args.into_iter().map(Expr::simplify).collect();
                if args.iter().all(|a| matches!(a, Num(_))) {
                    Num(Call(f, args).eval(&[]))
                } else {
                    Call(f, args)
                }
            }
            e => e,
        }
    }
}

/// 1 where a ≤ b, else 0, as an expression: (sign(b − a) + 1)/2 rounded up at ties,
/// built from max/min so that it stays inside the grammar.
fn step_le(a: &Expr, b: &Expr) -> Expr {
    use Expr::*;
    // min(1, max(0, (b − a)·∞)) would be the clean form; a large finite slope keeps it
    // finite: exact except within 1e-300 of a tie.
    Call(
        Func::Min,
        vec![
            Num(1.0),
            Call(
                Func::Max,
                vec![
                    Num(0.0),
                    Mul(
                        Box::new(Sub(Box::new(b.clone()), Box::new(a.clone()))),
                        Box::new(Num(1e300)),
                    ),
                ],
            ),
        ],
    )
}

impl Expr {
    /// The expression as source text that [`Expr::parse`] reads back, with variable `i`
    /// written as `vars[i]`: fully parenthesised, numbers in Rust's shortest
    /// round-trip form (a negative one in parentheses; ±∞ and NaN as ±1/0 and 0/0).
    ///
    /// ```
    /// use tangent_expr::Expr;
    /// let e = Expr::parse("x^2 - 3*sin(y)", &["x", "y"]).unwrap();
    /// let back = Expr::parse(&e.to_source(&["x", "y"]), &["x", "y"]).unwrap();
    /// assert_eq!(back.eval(&[1.5, 0.5]), e.eval(&[1.5, 0.5]));
    /// ```
    pub fn to_source(&self, vars: &[&str]) -> String {
        let mut out = String::new();
        self.write_source(vars, &mut out);
        out
    }

    fn write_source(&self, vars: &[&str], out: &mut String) {
        use std::fmt::Write;
        use Expr::*;
        let bin = |a: &Expr, op: &str, b: &Expr, out: &mut String| {
            out.push('(');
            a.write_source(vars, out);
            out.push_str(op);
            b.write_source(vars, out);
            out.push(')');
        };
        match self {
            Num(x) if x.is_nan() => out.push_str("(0/0)"),
            Num(x) if x.is_infinite() => out.push_str(if *x > 0.0 { "(1/0)" } else { "(-1/0)" }),
            Num(x) if x.is_sign_negative() => {
                let _ = write!(out, "(-{})", -x);
            }
            Num(x) => {
                let _ = write!(out, "{x}");
            }
            Var(i) => out.push_str(vars.get(*i).copied().unwrap_or("?")),
            Neg(a) => {
                out.push_str("(-");
                a.write_source(vars, out);
                out.push(')');
            }
            Add(a, b) => bin(a, " + ", b, out),
            Sub(a, b) => bin(a, " - ", b, out),
            Mul(a, b) => bin(a, " * ", b, out),
            Div(a, b) => bin(a, " / ", b, out),
            Pow(a, b) => bin(a, " ^ ", b, out),
            Call(g, args) => {
                out.push_str(g.name());
                out.push('(');
                for (k, a) in args.iter().enumerate() {
                    if k > 0 {
                        out.push_str(", ");
                    }
                    a.write_source(vars, out);
                }
                out.push(')');
            }
        }
    }
}

impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use Expr::*;
        match self {
            Num(x) => write!(f, "{x}"),
            Var(i) => write!(f, "${i}"),
            Neg(a) => write!(f, "(-{a})"),
            Add(a, b) => write!(f, "({a} + {b})"),
            Sub(a, b) => write!(f, "({a} - {b})"),
            Mul(a, b) => write!(f, "({a} * {b})"),
            Div(a, b) => write!(f, "({a} / {b})"),
            Pow(a, b) => write!(f, "({a} ^ {b})"),
            Call(g, args) => {
                write!(f, "{}(", g.name())?;
                for (k, a) in args.iter().enumerate() {
                    if k > 0 {
                        write!(f, ", ")?;
                    }
                    write!(f, "{a}")?;
                }
                write!(f, ")")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(s: &str) -> f64 {
        Expr::parse(s, &["x", "y"]).unwrap().eval(&[2.0, 3.0])
    }

    #[test]
    fn precedence_and_functions() {
        assert_eq!(ev("1 + 2 * 3"), 7.0);
        assert_eq!(ev("-x^2"), -4.0);
        assert_eq!(ev("2^3^2"), 512.0);
        assert_eq!(ev("2^-1"), 0.5);
        assert_eq!(ev(".5 + 1e-1 + 2E+1"), 20.6);
        assert_eq!(ev("min(x, y) + max(x, y) + pow(x, y)"), 13.0);
        assert!((ev("atan2(y, x)") - 3f64.atan2(2.0)).abs() < 1e-15);
        assert!(
            (ev("sin(pi/2) + cos(0) + ln(exp(1)) + log(1) + sqrt(abs(-4))") - 5.0).abs() < 1e-15
        );
        assert!(
            (ev("tanh(0) + sinh(0) + cosh(0) + asin(0) + acos(1) + atan(0) + tan(0)") - 1.0).abs()
                < 1e-15
        );
    }

    #[test]
    fn errors_name_the_token() {
        let e = Expr::parse("x + * y", &["x", "y"]).unwrap_err();
        assert_eq!((e.token.as_str(), e.position), ("*", 4));
        let e = Expr::parse("x + z", &["x", "y"]).unwrap_err();
        assert!(e.message.contains("unknown variable 'z'"));
        let e = Expr::parse("foo(x)", &["x"]).unwrap_err();
        assert!(e.message.contains("unknown function 'foo'"));
        let e = Expr::parse("(x + 1", &["x"]).unwrap_err();
        assert!(e.message.contains("expected ')'"));
        let e = Expr::parse("atan2(x)", &["x"]).unwrap_err();
        assert!(e.message.contains("takes 2"));
        let e = Expr::parse("x $ 2", &["x"]).unwrap_err();
        assert_eq!(e.token, "$");
        let e = Expr::parse("2*1e400", &[]).unwrap_err();
        assert_eq!((e.token.as_str(), e.position), ("1e400", 2));
        assert!(e.message.contains("out of range"));
        assert!(Expr::parse("", &[]).is_err());
        assert!(Expr::parse("x y", &["x", "y"]).is_err());
    }

    #[test]
    fn simplification_keeps_divisions_by_zero() {
        // Folding 0/0 to 0 once made `x' = 0/0` integrate quietly to x(t) = x(0).
        assert!(ev("0/0").is_nan());
        assert_eq!(ev("1/0"), f64::INFINITY);
        assert!(ev("0*(1/0)").is_nan());
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let vars = ["x", "y"];
        for s in [
            "x^3*y - sin(x*y)",
            "exp(-x)/(1 + y^2)",
            "atan2(y, x) + sqrt(x*x + y*y)",
            "x^y",
            "tanh(x) * ln(y) + abs(x - y)",
            "min(x, y) * max(x, 2*y)",
            "asin(x/4) + acos(y/5) + atan(x) + tan(y/4) + cosh(x) + sinh(y) + log10(x)",
        ] {
            let e = Expr::parse(s, &vars).unwrap();
            let p = [1.3, 0.7];
            for i in 0..2 {
                let d = e.derivative(i).eval(&p);
                let hh = 1e-6;
                let mut a = p;
                let mut b = p;
                a[i] += hh;
                b[i] -= hh;
                let fd = (e.eval(&a) - e.eval(&b)) / (2.0 * hh);
                assert!(
                    (d - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                    "{s} ∂{i}: {d} vs {fd}"
                );
            }
        }
    }

    use proptest::prelude::*;

    const VARS: [&str; 2] = ["x", "y"];

    /// Random expressions over x and y: every operator and function, constants
    /// including 0, −0, and huge and tiny ones.
    fn any_expr() -> impl Strategy<Value = Expr> {
        let leaf = prop_oneof![
            (0usize..2).prop_map(Expr::Var),
            prop_oneof![
                -1e3..1e3f64,
                Just(0.0),
                Just(-0.0),
                Just(1e300),
                Just(2.5e-300)
            ]
            .prop_map(Expr::Num),
        ];
        leaf.prop_recursive(5, 40, 2, |inner| {
            prop_oneof![
                inner.clone().prop_map(|a| Expr::Neg(Box::new(a))),
                (inner.clone(), inner.clone(), 0..5u8).prop_map(|(a, c, k)| {
                    let (a, c) = (Box::new(a), Box::new(c));
                    match k {
                        0 => Expr::Add(a, c),
                        1 => Expr::Sub(a, c),
                        2 => Expr::Mul(a, c),
                        3 => Expr::Div(a, c),
                        _ => Expr::Pow(a, c),
                    }
                }),
                (inner, 0..FUNCS.len()).prop_map(|(a, k)| {
                    let (_, f, n) = FUNCS[k];
                    Expr::Call(f, vec![a; n])
                }),
            ]
        })
    }

    /// The same value, any NaN for any NaN.
    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// Smooth expressions (no kinks, poles or domain edges on the reals), for the
    /// derivative check.
    fn smooth_expr() -> impl Strategy<Value = Expr> {
        let leaf = prop_oneof![
            (0usize..2).prop_map(Expr::Var),
            (-3.0..3.0f64).prop_map(Expr::Num)
        ];
        leaf.prop_recursive(4, 24, 2, |inner| {
            prop_oneof![
                (inner.clone(), inner.clone(), 0..3u8).prop_map(|(a, c, k)| {
                    let (a, c) = (Box::new(a), Box::new(c));
                    match k {
                        0 => Expr::Add(a, c),
                        1 => Expr::Sub(a, c),
                        _ => Expr::Mul(a, c),
                    }
                }),
                // a / (1 + c²): no pole.
                (inner.clone(), inner.clone()).prop_map(|(a, c)| {
                    let c2 = Expr::Mul(Box::new(c.clone()), Box::new(c));
                    Expr::Div(
                        Box::new(a),
                        Box::new(Expr::Add(Box::new(Expr::Num(1.0)), Box::new(c2))),
                    )
                }),
                (
                    inner,
                    prop_oneof![
                        Just(Func::Sin),
                        Just(Func::Cos),
                        Just(Func::Tanh),
                        Just(Func::Atan),
                        Just(Func::Sinh),
                        Just(Func::Cosh)
                    ]
                )
                    .prop_map(|(a, f)| Expr::Call(f, vec![a])),
            ]
        })
    }

    proptest! {
        #[test]
        fn printed_expressions_parse_back_to_the_same_function(
            e in any_expr(),
            x in -5.0..5.0f64,
            y in -5.0..5.0f64,
        ) {
            let e = e.simplify();
            let src = e.to_source(&VARS);
            let back = Expr::parse(&src, &VARS).unwrap_or_else(|err| panic!("{src}: {err:?}"));
            prop_assert!(same(back.eval(&[x, y]), e.eval(&[x, y])), "{}", src);
            // Printing is a fixed point after one round trip.
            let again = back.to_source(&VARS);
            prop_assert_eq!(Expr::parse(&again, &VARS).unwrap().to_source(&VARS), again);
        }

        #[test]
        fn symbolic_derivatives_match_central_differences(
            e in smooth_expr(),
            x in -2.0..2.0f64,
            y in -2.0..2.0f64,
        ) {
            let p = [x, y];
            for i in 0..2 {
                let d = e.derivative(i).eval(&p);
                // Central differences with h = 1e-5: truncation h²·|f'''|/6 and
                // round-off 1e-16·|f|/h stay within the bound for |f| < 1e4.
                let h = 1e-5;
                let (mut a, mut b) = (p, p);
                a[i] += h;
                b[i] -= h;
                let (fa, fb) = (e.eval(&a), e.eval(&b));
                prop_assume!(fa.abs() < 1e4 && fb.abs() < 1e4);
                let fd = (fa - fb) / (2.0 * h);
                prop_assert!(
                    (d - fd).abs() < 1e-5 * (1.0 + fd.abs() + e.eval(&p).abs()),
                    "{} d/d{}: {} vs {}", e.to_source(&VARS), VARS[i], d, fd
                );
            }
        }
    }
}
