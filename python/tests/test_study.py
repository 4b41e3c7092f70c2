"""Studies: variant builders; the local process pool and a Dask LocalCluster
of two worker processes give bitwise the same table; resume skips members
already done; failing members are reported, not lost."""

import csv
import json
import math
import os

import numpy as np
import pytest

import sphsoil
from sphsoil import study
from conftest import compression_case, need
import study_helpers

PHI = "materials[0].friction_angle"
YOUNG = "materials[0].young"


def test_variant_builders():
    v = study.one_at_a_time({PHI: [25, 35], "materials[0].cohesion": [8e3]})
    assert v == [{PHI: 25}, {PHI: 35}, {"materials[0].cohesion": 8e3}]
    g = study.grid({PHI: [25, 30, 35], "materials[0].cohesion": [8e3, 1.2e4]})
    assert len(g) == 6 and g[0] == {PHI: 25, "materials[0].cohesion": 8e3}
    assert g[1] == {PHI: 25, "materials[0].cohesion": 1.2e4}  # the last key varies fastest
    dist = {PHI: ("uniform", 25, 35), "materials[0].cohesion": ("normal", 1e4, 1e3),
            "materials[0].young": ("lognormal", math.log(1e7), 0.1),
            "materials[0].integration": ("choice", ["tangent", "return_mapping"])}
    r1 = study.random_draws(dist, 20, seed=7)
    assert r1 == study.random_draws(dist, 20, seed=7)
    assert r1 != study.random_draws(dist, 20, seed=8)
    assert all(25 <= d[PHI] <= 35 and type(d[PHI]) is float for d in r1)
    assert {d["materials[0].integration"] for d in r1} == {"tangent", "return_mapping"}
    json.dumps(r1)  # plain Python values, as records store them
    with pytest.raises(ValueError, match="unknown distribution"):
        study.random_draws({PHI: ("triangular", 1, 2, 3)}, 2, seed=1)
    with pytest.raises(ValueError, match="more than once"):
        study.Study(compression_case(0.1), [{PHI: 30}, {PHI: 30.0}], outputs={"p": "axial_stress:max"})
    with pytest.raises(ValueError, match="unknown reduction"):
        study.Study(compression_case(0.1), [{PHI: 30}], outputs={"p": "axial_stress:median"})


def make_study(results_dir=None, variants=None, keep_files=False, outputs=None):
    base = sphsoil.Case.from_dict(compression_case(0.15, frame_interval=0.05))
    # 0.15 s of platen travel is still elastic: the peak grows with E
    variants = variants or study.one_at_a_time({YOUNG: [0.85e7, 0.95e7, 1.05e7, 1.15e7]})
    outputs = outputs or {"peak": ("axial_stress", "max"), "travel": "axial_displacement:last",
                          "at_peak": "axial_displacement:at_max_of:axial_stress",
                          "stiffness": study_helpers.peak_over_displacement}
    return study.Study(base, variants, outputs, results_dir=results_dir,
                       keep_series=["axial_stress"], keep_files=keep_files)


def bits(x):
    return np.asarray(x, dtype=np.float64).view(np.uint64).tolist()


def test_local_pool_and_dask_give_bitwise_the_same_results(tmp_path):
    distributed = need("distributed")
    local = make_study(tmp_path / "local", keep_files=True).run(max_workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        dask = make_study(tmp_path / "dask", keep_files=True).run(scheduler=cluster.scheduler_address)
    print(f"\n4 members: local pool {local.wall_seconds:.2f} s, Dask {dask.wall_seconds:.2f} s")
    assert local.statuses == dask.statuses == ["ok"] * 4
    for col in ("peak", "travel", "at_peak", "stiffness"):
        assert bits(local.values(col)) == bits(dask.values(col)), col
    for a, b in zip(local.records, dask.records):
        assert a["id"] == b["id"] and a["variant"] == b["variant"]
        assert bits(a["series"]["axial_stress"]) == bits(b["series"]["axial_stress"])
        assert a["steps"] == b["steps"] > 0
    # two worker processes each way
    assert len({r["worker"] for r in local.records}) == 2
    assert len({r["worker"] for r in dask.records}) == 2
    # the same as a run in this process
    sim = sphsoil.Simulation(sphsoil.Case.from_dict(compression_case(0.15, frame_interval=0.05))
                             .set(YOUNG, 0.95e7))
    sim.run()
    assert bits(local.records[1]["series"]["axial_stress"]) == bits(sim.series("axial_stress"))
    assert bits([local.values("peak")[1]]) == bits([sim.series("axial_stress").max()])
    at = sim.series("axial_displacement")[sim.series("axial_stress").argmax()]
    assert bits([local.values("at_peak")[1]]) == bits([at])
    assert np.all(np.diff(local.values("peak")) > 0)
    # result files: written by the pool's workers, sent back by Dask's
    for t, d in ((local, tmp_path / "local"), (dask, tmp_path / "dask")):
        for r in t.records:
            with sphsoil.Result(d / "files" / r["result_file"]) as res:
                assert bits(res.series("axial_stress")) == bits(r["series"]["axial_stress"])
                assert res.case["materials"][0]["young"] == r["variant"][YOUNG]
            assert (d / "files" / (r["id"] + ".xmf")).exists()


def test_resume_skips_members_already_done(tmp_path):
    first = make_study(tmp_path).run(max_workers=2)
    assert len(first.ran) == 4 and first.statuses == ["ok"] * 4
    records = sorted(os.listdir(tmp_path / "members"))
    assert records == sorted(r["id"] + ".json" for r in first.records)
    again = make_study(tmp_path).run(max_workers=2)
    assert again.ran == []
    assert again.records == first.records  # loaded, not rerun (same wall_seconds, workers)
    # one record gone and one member added: those two run, the rest are kept
    os.remove(tmp_path / "members" / (first.records[2]["id"] + ".json"))
    more = study.one_at_a_time({YOUNG: [0.85e7, 0.95e7, 1.05e7, 1.15e7, 1.25e7]})
    third = make_study(tmp_path, variants=more).run(max_workers=2)
    assert sorted(third.ran) == sorted([first.records[2]["id"], study.member_id({YOUNG: 1.25e7})])
    assert third.records[:2] == first.records[:2] and third.records[3] == first.records[3]
    assert bits(third.values("peak")[:4]) == bits(first.values("peak"))
    # resume=False runs everything again
    assert len(make_study(tmp_path, variants=more).run(resume=False).ran) == 5
    # another study may not reuse the directory
    with pytest.raises(ValueError, match="another study"):
        make_study(tmp_path, outputs={"peak": "axial_stress:min"}).run()
    manifest = json.loads((tmp_path / "study.json").read_text())
    assert [m["variant"] for m in manifest["members"]] == more


def test_failing_members_are_reported_not_lost(tmp_path):
    variants = [
        {PHI: 30},
        {PHI: 95},  # invalid: outside its range
        {"bodies[2].motion.velocity": [0, -50]},  # unstable: the platen is far too fast
        {"materials[0].young": "stiff"},  # invalid: wrong type
        {PHI: 31, "numerics.density": "continuity"},  # fine
    ]
    seen = []
    t = make_study(tmp_path, variants=variants).run(max_workers=2, on_record=seen.append)
    assert t.statuses == ["ok", "invalid", "unstable", "invalid", "ok"]
    assert sorted(r["id"] for r in seen) == sorted(r["id"] for r in t.records)
    bad_phi = t.records[1]
    assert bad_phi["errors"][0][0] == PHI and "95" in bad_phi["errors"][0][1]
    assert f"  {PHI}: " in bad_phi["message"]
    assert "moves faster than" in t.records[2]["message"]
    assert t.records[2]["steps"] > 0 and t.records[2]["values"]["peak"] > 0  # what it computed
    assert "materials[0].young" in t.records[3]["message"]
    assert [r["status"] for r in t.failed] == ["invalid", "unstable", "invalid"]
    assert math.isnan(t.values("peak")[1])
    text = str(t)
    assert "invalid" in text and "unstable" in text
    t.to_csv(tmp_path / "table.csv")
    with open(tmp_path / "table.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["status"] for r in rows] == t.statuses
    assert rows[1][PHI] == "95" and rows[0]["peak"] == repr(t.values("peak")[0])
    # none of those is run again: they would fail the same way
    assert make_study(tmp_path, variants=variants).run(max_workers=2).ran == []


def test_an_output_error_and_a_lost_worker_are_recorded_and_rerun(tmp_path):
    t = make_study(tmp_path / "a", variants=[{PHI: 30}, {PHI: 33}],
                   outputs={"x": "no_such_series:max"}).run(max_workers=2)
    assert t.statuses == ["error", "error"]
    assert "no series 'no_such_series'" in t.records[0]["message"]
    again = make_study(tmp_path / "a", variants=[{PHI: 30}, {PHI: 33}],
                       outputs={"x": "no_such_series:max"}).run(max_workers=2)
    assert len(again.ran) == 2  # errors are run again on resume

    dead = make_study(tmp_path / "b", variants=[{PHI: 30}],
                      outputs={"x": study_helpers.kill_the_worker}).run(max_workers=1)
    [rec] = dead.records
    assert rec["status"] == "error" and "the worker failed" in rec["message"]
    assert (tmp_path / "b" / "members" / (rec["id"] + ".json")).exists()
