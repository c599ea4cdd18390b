//! Symbolic derivatives and the simplifier that keeps them small.

use crate::{Expr, Func};

impl Expr {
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
            Mul(a, b) => {
                let (da, db) = (a.d(i), b.d(i));
                Add(bx(Mul(bx(da), b.clone())), bx(Mul(a.clone(), bx(db))))
            }
            Div(a, b) => {
                let (da, db) = (a.d(i), b.d(i));
                Div(
                    bx(Sub(bx(Mul(bx(da), b.clone())), bx(Mul(a.clone(), bx(db))))),
                    bx(Pow(b.clone(), bx(Num(2.0)))),
                )
            }
            _ => self.d_outer(i),
        }
    }

    /// The derivative of a power or a call: apart from [`Expr::d`] and never inlined
    /// into it, so that the frames of the recursion stay small (an expression may nest
    /// [`crate::MAX_DEPTH`] levels deep); the rules themselves are built after the
    /// recursion, in [`Expr::pow_rule`] and [`call_rule`].
    #[inline(never)]
    fn d_outer(&self, i: usize) -> Expr {
        use Expr::*;
        match self {
            Pow(a, b) => {
                let da = a.d(i);
                let db = b.uses(i).then(|| b.d(i));
                self.pow_rule(da, db)
            }
            Call(Func::Pow, args) => Pow(Box::new(args[0].clone()), Box::new(args[1].clone())).d(i),
            Call(f, args) => {
                let dx = args[0].d(i);
                let dy = matches!(f, Func::Atan2 | Func::Min | Func::Max).then(|| args[1].d(i));
                call_rule(*f, args, dx, dy)
            }
            _ => self.d(i),
        }
    }

    /// d(a^b) from a' and b' (`None`: b does not depend on the variable).
    #[inline(never)]
    fn pow_rule(&self, da: Expr, db: Option<Expr>) -> Expr {
        use Expr::*;
        let bx = |e: Expr| Box::new(e);
        let Pow(a, b) = self else {
            unreachable!("pow_rule of a power")
        };
        match db {
            // d(a^c) = c·a^(c−1)·a'
            None => Mul(
                bx(Mul(
                    b.clone(),
                    bx(Pow(a.clone(), bx(Sub(b.clone(), bx(Num(1.0)))))),
                )),
                bx(da),
            ),
            // d(a^b) = a^b·(b'·ln a + b·a'/a)
            Some(db) => Mul(
                bx(self.clone()),
                bx(Add(
                    bx(Mul(bx(db), bx(Call(Func::Ln, vec![(**a).clone()])))),
                    bx(Div(bx(Mul(b.clone(), bx(da))), a.clone())),
                )),
            ),
        }
    }
}

/// The chain rule for a call `f(args)` given the derivatives of its arguments (`dy`
/// for the two-argument functions).
#[inline(never)]
fn call_rule(f: Func, args: &[Expr], dx: Expr, dy: Option<Expr>) -> Expr {
    use Expr::*;
    let bx = |e: Expr| Box::new(e);
    let x = &args[0];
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
            let dy = dy.unwrap_or(Num(0.0));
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
                Func::Pow => unreachable!("pow(x, y) is differentiated as x^y"),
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

impl Expr {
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
