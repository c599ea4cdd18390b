//! Per-particle loops, on rayon's threads with the `parallel` feature. Each particle's
//! result is computed by the same code in the same order whatever the thread count, so
//! the output is identical to the bit with 1 or many threads; only large systems are
//! split (below the threshold the threads would cost more than they save).

/// Systems smaller than this run on the calling thread.
#[cfg_attr(not(feature = "parallel"), allow(dead_code))]
pub(crate) const PARALLEL_MIN: usize = 2048;

/// Calls `f(i, block_i)` for every block of `width` numbers of `out`.
pub(crate) fn for_each_block<F>(out: &mut [f64], width: usize, f: F)
where
    F: Fn(usize, &mut [f64]) + Sync + Send,
{
    #[cfg(feature = "parallel")]
    {
        if out.len() / width >= PARALLEL_MIN {
            use rayon::prelude::*;
            out.par_chunks_mut(width)
                .enumerate()
                .for_each(|(i, b)| f(i, b));
            return;
        }
    }
    out.chunks_mut(width).enumerate().for_each(|(i, b)| f(i, b));
}

/// Calls `f(i, slot_i)` for every slot of `width` entries of `out`, storing what it
/// returns in `counts[i]`.
pub(crate) fn for_each_slot<E, F>(out: &mut [E], width: usize, counts: &mut [u32], f: F)
where
    E: Send,
    F: Fn(usize, &mut [E]) -> u32 + Sync + Send,
{
    #[cfg(feature = "parallel")]
    {
        if counts.len() >= PARALLEL_MIN {
            use rayon::prelude::*;
            out.par_chunks_mut(width)
                .zip(counts.par_iter_mut())
                .enumerate()
                .for_each(|(i, (b, c))| *c = f(i, b));
            return;
        }
    }
    out.chunks_mut(width)
        .zip(counts.iter_mut())
        .enumerate()
        .for_each(|(i, (b, c))| *c = f(i, b));
}

/// Calls `f(i, item_i)` for every item, on rayon's threads with `parallel`.
pub(crate) fn for_each_item<E, F>(items: &mut [E], f: F)
where
    E: Send,
    F: Fn(usize, &mut E) + Sync + Send,
{
    for_each_item_with(items, || (), |_, i, e| f(i, e));
}

/// [`for_each_item`] with a scratch value per thread (made by `init`, reused from item
/// to item, so `f` must not let one item's leftovers change another's result).
pub(crate) fn for_each_item_with<E, W, I, F>(items: &mut [E], init: I, f: F)
where
    E: Send,
    I: Fn() -> W + Sync + Send,
    F: Fn(&mut W, usize, &mut E) + Sync + Send,
{
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        items
            .par_iter_mut()
            .enumerate()
            .for_each_init(&init, |w, (i, e)| f(w, i, e));
    }
    #[cfg(not(feature = "parallel"))]
    {
        let mut w = init();
        items
            .iter_mut()
            .enumerate()
            .for_each(|(i, e)| f(&mut w, i, e));
    }
}

/// Sorts distinct keys (the result is the same whichever sort runs).
pub(crate) fn sort_unstable<K: Ord + Send>(v: &mut [K]) {
    #[cfg(feature = "parallel")]
    {
        if v.len() >= PARALLEL_MIN {
            use rayon::prelude::*;
            v.par_sort_unstable();
            return;
        }
    }
    v.sort_unstable();
}

/// Whether `f(i)` holds for some i < n (on rayon's threads with `parallel`).
pub(crate) fn any<F: Fn(usize) -> bool + Sync + Send>(n: usize, f: F) -> bool {
    #[cfg(feature = "parallel")]
    {
        if n >= PARALLEL_MIN {
            use rayon::prelude::*;
            return (0..n).into_par_iter().any(f);
        }
    }
    (0..n).any(f)
}

/// `out[i] = f(i)` for every i (on rayon's threads with `parallel`).
pub(crate) fn fill<E: Send, F: Fn(usize) -> E + Sync + Send>(out: &mut [E], f: F) {
    #[cfg(feature = "parallel")]
    {
        if out.len() >= PARALLEL_MIN {
            use rayon::prelude::*;
            out.par_iter_mut().enumerate().for_each(|(i, e)| *e = f(i));
            return;
        }
    }
    out.iter_mut().enumerate().for_each(|(i, e)| *e = f(i));
}

/// Runs `op` compiled for the widest vector instructions this CPU has (AVX2 on x86-64
/// when present, by pulp's runtime dispatch), for loops the compiler vectorises. Only
/// the width changes: each lane does the same IEEE operations in the same order (no
/// fused multiply-adds are formed), so the result is the same to the bit as on the
/// baseline instructions. `op`'s `with_simd` and its hot callees must be
/// `#[inline(always)]` to be compiled inside the dispatched function (a closure is not
/// reliably inlined there).
#[inline(always)]
pub(crate) fn wide<Op: pulp::WithSimd>(op: Op) -> Op::Output {
    pulp::Arch::new().dispatch(op)
}
