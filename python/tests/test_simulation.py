"""Simulation: the same run from Python and from `sphsoil run` is bitwise
the same; fields and series land in numpy buffers; progress, stop (from the
callback and from another thread), set_field, unstable runs."""

import os
import subprocess
import threading
import time

import numpy as np
import pytest

import sphsoil
from conftest import compression_case

FRAME_FIELDS = ["position", "velocity", "displacement", "stress", "density", "plastic_strain",
                "shear_strain", "material", "kind"]


def same_bits(a, b):
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


@pytest.fixture(scope="module")
def c_and_python_runs(tmp_path_factory, sphsoil_bin, short_case_file):
    d = tmp_path_factory.mktemp("runs")
    c_out, py_out = str(d / "c.h5"), str(d / "py.h5")
    subprocess.run([sphsoil_bin, "run", short_case_file, "-o", c_out, "--threads", "1",
                    "--quiet"], check=True, capture_output=True)
    sim = sphsoil.Simulation(sphsoil.Case.from_file(short_case_file), threads=1, output=py_out)
    assert sim.run() == sphsoil.Status.OK
    sim.close_output()
    yield sim, c_out, py_out
    sim.close()


def test_python_run_is_bitwise_the_c_run(c_and_python_runs):
    sim, c_out, py_out = c_and_python_runs
    assert sim.finished and sim.stop_reason == "finished"
    with sphsoil.Result(c_out) as c, sphsoil.Result(py_out) as p:
        assert c.series_names == p.series_names == sim.series_names
        assert "axial_stress" in c.series_names
        for name in c.series_names:
            assert same_bits(c.series(name), p.series(name)), name
            assert same_bits(c.series(name), sim.series(name)), name
        assert c.frame_count == p.frame_count >= 7  # 0, 0.05, ..., 0.3 s
        assert same_bits(c.frame_times, p.frame_times)
        for frame in range(c.frame_count):
            for field in FRAME_FIELDS:
                assert same_bits(c.field(field, frame), p.field(field, frame)), (frame, field)
        # the state in memory at the end is the last frame
        for field in FRAME_FIELDS:
            assert same_bits(sim.field(field), c.field(field, -1)), field
        assert c.stop_reason == p.stop_reason == "finished"


def test_fields_are_read_into_the_given_buffer(c_and_python_runs):
    sim, _, _ = c_and_python_runs
    n = sim.particle_count
    assert n == 297
    stress = sim.field("stress")
    assert stress.shape == (n, 4) and stress.dtype == np.float64
    buf = np.full((n, 4), np.nan)
    got = sim.field("stress", out=buf)
    assert got is buf and same_bits(buf, stress)  # no copy: the library filled buf
    assert sim.field("density").shape == (n,)
    assert sim.field("strain").shape == (n, 3)
    with pytest.raises(ValueError, match="shape"):
        sim.field("stress", out=np.empty((n, 3)))
    with pytest.raises(ValueError, match="float64"):
        sim.field("stress", out=np.empty((n, 4), dtype=np.float32))
    with pytest.raises(sphsoil.SphsoilError, match="no particle field 'pressure'") as e:
        sim.field("pressure")
    assert e.value.status == sphsoil.Status.ERR_NOTFOUND
    with pytest.raises(sphsoil.NotFoundError, match="axial_stres'.*axial_stress"):
        sim.series("axial_stres")
    # the platen is pushed down: compression in yy under it
    kind = sim.field("kind")
    assert np.all(stress[kind == 0, 1] < 0.0)
    assert sim.series_last("axial_displacement") == pytest.approx(0.003, rel=1e-9)


def test_progress_callback_and_stop_from_it():
    seen = []

    def progress(p):
        seen.append(p)
        return p.time >= 0.05  # true: stop

    sim = sphsoil.Simulation(compression_case(0.3), progress=progress, progress_interval=0.0)
    assert sim.run() == sphsoil.Status.STOPPED
    assert sim.stop_reason == "stopped" and not sim.finished
    assert 0.05 <= sim.time < 0.06
    times = [p.time for p in seen]
    assert times == sorted(times) and len(times) == sim.step
    assert seen[-1].fraction == pytest.approx(seen[-1].time / 0.3)
    assert seen[-1].nstages == 1 and seen[-1].end_time == 0.3
    # the run goes on from where it stopped
    sim.set_progress(None)
    assert sim.run() == sphsoil.Status.OK and sim.finished


def test_stop_from_another_thread_then_resume_is_bitwise_an_uninterrupted_run():
    case = compression_case(0.4)
    ref = sphsoil.Simulation(case)
    ref.run()
    sim = sphsoil.Simulation(case)
    started = threading.Event()

    def progress(p):
        started.set()

    sim.set_progress(progress, interval=0.0)
    stopper = threading.Thread(target=lambda: (started.wait(10), sim.request_stop()))
    stopper.start()
    assert sim.run() == sphsoil.Status.STOPPED  # the GIL is released during advance
    stopper.join()
    assert 0 < sim.time < 0.4
    sim.set_progress(None)
    assert sim.run() == sphsoil.Status.OK
    for name in ref.series_names:
        assert same_bits(ref.series(name), sim.series(name)), name
    assert same_bits(ref.field("stress"), sim.field("stress"))


def test_exception_in_the_callback_stops_and_is_raised():
    def progress(p):
        raise RuntimeError("from the callback")

    sim = sphsoil.Simulation(compression_case(0.3), progress=progress, progress_interval=0.0)
    with pytest.raises(RuntimeError, match="from the callback"):
        sim.run()
    assert sim.step == 1 and sim.stop_reason == "stopped"


def test_advance_in_chunks_matches_one_run():
    case = compression_case(0.2)
    one = sphsoil.Simulation(case)
    one.run()
    chunks = sphsoil.Simulation(case)
    while not chunks.finished:
        assert chunks.advance(chunks.time + 0.037) == sphsoil.Status.OK
    assert chunks.advance(max_steps=5) == sphsoil.Status.OK  # nothing left to do
    assert same_bits(one.series("axial_stress"), chunks.series("axial_stress"))
    steps = sphsoil.Simulation(case)
    steps.advance(max_steps=10)
    assert steps.step == 10


def test_set_field():
    sim = sphsoil.Simulation(compression_case(0.1))
    n = sim.particle_count
    sigma = np.zeros((n, 4))
    sigma[:, 0] = sigma[:, 1] = sigma[:, 2] = -1234.5
    sim.set_field("stress", sigma)
    assert same_bits(sim.field("stress"), sigma)
    with pytest.raises(ValueError, match="297 x 4"):
        sim.set_field("stress", sigma[:-1])
    with pytest.raises(sphsoil.SphsoilError):
        sim.set_field("density", np.ones(n))  # not settable
    sim.advance(max_steps=1)
    assert not same_bits(sim.field("stress"), sigma)


def test_unstable_run_raises_with_the_reason(tmp_path):
    case = sphsoil.Case.from_dict(compression_case(0.2)).set("bodies[2].motion.velocity", [0, -50])
    out = str(tmp_path / "unstable.h5")
    sim = sphsoil.Simulation(case, output=out)
    with pytest.raises(sphsoil.UnstableError, match="moves faster than") as e:
        sim.run()
    assert e.value.status == sphsoil.Status.ERR_UNSTABLE
    assert sim.stop_reason.startswith("unstable")
    with pytest.raises(sphsoil.SphsoilError) as e2:  # it cannot go on
        sim.run()
    assert e2.value.status == sphsoil.Status.ERR_STATE
    sim.close()
    with sphsoil.Result(out) as r:  # the file says where it went wrong
        assert r.stop_reason.startswith("unstable")
        assert r.frame_count >= 2


def test_threads_and_lifetime():
    sim = sphsoil.Simulation(compression_case(0.1), threads=2)
    assert sim.threads == 2
    with pytest.raises(sphsoil.SphsoilError, match="threads"):
        sim.set_threads(-1)
    sim.set_threads(0)  # by the particle count
    assert sim.threads == 0
    sim.close()
    sim.request_stop()  # harmless once closed
    with pytest.raises(ValueError, match="closed"):
        sim.time


def test_simulation_from_a_path_and_open_output_errors(tmp_path, short_case_file):
    sim = sphsoil.Simulation(short_case_file)
    assert sim.case_name == "compression_case1"
    with pytest.raises(sphsoil.SphsoilError) as e:
        sim.open_output(str(tmp_path / "no" / "such" / "dir" / "x.h5"))
    assert e.value.status in (sphsoil.Status.ERR_IO, sphsoil.Status.ERR_HDF5)
    assert "x.h5" in str(e.value)
    with pytest.raises(TypeError):
        sphsoil.Simulation(42)


def test_ctrl_c_stops_a_long_advance_cleanly(tmp_path):
    # SIGINT reaches Python code only between bytecodes: the progress
    # trampoline installed for every advance gives it a chance every 0.2 s
    import signal
    import sys

    script = tmp_path / "long.py"
    script.write_text(
        "import sys, sphsoil\n"
        "sim = sphsoil.Simulation(sys.argv[1])\n"
        "sim.set_progress(lambda p: print('running', flush=True), interval=0.05)\n"
        "try:\n"
        "    sim.run()\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', sim.stop_reason, sim.time < 5.0, flush=True)\n"
        "    sim.set_progress(None)\n"
        "    sim.advance(sim.time + 0.01)\n"
        "    print('went on to', round(sim.time, 2))\n")
    from conftest import CASES
    # a shell that starts a command in the background without job control
    # leaves it SIGINT ignored, and a Python started so keeps ignoring it:
    # give the child the default disposition
    p = subprocess.Popen([sys.executable, str(script), os.path.join(CASES, "compression_case1.json")],
                         stdout=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert p.stdout.readline().strip() == "running"
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=60)
    assert p.returncode == 0
    lines = [line for line in out.splitlines() if line != "running"]
    assert lines[0] == "interrupted stopped True"
    assert lines[1].startswith("went on to")


def test_a_dropped_simulation_is_freed_at_once():
    import gc
    import weakref

    gc.disable()  # no help from the cyclic collector
    try:
        sim = sphsoil.Simulation(compression_case(0.1), progress=lambda p: None)
        sim.advance(max_steps=3)
        ref = weakref.ref(sim)
        del sim
        assert ref() is None
    finally:
        gc.enable()
