//! A solve gives the same bits on a static array as on a `Vec`: the command line and
//! the Python package dispatch states of up to 8 unknowns to arrays (`ode::by_size!`)
//! and promise that their results do not depend on it. Every first-order method, on
//! reference problems of 1 to 8 unknowns, every accepted step compared.

use ode::{problems, solve, FromSlice, Method, Options, Output};

/// Every accepted step's (t, y) and the counts, or the failure's message.
type Run = Result<(Vec<f64>, Vec<Vec<f64>>, [usize; 6]), String>;

fn run<S: FromSlice<f64>>(p: &problems::Reference, m: Method, o: &Options<f64>) -> Run {
    let mut pr = ode::Problem::from_system(p.full_system(), p.t0, p.t1, S::from_slice(&p.y0));
    let s = solve(&mut pr, m, o).map_err(|f| f.error.to_string())?;
    let st = s.stats;
    let counts = [
        st.rhs_evals,
        st.jac_evals,
        st.lu_decomps,
        st.accepted,
        st.rejected,
        st.newton_iters,
    ];
    let ys = s.y.iter().map(|y| y.as_slice().to_vec()).collect();
    Ok((s.t, ys, counts))
}

/// The options for `m` on `p`: a loose tolerance, or 200 fixed steps over the span.
fn options(p: &problems::Reference, m: Method) -> Options<f64> {
    let mut o = Options::tol(1e-5, 1e-5 * p.eta)
        .with_stops(p.stops.to_vec())
        .with_output(Output::Steps);
    // A method that is not L-stable crawls over ROBER's span: its failure is compared
    // too, after a short while.
    o.steps.max_steps = 20_000;
    if !m.is_adaptive() {
        o.steps.h = Some((p.t1 - p.t0).abs() / 200.0);
    }
    o
}

#[test]
fn every_method_gives_the_same_bits_on_a_static_array_as_on_a_vec() {
    // Non-stiff problems for the explicit methods, stiff ones for the implicit.
    let nonstiff = ["decay", "oscillator", "aren"];
    let stiff = ["vdpol", "rober", "orego", "hires"];
    let (mut compared, mut solved) = (0, 0);
    let mut sizes = std::collections::BTreeSet::new();
    for m in Method::all() {
        let info = m.info();
        if info.system != "first-order" {
            continue;
        }
        let names: &[&str] = if info.implicit { &stiff } else { &nonstiff };
        for name in names {
            let p = problems::by_name(name).expect("a reference problem");
            let o = options(&p, m);
            let on_vec = run::<Vec<f64>>(&p, m, &o);
            let on_array = ode::by_size!(p.dim(), run(&p, m, &o));
            assert!(
                on_vec == on_array,
                "{} on {name}: a static array gave other numbers than a Vec",
                info.name
            );
            sizes.insert(p.dim());
            compared += 1;
            solved += on_vec.is_ok() as usize;
        }
    }
    // The arrays actually ran: sizes 1 to 8 among the problems, and every method.
    assert!(sizes.iter().all(|&n| (1..=8).contains(&n)), "{sizes:?}");
    assert!(sizes.len() >= 4, "{sizes:?}");
    assert!(
        compared >= 60 && solved + 5 >= compared,
        "{compared} solves compared, {solved} of them finished"
    );
}
