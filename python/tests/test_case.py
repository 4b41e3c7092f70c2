"""Case: building, setting by path, and validation errors that name every
JSON path and rule exactly as `sphsoil check` prints them."""

import json
import subprocess

import pytest

import sphsoil
from conftest import compression_case


def check_stderr(sphsoil_bin, path):
    p = subprocess.run([sphsoil_bin, "check", path], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


@pytest.fixture
def bad_case(tmp_path):
    doc = compression_case(0.1)
    doc["materials"][0]["poisson"] = 0.55
    doc["materials"][0]["friction_angle"] = 95
    doc["materials"][0]["dilatancy_angel"] = 10  # unknown key
    doc["stages"][0]["duration"] = -1
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc, indent=1))
    return str(path)


def test_errors_name_every_path_and_rule_as_sphsoil_check(sphsoil_bin, bad_case):
    rc, _, stderr = check_stderr(sphsoil_bin, bad_case)
    assert rc == 2
    with pytest.raises(sphsoil.CaseError) as e:
        sphsoil.Case.from_file(bad_case)
    err = e.value
    assert err.status == sphsoil.Status.ERR_CASE
    paths = err.paths
    for p in ["materials[0].poisson", "materials[0].friction_angle",
              "materials[0].dilatancy_angel", "stages[0].duration"]:
        assert p in paths, (p, paths)
    # the same lines, in the same order, as the program prints (less its
    # "sphsoil: " prefix)
    assert "sphsoil: " + str(err) + "\n" == stderr
    for path, message in err.errors:
        assert f"  {path}: {message}" in stderr
        assert message  # a rule, not just a path


def test_the_same_errors_from_a_dict_and_after_set(bad_case):
    with open(bad_case) as f:
        doc = json.load(f)
    with pytest.raises(sphsoil.CaseError) as from_file:
        sphsoil.Case.from_file(bad_case)
    with pytest.raises(sphsoil.CaseError) as from_dict:
        sphsoil.Case.from_dict(doc)
    assert from_dict.value.errors == from_file.value.errors
    assert str(from_dict.value).startswith("<dict>: 4 errors\n")

    case = sphsoil.Case.from_dict(compression_case(0.1))
    assert case.is_valid and case.errors == []
    case.set("materials[0].poisson", 0.55)
    assert not case.is_valid  # invalid until validated again
    with pytest.raises(sphsoil.CaseError) as e:
        case.validate()
    [(path, message)] = e.value.errors
    assert path == "materials[0].poisson" and "0.55" in message
    case.set("materials[0].poisson", 0.25).validate()
    assert case.is_valid


def test_malformed_json_and_missing_file(tmp_path):
    with pytest.raises(sphsoil.CaseError) as e:
        sphsoil.Case.from_json('{"schema_version": 1, "name": ')
    assert len(e.value.errors) == 1
    lax = sphsoil.Case.from_json("{}", check=False)
    assert not lax.is_valid and len(lax.errors) >= 1
    with pytest.raises(sphsoil.SphsoilError) as e:
        sphsoil.Case.from_file(tmp_path / "nope.json")
    assert e.value.status == sphsoil.Status.ERR_IO
    assert "nope.json" in str(e.value)


def test_case_properties_match_the_library(sphsoil_bin, short_case_file):
    case = sphsoil.Case.from_file(short_case_file)
    rc, stdout, _ = check_stderr(sphsoil_bin, short_case_file)
    assert rc == 0
    assert stdout == f"{short_case_file}: valid\n{case.summary}"
    assert case.name == "compression_case1"
    assert case.particle_count == 297
    assert case.end_time == pytest.approx(0.3)
    assert case.estimated_steps > 100
    eff = case.to_dict()
    assert eff["materials"][0]["friction_angle"] == 30
    assert "viscosity" in eff["numerics"]  # defaults filled in
    assert "schema_version" in sphsoil.Case.reference_markdown()


def test_set_values_of_each_type():
    case = sphsoil.Case.from_dict(compression_case(0.1))
    case.set("materials[0].friction_angle", 33.5)
    case.set("materials[0].name", "sand").set("bodies[0].material", "sand")
    case.set("bodies[1].material", "sand").set("bodies[2].material", "sand")
    case.set("numerics.gradient_correction", False)
    case.set("bodies[2].motion.velocity", (0, -0.02))
    case.validate()
    eff = case.to_dict()
    assert eff["materials"][0]["friction_angle"] == 33.5
    assert eff["materials"][0]["name"] == "sand"
    assert eff["numerics"]["gradient_correction"] is False
    assert eff["bodies"][2]["motion"]["velocity"] == [0, -0.02]
    with pytest.raises(TypeError, match="flat sequence"):
        case.set("materials[0].young", {"a": 1})
    with pytest.raises(sphsoil.SphsoilError, match="malformed"):
        case.set("materials[", 1.0)
    with pytest.raises(sphsoil.SphsoilError):
        case.set("materials[7].young", 1.0)  # index beyond the length


def test_built_in_code_from_new():
    case = sphsoil.Case.new()
    assert not case.is_valid
    case.set("schema_version", 1)
    with pytest.raises(sphsoil.CaseError) as e:
        case.validate()
    assert len(e.value.errors) >= 1
    with pytest.raises(ValueError, match="no JSON text"):
        case.recipe()
