#!/usr/bin/env bash
# The scene viewer in a real browser: installs Debian's chromium when it is missing,
# then runs the ignored browser test (tests/cli/browser.rs), which screenshots the
# fountain's and the rope's pages at #frame=0 and #frame=60.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x "${TANGENT_CHROMIUM:-/usr/bin/chromium}" ]; then
  (apt-get update -qq && apt-get install -y -qq chromium) >/dev/null
fi
# --workspace: the features tools/test.sh built with, so nothing is rebuilt (with
# -p tangent-cli cargo resolves other features and rebuilds for minutes).
cargo test --workspace --profile ci --test cli browser -- --ignored
