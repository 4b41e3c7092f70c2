"""Result: reading a result file through the library (no h5py)."""

import json

import numpy as np
import pytest

import sphsoil
from conftest import compression_case


@pytest.fixture(scope="module")
def result_file(tmp_path_factory):
    path = str(tmp_path_factory.mktemp("result") / "r.h5")
    with sphsoil.Simulation(compression_case(0.2, frame_interval=0.1), output=path) as sim:
        sim.run()
        expect = {"series": sim.series_dict(), "stress": sim.field("stress"), "steps": sim.step}
    return path, expect


def test_reads_frames_series_and_case(result_file):
    path, expect = result_file
    with sphsoil.Result(path) as r:
        assert r.particle_count == 297
        assert r.frame_count == 3  # t = 0, 0.1, 0.2
        t, step = r.frame_time(-1)
        assert t == pytest.approx(0.2) and step == expect["steps"]
        assert r.frame_time(0) == (0.0, 0)
        np.testing.assert_allclose(r.frame_times, [0, 0.1, 0.2], atol=2e-4)  # the first step at or past each 0.1 s
        assert r.series_names == list(expect["series"])
        for name, values in expect["series"].items():
            assert np.array_equal(r.series(name), values)
        assert np.array_equal(r.field("stress", -1), expect["stress"])
        assert r.field("stress", 0).shape == (297, 4)
        assert np.all(r.field("stress", 0) == 0.0)  # no gravity: unstressed at t = 0
        assert r.field("density").shape == (297,)
        buf = np.empty((297, 2))
        assert r.field("position", 1, out=buf) is buf
        case = r.case
        assert case["stages"][0]["duration"] == 0.2
        assert json.loads(r.case_json) == case
        assert r.version == sphsoil.library_version
        assert r.stop_reason == "finished"


def test_reader_errors(result_file, tmp_path):
    path, _ = result_file
    with sphsoil.Result(path) as r:
        with pytest.raises(sphsoil.SphsoilError) as e:
            r.field("stress", 3)
        assert e.value.status == sphsoil.Status.ERR_RANGE and "3 frames" in str(e.value)
        with pytest.raises(sphsoil.NotFoundError, match="no frame field \"strain\""):
            r.field("strain")  # in memory only, not in frames
        with pytest.raises(sphsoil.NotFoundError):
            r.series("axial_strain")
    with pytest.raises(sphsoil.SphsoilError) as e:
        sphsoil.Result(tmp_path / "missing.h5")
    assert "missing.h5" in str(e.value)
    bogus = tmp_path / "bogus.h5"
    bogus.write_text("not HDF5")
    with pytest.raises(sphsoil.SphsoilError):
        sphsoil.Result(bogus)


def test_cut_short_file_is_reported(tmp_path):
    """A run killed before it closed its file: Result says so (the library's
    status ERR_CUT_SHORT) and reads it only when told to."""
    import os
    import signal
    import subprocess
    import time

    from conftest import CASES, SPHSOIL_BIN

    path = str(tmp_path / "killed.h5")
    p = subprocess.Popen([SPHSOIL_BIN, "run", os.path.join(CASES, "compression_case1.json"),
                          "-o", path, "--threads", "1", "--quiet"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.monotonic()
    while p.poll() is None and time.monotonic() - t0 < 60 and (
            not os.path.exists(path) or os.path.getsize(path) < 1200000):
        time.sleep(0.01)
    assert p.poll() is None, "the run ended before it could be killed"
    p.send_signal(signal.SIGKILL)
    p.wait()
    with pytest.raises(sphsoil.SphsoilError) as e:
        sphsoil.Result(path)
    assert e.value.status == sphsoil.Status.ERR_CUT_SHORT and "cut short" in str(e.value)
    with sphsoil.Result(path, allow_cut_short=True) as r:
        assert r.cut_short and r.stop_reason == "running" and r.frame_count >= 2
        assert r.field("stress", 1).shape == (297, 4)
