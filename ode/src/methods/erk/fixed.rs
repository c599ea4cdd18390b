//! The step of the most used pairs (dopri5, tsit5, vern7, vern9, dop853) with their
//! coefficients known to the compiler, for states of fixed size: each stage's sum is
//! straight-line code over that stage's nonzero terms, the coefficients immediates,
//! the zeros gone at compile time, the loops over the state unrolled. The generic step
//! reads the same terms from a table at run time. On a small system whose f is cheap
//! that table walk is much of the step: Lorenz on `[f64; 3]` at rtol 1e-8 takes 18–30%
//! less time (dop853 21.5 → 17.7 ns an evaluation, dopri5 25.4 → 17.9); where f's own
//! latency dominates (AREN's square roots and divisions) 1–3% (2026-12-25).
//!
//! The arithmetic is the generic step's, term for term and in the same order, so both
//! give the same bits (a test compares them, and the golden corpus is unchanged).
//! States of run-time length (`Vec`, faer columns) keep the table: there the loops
//! over the state outweigh it, and the compiled steps are not built for them.

use super::{combine, finish, refines, Coeffs};
use crate::tableau::ButcherTableau;
use crate::{Real, State, System};

/// Rows a tableau's stages and weights take: A's (at most 16), b, b − b̂ and DOP853's
/// second estimate.
const ROWS: usize = 19;
/// Nonzero terms a row may have.
const WIDTH: usize = 16;

/// A tableau's rows with their zeros dropped: row r's terms are (j[r][m], a[r][m]) for
/// m < len[r]. Rows 0..s are A's, then b, b − b̂ and the second estimate.
#[derive(Clone, Copy)]
pub(crate) struct Sparse {
    j: [[usize; WIDTH]; ROWS],
    a: [[f64; WIDTH]; ROWS],
    len: [usize; ROWS],
    c: [f64; ROWS],
    stages: usize,
    fsal: bool,
    btilde: bool,
    low: bool,
}

const fn put(mut sp: Sparse, r: usize, row: &[f64]) -> Sparse {
    let (mut j, mut m) = (0, 0);
    while j < row.len() {
        if row[j] != 0.0 {
            sp.j[r][m] = j;
            sp.a[r][m] = row[j];
            m += 1;
        }
        j += 1;
    }
    sp.len[r] = m;
    sp
}

/// The rows of `tab` (evaluated at compile time; a tableau too wide fails the build).
pub(crate) const fn sparse(tab: &ButcherTableau) -> Sparse {
    let s = tab.rk.a.len();
    let mut sp = Sparse {
        j: [[0; WIDTH]; ROWS],
        a: [[0.0; WIDTH]; ROWS],
        len: [0; ROWS],
        c: [0.0; ROWS],
        stages: s,
        fsal: tab.fsal,
        btilde: tab.rk.btilde.is_some(),
        low: tab.btilde_low.is_some(),
    };
    let mut i = 0;
    while i < s {
        sp = put(sp, i, tab.rk.a[i]);
        sp.c[i] = tab.rk.c[i];
        i += 1;
    }
    sp = put(sp, s, tab.rk.b);
    if let Some(bt) = tab.rk.btilde {
        sp = put(sp, s + 1, bt);
    }
    if let Some(low) = tab.btilde_low {
        sp = put(sp, s + 2, low);
    }
    sp
}

/// A pair whose step is compiled with its coefficients.
pub(crate) trait Fixed {
    const SP: Sparse;
}

/// Row r of K's table as terms: always inlined with r a constant, so that the row's
/// length, indices and coefficients are constants in the sums that read it.
#[inline(always)]
fn terms<K: Fixed, T: Real>(r: usize) -> impl Iterator<Item = (usize, T)> + Clone {
    (0..K::SP.len[r]).map(move |m| (K::SP.j[r][m], T::lit(K::SP.a[r][m])))
}

/// [`super::step`] for the pair K: the same operations in the same order.
#[allow(clippy::too_many_arguments)]
fn step<K: Fixed, T: Real, S: State<T>, F: System<T, S>>(
    sys: &mut F, t: T, h: T, y: &S, ynew: &mut S, k: &mut [S], ytmp: &mut S, atol: &[T], rtol: T,
    evals: &mut usize,
) -> T {
    let s = K::SP.stages;
    // Stage by stage with the index a literal (a loop would leave it a variable).
    macro_rules! stages {
        ($($i:literal)*) => {$(
            if $i < s {
                combine(ytmp.as_mut_slice(), y.as_slice(), h, terms::<K, T>($i), &k[..$i]);
                if K::SP.fsal && $i == s - 1 {
                    ynew.copy_from(ytmp);
                }
                sys.rhs(t + T::lit(K::SP.c[$i]) * h, ytmp, &mut k[$i]);
                *evals += 1;
            }
        )*};
    }
    stages!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15);
    const { assert!(K::SP.stages <= 16) };
    finish(
        K::SP.fsal,
        terms::<K, T>(s),
        K::SP.btilde.then(|| terms::<K, T>(s + 1)),
        K::SP.low.then(|| terms::<K, T>(s + 2)),
        h,
        y,
        ynew,
        &k[..s],
        atol,
        rtol,
    )
}

macro_rules! fixed {
    ($($(#[$doc:meta])* $name:ident = $tab:path;)*) => {
        $(
            $(#[$doc])*
            pub(crate) struct $name;
            impl Fixed for $name {
                const SP: Sparse = sparse(&$tab);
            }
        )*

        /// Which step an explicit engine takes: a compiled pair's, or the table's.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub(crate) enum Kernel {
            /// The generic step over the coefficient table.
            Table,
            $($name,)*
        }

        impl Kernel {
            /// The compiled step of `tab` if it is one of the compiled pairs (the same
            /// coefficients, not just the name) and the scalar takes its f64
            /// coefficients as they are (a more precise one adds their remainders).
            pub(crate) fn of<T: Real>(tab: &ButcherTableau) -> Kernel {
                if refines::<T>() {
                    return Kernel::Table;
                }
                $(if same(tab, &$tab) {
                    return Kernel::$name;
                })*
                Kernel::Table
            }
        }

        /// One step by `kernel` (see [`super::step`]).
        #[allow(clippy::too_many_arguments)]
        #[inline]
        pub(crate) fn step_by<T: Real, S: State<T>, F: System<T, S>>(
            kernel: Kernel, co: &Coeffs<T>, sys: &mut F, t: T, h: T, y: &S, ynew: &mut S,
            k: &mut [S], ytmp: &mut S, atol: &[T], rtol: T, evals: &mut usize,
        ) -> T {
            // On a run-time length the table's loops cost little beside the state's,
            // and the compiled steps are not built for it.
            if S::FIXED_DIM.is_none() {
                return super::step(co, sys, t, h, y, ynew, k, ytmp, atol, rtol, evals);
            }
            match kernel {
                Kernel::Table => super::step(co, sys, t, h, y, ynew, k, ytmp, atol, rtol, evals),
                $(Kernel::$name => {
                    step::<$name, T, S, F>(sys, t, h, y, ynew, k, ytmp, atol, rtol, evals)
                })*
            }
        }
    };
}

fixed! {
    /// Dormand–Prince 5(4).
    Dopri5 = super::DOPRI5;
    /// Tsitouras 5(4).
    Tsit5 = super::TSIT5;
    /// Verner 7(6).
    Vern7 = super::VERN7;
    /// Verner 9(8).
    Vern9 = super::VERN9;
    /// Dormand–Prince 8(5,3).
    Dop853 = super::DOP853;
}

/// Whether two tableaux step alike: the same nodes, stages, weights and estimates.
fn same(a: &ButcherTableau, b: &ButcherTableau) -> bool {
    a.fsal == b.fsal
        && a.rk.c == b.rk.c
        && a.rk.a == b.rk.a
        && a.rk.b == b.rk.b
        && a.rk.btilde == b.rk.btilde
        && a.btilde_low == b.btilde_low
}

#[cfg(test)]
mod tests {
    use super::*;

    /// AREN's right-hand side, on static arrays as the benches run it.
    fn aren(_t: f64, y: &[f64; 4], dy: &mut [f64; 4]) {
        crate::problems::aren_problem_rhs(0.0, y, dy);
    }

    #[test]
    fn each_compiled_pair_steps_as_its_table_to_the_bit() {
        for (tab, kernel) in [
            (&super::super::DOPRI5, Kernel::Dopri5),
            (&super::super::TSIT5, Kernel::Tsit5),
            (&super::super::VERN7, Kernel::Vern7),
            (&super::super::VERN9, Kernel::Vern9),
            (&super::super::DOP853, Kernel::Dop853),
        ] {
            assert_eq!(Kernel::of::<f64>(tab), kernel, "{}", tab.rk.name);
            let co = Coeffs::<f64>::new(tab);
            let mut sys: fn(f64, &[f64; 4], &mut [f64; 4]) = aren;
            let atol = [1e-9; 4];
            let run = |kernel: Kernel, sys: &mut fn(f64, &[f64; 4], &mut [f64; 4])| {
                // A few steps of growing size from AREN's start (the largest
                // rejected), the new state and error of each.
                let mut y = [0.994, 0.0, 0.0, -2.001585106379082];
                let mut out = Vec::new();
                for h in [1e-3, 1e-2, 3e-2, 0.1, 0.4] {
                    let mut k = vec![[0.0; 4]; co.ext_len];
                    sys(0.0, &y, &mut k[0]);
                    let (mut ynew, mut ytmp, mut evals) = ([0.0; 4], [0.0; 4], 0);
                    let err = step_by(
                        kernel, &co, sys, 0.0, h, &y, &mut ynew, &mut k, &mut ytmp, &atol, 1e-8,
                        &mut evals,
                    );
                    out.push((ynew.map(f64::to_bits), err.to_bits(), evals));
                    y = ynew;
                }
                out
            };
            let (compiled, table) = (run(kernel, &mut sys), run(Kernel::Table, &mut sys));
            assert_eq!(compiled, table, "{}", tab.rk.name);
            assert!(
                compiled.iter().any(|s| f64::from_bits(s.1) > 1.0),
                "{}: no rejection",
                tab.rk.name
            );
        }
        // Another tableau, or a more precise scalar, takes the table.
        assert_eq!(Kernel::of::<f64>(&super::super::RK4), Kernel::Table);
        assert_eq!(Kernel::of::<f64>(&super::super::BS3), Kernel::Table);
    }
}
