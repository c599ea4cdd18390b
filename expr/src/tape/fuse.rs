//! The fold pass over a compiled tape: an arithmetic instruction whose one reader is
//! arithmetic becomes part of that reader ([`Op::Fused`]), two operations a dispatch.

use super::{Bin, Op};

impl Op {
    /// The instruction as one of the four operations on two registers, with the
    /// register `konst` gives a constant operand (`x²` is `x · x`), if it is one.
    fn binary(self, konst: impl Fn(f64) -> u32) -> Option<(Bin, u32, u32)> {
        use Op::*;
        Some(match self {
            Add(a, b) => (Bin::Add, a, b),
            Sub(a, b) => (Bin::Sub, a, b),
            Mul(a, b) => (Bin::Mul, a, b),
            Div(a, b) => (Bin::Div, a, b),
            Square(a) => (Bin::Mul, a, a),
            AddK(a, c) => (Bin::Add, a, konst(c)),
            SubK(a, c) => (Bin::Sub, a, konst(c)),
            KSub(c, a) => (Bin::Sub, konst(c), a),
            MulK(a, c) => (Bin::Mul, a, konst(c)),
            DivK(a, c) => (Bin::Div, a, konst(c)),
            KDiv(c, a) => (Bin::Div, konst(c), a),
            _ => return None,
        })
    }

    /// The registers the instruction reads, in a fixed order.
    fn reads(self, mut read: impl FnMut(u32)) {
        use Op::*;
        match self {
            Neg(a)
            | AddK(a, _)
            | SubK(a, _)
            | KSub(_, a)
            | MulK(a, _)
            | DivK(a, _)
            | KDiv(_, a)
            | Square(a)
            | Powi(a, _)
            | HalfPow(a, _)
            | Call1(_, a) => read(a),
            Add(a, b)
            | Sub(a, b)
            | Mul(a, b)
            | Div(a, b)
            | Powf(a, b)
            | Pow(a, b)
            | Call2(_, a, b) => {
                read(a);
                read(b);
            }
            Fused(_, _, _, a, b, c) => {
                read(a);
                read(b);
                read(c);
            }
        }
    }

    /// The instruction with every register read mapped through `map`.
    fn renumbered(self, map: impl Fn(u32) -> u32) -> Op {
        use Op::*;
        match self {
            Neg(a) => Neg(map(a)),
            Add(a, b) => Add(map(a), map(b)),
            Sub(a, b) => Sub(map(a), map(b)),
            Mul(a, b) => Mul(map(a), map(b)),
            Div(a, b) => Div(map(a), map(b)),
            AddK(a, c) => AddK(map(a), c),
            SubK(a, c) => SubK(map(a), c),
            KSub(c, a) => KSub(c, map(a)),
            MulK(a, c) => MulK(map(a), c),
            DivK(a, c) => DivK(map(a), c),
            KDiv(c, a) => KDiv(c, map(a)),
            Square(a) => Square(map(a)),
            Powi(a, n) => Powi(map(a), n),
            HalfPow(a, y) => HalfPow(map(a), y),
            Powf(a, b) => Powf(map(a), map(b)),
            Pow(a, b) => Pow(map(a), map(b)),
            Call1(f, a) => Call1(f, map(a)),
            Call2(f, a, b) => Call2(f, map(a), map(b)),
            Fused(i, o, r, a, b, c) => Fused(i, o, r, map(a), map(b), map(c)),
        }
    }
}

/// Folds each arithmetic instruction whose result has exactly one reader, itself
/// arithmetic, into that reader ([`Op::Fused`]), and renumbers the registers after
/// `first` (the instructions') to close the gaps. Registers are written once, so the
/// folded instruction's operands still hold their values where its reader stands; the
/// arithmetic is unchanged operation for operation, and so are the bits. A fused
/// instruction is not folded again: one dispatch does at most two operations.
pub(super) fn fuse(
    ops: &[Op], outputs: &[u32], first: u32, konst: impl Fn(f64) -> u32,
) -> (Vec<Op>, Vec<u32>) {
    let index = |r: u32| r.checked_sub(first).map(|k| k as usize);
    let mut readers = vec![0usize; ops.len()];
    let mut count = |r: u32| {
        if let Some(k) = index(r) {
            readers[k] += 1;
        }
    };
    ops.iter().for_each(|op| op.reads(&mut count));
    outputs.iter().for_each(|&r| count(r));
    // The instructions as written: None where folded into a later one.
    let mut written: Vec<Option<Op>> = ops.iter().map(|&op| Some(op)).collect();
    for j in 0..ops.len() {
        let Some((outer, x, y)) = ops[j].binary(&konst) else {
            continue;
        };
        // x² reads its operand twice, as both x and y: that is no single reader.
        if x == y {
            continue;
        }
        // An operand another instruction computes for this one alone, and that is not
        // fused itself (one dispatch does at most two operations).
        let inner = |r: u32| {
            let k = index(r)?;
            match written[k] {
                Some(Op::Fused(..)) | None => None,
                Some(op) if readers[k] == 1 => op.binary(&konst).map(|(b, p, q)| (k, b, p, q)),
                Some(_) => None,
            }
        };
        let fused = match (inner(x), inner(y)) {
            (Some((k, b, p, q)), _) => Some((k, Op::Fused(b, outer, false, p, q, y))),
            (None, Some((k, b, p, q))) => Some((k, Op::Fused(b, outer, true, p, q, x))),
            (None, None) => None,
        };
        if let Some((k, op)) = fused {
            written[k] = None;
            written[j] = Some(op);
        }
    }
    // The new register of each old instruction register (a folded one has none: its
    // only reader no longer reads it).
    let mut new = vec![u32::MAX; ops.len()];
    let mut next = first;
    for (k, w) in written.iter().enumerate() {
        if w.is_some() {
            new[k] = next;
            next += 1;
        }
    }
    let map = |r: u32| index(r).map_or(r, |k| new[k]);
    let ops = written
        .into_iter()
        .flatten()
        .map(|op| op.renumbered(map))
        .collect();
    (ops, outputs.iter().map(|&r| map(r)).collect())
}
