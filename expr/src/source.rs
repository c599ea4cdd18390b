//! Expressions written back as source text.

use crate::Expr;
use std::fmt;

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
