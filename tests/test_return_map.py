"""METHOD.md §5 / §8.6: the J2 return map at a material point driven by a prescribed F history."""

import numpy as np
import pytest

import warp_sph as ws
from warp_sph.material_point import MaterialPoints

STEEL = ws.Material.necking_steel()  # saturation hardening, Table 1 with classic elastic constants


def uniaxial_stress_path(mat, stretches):
    """Drive one point in uniaxial stress along x: the lateral stretch makes tau_yy = tau_zz = 0."""
    pt = MaterialPoints(mat)
    lat = 1.0
    out = []
    for lam in stretches:
        for _ in range(30):  # secant-Newton on the lateral stretch
            tau = pt.trial(np.diag([lam, lat, lat]))[0][0]
            d = 1e-7
            tau_d = pt.trial(np.diag([lam, lat + d, lat + d]))[0][0]
            step = tau[1, 1] / ((tau_d[1, 1] - tau[1, 1]) / d)
            lat -= step
            if abs(step) < 1e-14:
                break
        tau = pt.update(np.diag([lam, lat, lat]))[0]
        out.append((lam, lat, tau.copy(), pt.plastic_strain[0], pt.bbar_e.numpy()[0].copy()))
    return out


def test_uniaxial_stress_follows_the_hardening_curve():
    lams = np.exp(np.linspace(0.0, 1.05, 211))[1:]
    path = uniaxial_stress_path(STEEL, lams)
    e = np.array([p[3] for p in path])
    tau_xx = np.array([p[2][0, 0] for p in path])
    assert e.max() > 1.0, "the path must reach e = 1"
    plastic = e > 1e-6
    k = np.array([STEEL.yield_stress(ei) for ei in e])
    rel = np.abs(tau_xx[plastic] / k[plastic] - 1)
    assert rel.max() < 1e-3, f"uniaxial Kirchhoff stress vs k(e): {rel.max():.2e}"
    # on the yield surface after the return: |s| = sqrt(2/3) k(e)
    for _lam, _lat, tau, ei, bbar in path:
        if ei > 1e-6:
            s = tau - np.trace(tau) / 3 * np.eye(3)
            assert abs(np.linalg.norm(s) / (np.sqrt(2 / 3) * STEEL.yield_stress(ei)) - 1) < 1e-8
        assert abs(np.linalg.det(bbar) - 1) < 1e-10, "plastic flow is isochoric"
    # the equivalent plastic strain is the logarithmic plastic strain ln(lam_p), lam_e^2 = bbar_xx J^(2/3),
    # up to the order of the elastic strain k/G (Simo's flow rule acts on bbar_e, not on ln V_e)
    lam, lat = np.array([p[0] for p in path]), np.array([p[1] for p in path])
    bxx = np.array([p[4][0, 0] for p in path])
    log_plastic = np.log(lam) - 0.5 * np.log(bxx * (lam * lat**2) ** (2 / 3))
    gap = np.abs(e - log_plastic)[plastic]
    assert np.all(gap <= (k / STEEL.G * e)[plastic] + 1e-9), f"e vs ln(lam_p): {gap.max():.2e}"


def test_elastic_unloading_is_elastic():
    mat = ws.Material.copper()
    pt = MaterialPoints(mat)
    for lam in np.linspace(1.0, 1.05, 51)[1:]:
        pt.update(np.diag([lam, lam**-0.5, lam**-0.5]))
    e_loaded = pt.plastic_strain[0]
    assert e_loaded > 0.04
    tau1 = pt.update(np.diag([1.05, 1.05**-0.5, 1.05**-0.5]))[0]
    tau2 = pt.update(np.diag([1.049, 1.05**-0.5, 1.05**-0.5]))[0]
    assert pt.plastic_strain[0] == e_loaded, "unloading must not add plastic strain"
    s1 = np.linalg.norm(tau1 - np.trace(tau1) / 3 * np.eye(3))
    s2 = np.linalg.norm(tau2 - np.trace(tau2) / 3 * np.eye(3))
    assert s2 < s1 - 0.5 * mat.G * 1e-3, "the deviator drops elastically (~2G times the strain step)"


@pytest.mark.parametrize("angle_deg", [30.0, 135.0])
def test_superposed_rotation_is_objective(angle_deg):
    mat = ws.Material.necking_steel()
    rng = np.random.default_rng(1)
    n = 40
    Fs = [np.eye(3)]
    for _ in range(n):
        Fs.append((np.eye(3) + 0.01 * rng.normal(size=(3, 3))) @ Fs[-1])
    a, b = MaterialPoints(mat), MaterialPoints(mat)
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    for k, F in enumerate(Fs[1:], start=1):
        th = np.deg2rad(angle_deg) * k / n
        Q = np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K
        ta = a.update(F)[0]
        tb = b.update(Q @ F)[0]
        np.testing.assert_allclose(tb, Q @ ta @ Q.T, rtol=0, atol=1e-9 * np.abs(ta).max())
    assert a.plastic_strain[0] > 0.05
    assert abs(a.plastic_strain[0] - b.plastic_strain[0]) < 1e-12
