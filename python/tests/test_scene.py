"""run_scene against the command line: the same particle table, value for value."""

import os
import pathlib
import subprocess

import numpy as np
import pytest

from tangent_ode import run_scene

ROOT = pathlib.Path(__file__).resolve().parents[2]
TANGENT = pathlib.Path(os.environ.get("TANGENT_BIN", ROOT / "target" / "ci" / "tangent"))


@pytest.mark.skipif(not TANGENT.exists(), reason=f"no command-line binary at {TANGENT} (tools/test.sh builds it)")
def test_fountain_frames_equal_the_command_lines_csv(tmp_path):
    scene = ROOT / "scenes" / "fountain.toml"
    subprocess.run([str(TANGENT), "scene", "run", str(scene), "--out", str(tmp_path / "run")],
                   check=True, capture_output=True)
    with open(tmp_path / "run" / "particles.csv") as f:
        header = f.readline().strip().split(",")
    table = np.loadtxt(tmp_path / "run" / "particles.csv", delimiter=",", skiprows=1, ndmin=2)
    res = run_scene(str(scene))
    assert res.status == 0
    assert res.columns == header
    ours = np.concatenate(res.frames)
    # The CSV holds each value in its shortest round-trip form: parsed back, the same bits.
    assert ours.shape == table.shape
    assert np.array_equal(ours, table)
    assert len(res.frames) == len(res.t) and np.all(np.diff(res.t) > 0)


def test_scene_text_and_its_errors():
    text = """
[simulation]
duration = 1.0
fps = 10
integrator = "dopri5"
rtol = 1e-12

[[particle]]
position = [0.0, 1.0, 0.0]
velocity = [1.0, 0.0, 0.0]

[[force]]
kind = "gravity"
g = [0.0, -9.81, 0.0]
"""
    res = run_scene(text)
    assert res.status == 0 and len(res.frames) == 11
    last = res.frames[-1][0]
    x, y = last[res.columns.index("x")], last[res.columns.index("y")]
    assert abs(x - 1.0) < 1e-9 and abs(y - (1.0 - 9.81 / 2)) < 1e-9
    with pytest.raises(ValueError, match="line"):
        run_scene(text.replace("fps = 10", "fps = -1"))
