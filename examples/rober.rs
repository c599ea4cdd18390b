//! ROBER (Robertson's chemical kinetics, stiff) with its analytic Jacobian given as a
//! closure beside f, solved with Radau5 and checked against the published end values
//! (the Bari test set's, as `ode::problems::rober_problem` holds them).
//!
//! `cargo run --release --example rober`

use ode::{solve, Method, Options, Problem};

fn main() -> Result<(), ode::SolveError> {
    let mut p = Problem::new(
        |_t, y: &Vec<f64>, dy: &mut Vec<f64>| {
            dy[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
            dy[2] = 3e7 * y[1] * y[1];
            dy[1] = -dy[0] - dy[2];
        },
        0.0,
        1e11,
        vec![1.0, 0.0, 0.0],
    )
    .jacobian(|_t, y: &Vec<f64>, j: &mut [f64]| {
        // Column-major: j[col * 3 + row] = ∂f_row/∂y_col (zeroed before the call).
        (j[0], j[1]) = (-0.04, 0.04);
        (j[3], j[4], j[5]) = (1e4 * y[2], -1e4 * y[2] - 6e7 * y[1], 6e7 * y[1]);
        (j[6], j[7]) = (1e4 * y[1], -1e4 * y[1]);
    })
    .autonomous();
    let sol = solve(
        &mut p,
        Method::by_name("radau5")?,
        &Options::tol(1e-10, 1e-14),
    )
    .map_err(|f| f.error)?;
    let y = &sol.y[0];
    // The shared metric max |y_i − ref_i| / (|ref_i| + 1e-6) against the Bari test set.
    let err = ode::problems::rober_problem()
        .error(y)
        .expect("ROBER has a reference");
    println!("y(1e11) = {y:?}\nrelative error {err:.1e}, {:?}", sol.stats);
    assert!(err < 1e-6, "error {err:e} against the reference");
    assert!(sol.stats.jac_evals > 0 && sol.stats.rhs_evals < 20_000);
    Ok(())
}
