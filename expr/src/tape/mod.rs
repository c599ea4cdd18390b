//! Expressions compiled to a flat register program: each node becomes one instruction
//! that writes its own register from registers written before it, and a node that
//! occurs more than once (across all the compiled expressions) is computed once.
//!
//! Evaluating a tape is a single loop over a slice of instructions, with no recursion,
//! no pointer chasing and no allocation: the tree walk of [`Expr::eval`] spent most of
//! its time on those. The arithmetic is the tree's, operation for operation, so a tape
//! returns the same bits as [`Expr::eval`] on every input (a NaN as a NaN: its sign
//! and payload are not specified).

mod fuse;

use crate::{Expr, Func};
use fuse::fuse;
use std::collections::HashMap;

/// One instruction: the operation and the registers it reads. Registers are numbered
/// variables first, then constants, then the instructions' results in order.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Neg(u32),
    Add(u32, u32),
    Sub(u32, u32),
    Mul(u32, u32),
    Div(u32, u32),
    /// The four with a constant on the right (`x + c`, …), or on the left of `−` and
    /// `/` (`c − x`, `c / x`): a constant operand read from the instruction itself.
    AddK(u32, f64),
    SubK(u32, f64),
    KSub(f64, u32),
    MulK(u32, f64),
    DivK(u32, f64),
    KDiv(f64, u32),
    /// x², as `x * x` (an exponent of exactly 2).
    Square(u32),
    /// An integer exponent below 64 in magnitude.
    Powi(u32, i32),
    /// A half exponent, ±(n + ½) below 8 in magnitude (`crate::half_pow`).
    HalfPow(u32, f64),
    /// A constant exponent that is none of these.
    Powf(u32, u32),
    /// An exponent known only at run time: chosen among the three as the tree does.
    Pow(u32, u32),
    Call1(Func, u32),
    Call2(Func, u32, u32),
    /// `outer(inner(a, b), c)`, or `outer(c, inner(a, b))` when the flag is set: an
    /// arithmetic instruction whose one reader is another, folded into it after
    /// compilation (the same two operations on the same operands, one dispatch).
    Fused(Bin, Bin, bool, u32, u32, u32),
}

/// The four arithmetic operations, as the parts of a [`Op::Fused`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Bin {
    Add,
    Sub,
    Mul,
    Div,
}

impl Bin {
    #[inline(always)]
    fn apply(self, x: f64, y: f64) -> f64 {
        match self {
            Bin::Add => x + y,
            Bin::Sub => x - y,
            Bin::Mul => x * y,
            Bin::Div => x / y,
        }
    }
}

/// The key an instruction is shared under.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Key {
    Unary(u8, u32),
    Binary(u8, u32, u32),
    Powi(u32, i32),
    Call(Func, u32, u32),
    /// An operation with a constant operand, by the constant's bits.
    Constant(u8, u32, u64),
    Fused(Bin, Bin, bool, u32, u32, u32),
}

impl Op {
    fn key(self) -> Key {
        use Op::*;
        match self {
            Neg(a) => Key::Unary(0, a),
            Square(a) => Key::Unary(1, a),
            Add(a, b) => Key::Binary(0, a, b),
            Sub(a, b) => Key::Binary(1, a, b),
            Mul(a, b) => Key::Binary(2, a, b),
            Div(a, b) => Key::Binary(3, a, b),
            Powf(a, b) => Key::Binary(4, a, b),
            Pow(a, b) => Key::Binary(5, a, b),
            Powi(a, n) => Key::Powi(a, n),
            AddK(a, c) => Key::Constant(0, a, c.to_bits()),
            SubK(a, c) => Key::Constant(1, a, c.to_bits()),
            KSub(c, a) => Key::Constant(2, a, c.to_bits()),
            MulK(a, c) => Key::Constant(3, a, c.to_bits()),
            DivK(a, c) => Key::Constant(4, a, c.to_bits()),
            KDiv(c, a) => Key::Constant(5, a, c.to_bits()),
            HalfPow(a, y) => Key::Constant(6, a, y.to_bits()),
            Call1(f, a) => Key::Call(f, a, u32::MAX),
            Call2(f, a, b) => Key::Call(f, a, b),
            // Never looked up (folding runs after sharing); keyed only to be total.
            Fused(i, o, r, a, b, c) => Key::Fused(i, o, r, a, b, c),
        }
    }
}

/// Expressions compiled for fast repeated evaluation.
///
/// ```
/// use tangent_expr::{Expr, Tape};
/// let f = Expr::parse("x*y + sin(x*y)", &["x", "y"]).unwrap();
/// let g = Expr::parse("(x*y)^2", &["x", "y"]).unwrap();
/// let tape = Tape::compile(&[f.clone(), g.clone()], 2);
/// let (mut scratch, mut out) = (Vec::new(), [0.0; 2]);
/// tape.eval(&[0.5, 3.0], &mut scratch, &mut out);
/// assert_eq!(out, [f.eval(&[0.5, 3.0]), g.eval(&[0.5, 3.0])]);
/// ```
#[derive(Debug, Clone)]
pub struct Tape {
    /// Which compilation this is, so that a register file knows its tape.
    id: u64,
    /// Variable slots: registers `0..slots`.
    slots: usize,
    /// Constants: the registers after the variables.
    consts: Vec<f64>,
    ops: Vec<Op>,
    /// The register holding each compiled expression's value.
    outputs: Vec<u32>,
}

impl Tape {
    /// Compiles `exprs` over `slots` variable slots (a variable past them reads as
    /// NaN, as in [`Expr::eval`] with a short slice).
    pub fn compile(exprs: &[Expr], slots: usize) -> Tape {
        // Constants are numbered after the variables, so they are collected first.
        let mut consts = Consts::default();
        exprs.iter().for_each(|e| consts.collect(e, slots));
        consts.number(slots);
        let mut c = Compiler {
            ops: Vec::new(),
            seen: HashMap::new(),
            slots,
            first: slots + consts.values.len(),
            consts,
        };
        let outputs: Vec<u32> = exprs.iter().map(|e| c.node(e)).collect();
        let first = c.first as u32;
        let konst = |v: f64| c.consts.reg(v);
        let (ops, outputs) = fuse(&c.ops, &outputs, first, konst);
        static COMPILED: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        Tape {
            id: COMPILED.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            slots,
            consts: c.consts.values,
            ops,
            outputs,
        }
    }

    /// The number of instructions: the arithmetic nodes left after sharing.
    pub fn len(&self) -> usize {
        self.ops.len()
    }

    /// Whether the tape has no instructions (its expressions are variables and
    /// constants only).
    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }

    /// The number of compiled expressions.
    pub fn outputs(&self) -> usize {
        self.outputs.len()
    }

    /// Evaluates every compiled expression at the variable values `vars` into `out`
    /// (as many as both hold). `scratch` holds the registers: it grows on the first
    /// call and is reused after, so a caller that keeps it allocates nothing. A caller
    /// that evaluates often keeps a [`Registers`] instead ([`Tape::run`]), which
    /// spares the copy of the variables and constants.
    pub fn eval(&self, vars: &[f64], scratch: &mut Vec<f64>, out: &mut [f64]) {
        let total = self.file_len();
        if scratch.len() < total {
            scratch.resize(total, 0.0);
        }
        let r = &mut scratch[..total];
        let given = vars.len().min(self.slots);
        r[..given].copy_from_slice(&vars[..given]);
        r[given..self.slots].fill(f64::NAN);
        r[self.slots..self.slots + self.consts.len()].copy_from_slice(&self.consts);
        self.execute(r, out);
    }

    /// A register file for [`Tape::run`]: the variables (NaN until set), the
    /// constants, room for every instruction.
    pub fn registers(&self) -> Registers {
        let mut values = vec![f64::NAN; self.slots];
        values.extend_from_slice(&self.consts);
        values.resize(self.file_len(), 0.0);
        Registers {
            tape: self.id,
            slots: self.slots,
            values,
        }
    }

    /// Evaluates every compiled expression at the variables set in `regs` (through
    /// [`Registers::vars`]) into `out`. Registers made by another tape are made afresh
    /// for this one first, their variables lost (so every output is NaN).
    pub fn run(&self, regs: &mut Registers, out: &mut [f64]) {
        if regs.tape != self.id {
            *regs = self.registers();
        }
        self.execute(&mut regs.values, out);
    }

    fn execute(&self, r: &mut [f64], out: &mut [f64]) {
        let ran = match self.file_len() {
            64 => self.execute_fixed::<64>(r),
            256 => self.execute_fixed::<256>(r),
            _ => false,
        };
        if !ran {
            let first = self.slots + self.consts.len();
            for (k, &op) in self.ops.iter().enumerate() {
                let v = step(op, |i| r[i as usize]);
                r[first + k] = v;
            }
        }
        for (o, &reg) in out.iter_mut().zip(&self.outputs) {
            *o = r[reg as usize];
        }
    }

    /// The instructions on a register file of exactly N registers (a power of two at
    /// least the tape's count): every index is taken modulo N, a mask that keeps each
    /// access in bounds by construction, so none is checked. The indices are below N
    /// already, so the mask changes none of them. False, having done nothing, when
    /// `r` is shorter than N.
    fn execute_fixed<const N: usize>(&self, r: &mut [f64]) -> bool {
        let Some(r) = r
            .get_mut(..N)
            .and_then(|r| <&mut [f64; N]>::try_from(r).ok())
        else {
            return false;
        };
        let first = self.slots + self.consts.len();
        for (k, &op) in self.ops.iter().enumerate() {
            let v = step(op, |i| r[i as usize % N]);
            r[(first + k) % N] = v;
        }
        true
    }

    /// Registers a register file holds: room for every register, rounded up to the
    /// fixed file ([`Tape::execute_fixed`]) a tape of up to 256 registers runs on.
    fn file_len(&self) -> usize {
        match self.slots + self.consts.len() + self.ops.len() {
            n if n <= 64 => 64,
            n if n <= 256 => 256,
            n => n,
        }
    }
}

/// The registers of one [`Tape`]: its variables, which the caller sets, then its
/// constants and results.
#[derive(Debug, Clone)]
pub struct Registers {
    tape: u64,
    slots: usize,
    values: Vec<f64>,
}

impl Registers {
    /// The variable slots, to be set before [`Tape::run`]; they keep their values
    /// between runs.
    pub fn vars(&mut self) -> &mut [f64] {
        &mut self.values[..self.slots]
    }
}

/// One instruction's value from the registers before it, read through `g`.
#[inline(always)]
fn step(op: Op, g: impl Fn(u32) -> f64) -> f64 {
    match op {
        Op::Neg(a) => -g(a),
        Op::Add(a, b) => g(a) + g(b),
        Op::Sub(a, b) => g(a) - g(b),
        Op::Mul(a, b) => g(a) * g(b),
        Op::Div(a, b) => g(a) / g(b),
        Op::AddK(a, c) => g(a) + c,
        Op::SubK(a, c) => g(a) - c,
        Op::KSub(c, a) => c - g(a),
        Op::MulK(a, c) => g(a) * c,
        Op::DivK(a, c) => g(a) / c,
        Op::KDiv(c, a) => c / g(a),
        Op::Square(a) => g(a) * g(a),
        Op::Powi(a, n) => g(a).powi(n),
        Op::HalfPow(a, y) => crate::half_pow(g(a), y),
        Op::Powf(a, b) => g(a).powf(g(b)),
        Op::Pow(a, b) => crate::pow(g(a), g(b)),
        Op::Call1(f, a) => crate::call(f, g(a), f64::NAN),
        Op::Call2(f, a, b) => crate::call(f, g(a), g(b)),
        Op::Fused(inner, outer, right, a, b, c) => {
            let v = inner.apply(g(a), g(b));
            if right {
                outer.apply(g(c), v)
            } else {
                outer.apply(v, g(c))
            }
        }
    }
}

/// The distinct constants of the expressions, by their bits (so that 0.0 and −0.0,
/// or two NaNs of different payloads, stay apart), in order of first occurrence.
#[derive(Default)]
struct Consts {
    values: Vec<f64>,
    register: HashMap<u64, u32>,
}

impl Consts {
    fn add(&mut self, v: f64) {
        if let std::collections::hash_map::Entry::Vacant(e) = self.register.entry(v.to_bits()) {
            e.insert(self.values.len() as u32);
            self.values.push(v);
        }
    }

    /// Every constant a compiled node will read: numbers, the exponents the tape
    /// keeps as `powf` operands, and NaN for variables past the slots and missing
    /// arguments.
    fn collect(&mut self, e: &Expr, slots: usize) {
        match e {
            Expr::Num(v) => self.add(*v),
            Expr::Var(i) if *i >= slots => self.add(f64::NAN),
            Expr::Var(_) => {}
            Expr::Neg(a) => self.collect(a, slots),
            Expr::Add(a, b)
            | Expr::Sub(a, b)
            | Expr::Mul(a, b)
            | Expr::Div(a, b)
            | Expr::Pow(a, b) => {
                self.collect(a, slots);
                self.collect(b, slots);
            }
            Expr::Call(_, args) => {
                if args.is_empty() {
                    self.add(f64::NAN);
                }
                args.iter().for_each(|a| self.collect(a, slots));
            }
        }
    }

    /// Turns the indices into registers, after the `slots` variables.
    fn number(&mut self, slots: usize) {
        self.register.values_mut().for_each(|r| *r += slots as u32);
    }

    fn reg(&self, v: f64) -> u32 {
        self.register[&v.to_bits()]
    }
}

struct Compiler {
    ops: Vec<Op>,
    seen: HashMap<Key, u32>,
    slots: usize,
    consts: Consts,
    /// The register of the first instruction.
    first: usize,
}

impl Compiler {
    /// The register of `op`, emitting it unless an equal instruction exists.
    fn emit(&mut self, op: Op) -> u32 {
        let next = (self.first + self.ops.len()) as u32;
        let reg = *self.seen.entry(op.key()).or_insert(next);
        if reg == next {
            self.ops.push(op);
        }
        reg
    }

    fn node(&mut self, e: &Expr) -> u32 {
        match e {
            Expr::Num(v) => self.consts.reg(*v),
            Expr::Var(i) if *i < self.slots => *i as u32,
            Expr::Var(_) => self.consts.reg(f64::NAN),
            Expr::Neg(a) => {
                let a = self.node(a);
                self.emit(Op::Neg(a))
            }
            // IEEE addition and multiplication commute exactly, so `c + x` is `x + c`
            // (to the bit unless both are NaN, when the payload is the first's: a NaN
            // constant keeps its place).
            Expr::Add(a, b) => match (&**a, &**b) {
                (x, Expr::Num(c)) => self.with_constant(x, |x| Op::AddK(x, *c)),
                (Expr::Num(c), x) if !c.is_nan() => self.with_constant(x, |x| Op::AddK(x, *c)),
                _ => self.binary(a, b, Op::Add),
            },
            Expr::Mul(a, b) => match (&**a, &**b) {
                (x, Expr::Num(c)) => self.with_constant(x, |x| Op::MulK(x, *c)),
                (Expr::Num(c), x) if !c.is_nan() => self.with_constant(x, |x| Op::MulK(x, *c)),
                _ => self.binary(a, b, Op::Mul),
            },
            Expr::Sub(a, b) => match (&**a, &**b) {
                (x, Expr::Num(c)) => self.with_constant(x, |x| Op::SubK(x, *c)),
                (Expr::Num(c), x) => self.with_constant(x, |x| Op::KSub(*c, x)),
                _ => self.binary(a, b, Op::Sub),
            },
            Expr::Div(a, b) => match (&**a, &**b) {
                (x, Expr::Num(c)) => self.with_constant(x, |x| Op::DivK(x, *c)),
                (Expr::Num(c), x) => self.with_constant(x, |x| Op::KDiv(*c, x)),
                _ => self.binary(a, b, Op::Div),
            },
            Expr::Pow(a, b) => {
                let x = self.node(a);
                match **b {
                    // The tree's own choice (`crate::pow`), made once here.
                    Expr::Num(y) if y == 2.0 => self.emit(Op::Square(x)),
                    Expr::Num(y) if y.fract() == 0.0 && y.abs() < 64.0 => {
                        self.emit(Op::Powi(x, y as i32))
                    }
                    Expr::Num(y) if crate::half(y) => self.emit(Op::HalfPow(x, y)),
                    Expr::Num(y) => {
                        let y = self.consts.reg(y);
                        self.emit(Op::Powf(x, y))
                    }
                    _ => {
                        let y = self.node(b);
                        self.emit(Op::Pow(x, y))
                    }
                }
            }
            Expr::Call(f, args) => {
                let a = match args.first() {
                    Some(a) => self.node(a),
                    None => self.consts.reg(f64::NAN),
                };
                match args.get(1) {
                    Some(b) => {
                        let b = self.node(b);
                        self.emit(Op::Call2(*f, a, b))
                    }
                    None => self.emit(Op::Call1(*f, a)),
                }
            }
        }
    }

    fn with_constant(&mut self, x: &Expr, op: impl FnOnce(u32) -> Op) -> u32 {
        let x = self.node(x);
        self.emit(op(x))
    }

    fn binary(&mut self, a: &Expr, b: &Expr, op: fn(u32, u32) -> Op) -> u32 {
        let a = self.node(a);
        let b = self.node(b);
        self.emit(op(a, b))
    }
}
