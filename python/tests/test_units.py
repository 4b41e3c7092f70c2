"""Units and descriptions of fields and series, from the library's tables
(the same text the result file carries as attributes)."""

import sphsoil


def test_field_table():
    table = {f.name: f for f in sphsoil.fields()}
    assert table["stress"].components == 4 and table["stress"].units == "Pa"
    assert table["position"].units == "m" and table["position"].stored
    assert table["density"].units == "kg/m^3"
    assert table["velocity"].settable and not table["position"].settable
    # the stored fields come first, as in a frame
    stored = [f.stored for f in sphsoil.fields()]
    assert stored == sorted(stored, reverse=True)
    for f in sphsoil.fields():
        assert f.description and f.components == sphsoil.Simulation.field_components(f.name)


def test_series_units_simulation_and_result(short_case_file, tmp_path):
    case = sphsoil.Case.from_file(short_case_file)
    out = tmp_path / "u.h5"
    with sphsoil.Simulation(case, threads=1, output=str(out)) as sim:
        sim.advance(0.01)
        units = sim.series_units
        desc = sim.series_descriptions
    assert units["time"] == "s" and units["kinetic_energy"] == "J/m"
    # monitors of compression_case1: platen travel (m), specimen area lost
    # (m^3/m), platen reaction divided by the 0.55 m width (Pa)
    assert units["axial_displacement"] == "m"
    assert units["volume_change"] == "m^3/m"
    assert units["axial_stress"] == "Pa"
    assert all(desc[n] for n in units)
    with sphsoil.Result(str(out)) as r:
        assert r.series_units == units
        assert r.series_descriptions == desc
