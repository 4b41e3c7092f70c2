"""The examples in python/examples/: the compression test plotted with
matplotlib, and the friction-angle study, whose five peaks must lie within
the compression tests' tolerance of the closed form and be bitwise the same
on the local process pool and on a Dask LocalCluster of two worker
processes started here."""

import importlib.util
import os
import subprocess
import sys

import numpy as np

from conftest import PKG, need

EXAMPLES = os.path.join(PKG, "examples")


def load_example(name):
    spec = importlib.util.spec_from_file_location(name, os.path.join(EXAMPLES, name + ".py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_compression_example_plots_both_curves(tmp_path):
    need("matplotlib")
    png = tmp_path / "c.png"
    p = subprocess.run([sys.executable, os.path.join(EXAMPLES, "compression.py"), "--duration",
                        "0.5", "--output", str(tmp_path / "c.h5"), "-o", str(png)],
                       capture_output=True, text=True, cwd=str(tmp_path))
    assert p.returncode == 0, p.stderr
    assert "peak axial stress" in p.stdout and "closed form 34641 Pa" in p.stdout
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20000
    # and from the result file it wrote, the same numbers
    again = subprocess.run([sys.executable, os.path.join(EXAMPLES, "compression.py"), "--result",
                            str(tmp_path / "c.h5"), "-o", str(tmp_path / "r.png")],
                           capture_output=True, text=True, cwd=str(tmp_path))
    assert again.returncode == 0, again.stderr
    assert again.stdout.splitlines()[0] == p.stdout.splitlines()[0]


def test_friction_study_within_tolerance_and_the_same_on_pool_and_dask(tmp_path):
    distributed = need("distributed")
    ex = load_example("friction_study")
    import json

    with open(ex.CASE) as f:
        material = json.load(f)["materials"][0]
    local = ex.make_study(tmp_path / "local").run(max_workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        dask = ex.make_study(tmp_path / "dask").run(scheduler=cluster.scheduler_address)
    text, ok = ex.report(local, material)
    print(f"\n{text}\nlocal pool (2 workers) {local.wall_seconds:.1f} s, "
          f"Dask LocalCluster (2 workers) {dask.wall_seconds:.1f} s")
    assert ok, text
    assert len(local) == 5 and local.statuses == ["ok"] * 5
    assert list(local.parameter(ex.PHI)) == ex.ANGLES
    for col in ("peak", "travel_at_peak"):
        a, b = local.values(col), dask.values(col)
        assert np.array_equal(a.view(np.uint64), b.view(np.uint64)), col
    # each peak comes before the shortened run ends
    assert np.all(local.values("travel_at_peak") < 0.9 * 0.01)
    assert np.all(np.diff(local.values("peak")) > 0)
