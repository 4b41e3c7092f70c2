"""MaterialPoint: the constitutive law alone, against the closed form of the
unconfined plane-strain compression test (docs/design.md section 4): peak
2 c cos(phi) / (1 - sin(phi)) and, after failure, a volumetric strain rate
2 sin(psi) / (1 - sin(psi)) per unit axial strain; the same tolerances as
tests/test_compression.c (0.5 % and 1 %)."""

import math

import numpy as np
import pytest

import sphsoil

MATERIAL = {"name": "soil", "model": "mohr_coulomb", "density": 1800, "young": 1.0e7,
            "poisson": 0.3, "cohesion": 1.0e4, "friction_angle": 30, "dilatancy_angle": 15}


@pytest.mark.parametrize("integration", ["return_mapping", "tangent"])
def test_unconfined_plane_strain_compression(integration):
    c, phi, psi = 1.0e4, math.radians(30), math.radians(15)
    peak_ref = 2 * c * math.cos(phi) / (1 - math.sin(phi))
    rate_ref = 2 * math.sin(psi) / (1 - math.sin(psi))
    p = sphsoil.MaterialPoint(dict(MATERIAL, integration=integration))
    ctrl = [True, False, False, True]  # sigma_xx = sigma_xy = 0, eps_zz = 0
    peak, prev = 0.0, None
    for _ in range(800):  # 2 % axial strain
        sig = p.step([0, -2.5e-5, 0, 0], ctrl, [0, 0, 0, 0])
        peak = max(peak, -sig[1])
        eps, _, kappa = p.strain()
        prev, cur = (prev[1] if prev else None), (eps[1], eps[0] + eps[1] + eps[2])
        prev = (prev, cur)
    (e0, v0), (e1, v1) = prev[0], prev[1]
    rate = -(v1 - v0) / (e1 - e0)
    assert abs(peak - peak_ref) < 0.005 * peak_ref
    assert abs(rate - rate_ref) < 0.01 * rate_ref
    assert kappa > 0
    assert np.allclose(p.stress, sig)
    assert abs(p.yield_value) < 1e-6 * peak_ref  # on the yield surface


def test_stress_setter_and_yield():
    p = sphsoil.MaterialPoint(MATERIAL)
    assert np.array_equal(p.stress, np.zeros(4))
    assert p.yield_value < 0  # -c cos(phi) at zero stress
    p.stress = [-1.0e4, -3.0e4, -1.2e4, 0.0]
    assert np.array_equal(p.stress, [-1.0e4, -3.0e4, -1.2e4, 0.0])
    # principal form of docs/design.md section 2: (s1 - s3)/2 + (s1 + s3)/2 sin(phi) - c cos(phi)
    s1, s3, phi = -1.0e4, -3.0e4, math.radians(30)
    f = (s1 - s3) / 2 + (s1 + s3) / 2 * math.sin(phi) - 1.0e4 * math.cos(phi)
    assert p.yield_value == pytest.approx(f, rel=1e-12)
    e = p.step([1e-5, 0, 0, 0])  # all strain-controlled, elastic
    assert e[0] > -1.0e4
    with pytest.raises(ValueError, match="four"):
        p.stress = [1, 2, 3]


def test_bad_material_names_the_key():
    with pytest.raises(sphsoil.SphsoilError, match="poisson") as e:
        sphsoil.MaterialPoint({"model": "mohr_coulomb", "poisson": 0.7})
    assert e.value.status == sphsoil.Status.ERR_CASE
