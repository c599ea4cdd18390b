#!/usr/bin/env bash
# Every test: the Rust workspace, then the Python package built with maturin into a
# virtual environment (target/python-env) and tested with pytest, SciPy's own
# solve_ivp tests among them.
set -euo pipefail
cd "$(dirname "$0")/.."
# Unit and integration tests, then the doc tests. The examples stay out of the test
# build: the measuring programs in ode/examples take about two minutes of the two
# cores to compile, clippy checks every example, and CI builds and runs the three the
# crate docs show.
cargo test --workspace --profile ci --lib --bins --tests
cargo test --workspace --profile ci --doc
env="target/python-env"
if [ ! -x "$env/bin/python" ]; then
  python3 -m venv "$env"
fi
"$env/bin/python" -m pip install -q --disable-pip-version-check \
  "maturin>=1.5,<2" numpy scipy pytest "dask[distributed]"
# The ci profile: release optimisation without fat LTO (python/README.md).
(cd python && VIRTUAL_ENV="$PWD/../$env" PATH="$PWD/../$env/bin:$PATH" \
  maturin develop --profile ci --quiet)
# run_scene is compared with the command line that `cargo test` built.
TANGENT_BIN="$PWD/target/ci/tangent" "$env/bin/python" -m pytest -q python/tests
