#!/usr/bin/env bash
# How long the viewer takes to open a large run: 100,920 particles (an fcc lattice,
# thermal velocities, falling onto a plane) over 301 frames. Writes the run and its
# page under target/viewer-load/ (particles.csv is about 3 GB), then opens the page in
# headless Chromium and prints when the first frame was drawn and when every frame was
# loaded, as the page logs them. Not part of CI: a measurement.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=target/viewer-load
mkdir -p "$dir"
cat > "$dir/big.toml" <<'TOML'
[simulation]
duration = 10.0
fps = 30
substeps = 1
integrator = "symplectic-euler"
seed = 5
max_particles = 200000

[[lattice]]
kind = "fcc"
cells = [29, 29, 30]
density = 0.8442
temperature = 1.0
origin = [0, 10, 0]

[[force]]
kind = "gravity"
g = [0, -9.81, 0]

[[collider]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
restitution = 0.6

[render]
view = "perspective"
point_size = 1
TOML
cargo build --release -q
/usr/bin/time -f "scene run: %e s" target/release/tangent scene run "$dir/big.toml" --out "$dir/run"
/usr/bin/time -f "scene view: %e s" target/release/tangent scene view "$dir/run"
ls -l "$dir/run/particles.csv" "$dir/run/view.html"
page="$(realpath "$dir/run/view.html")"
for frame in 0 150; do
  rm -rf "$dir/profile"
  /usr/bin/time -f "chromium (#frame=$frame, whole page): %e s" timeout 300 "${TANGENT_CHROMIUM:-/usr/bin/chromium}" \
    --headless --no-sandbox --disable-gpu --use-angle=swiftshader --enable-unsafe-swiftshader \
    --disable-background-networking --disable-component-update --disable-sync --no-first-run \
    --enable-logging=stderr --v=0 --hide-scrollbars --window-size=800,600 --virtual-time-budget=60000 \
    --user-data-dir="$dir/profile" --screenshot="$dir/shot-$frame.png" "file://$page#frame=$frame" 2>&1 \
    | grep -o '"tangent-viewer[^"]*"\|chromium.*' || true
done
