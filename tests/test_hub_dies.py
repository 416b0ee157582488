"""The hub dies (warp_sph/tools/hub_dies.py) - files, closed outward surfaces, cavity volume, billet."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

import warp_sph.tools.hub_dies as hub
from warp_sph.particles import check_watertight, mesh_volume, points_inside_surface, read_surface

D = hub.DESIGN


@pytest.fixture(scope="module")
def geometry() -> dict:
    return json.loads(hub.GEOMETRY_JSON.read_text())


@pytest.fixture(scope="module")
def meshes() -> dict:
    return {"top": read_surface(hub.TOP_STL), "bottom": read_surface(hub.BOTTOM_STL)}


def _stl_records(path: Path) -> np.ndarray:
    """The facets of a binary STL file (stored normal, three vertices)."""
    raw = path.read_bytes()
    n = int(np.frombuffer(raw, dtype="<u4", count=1, offset=80)[0])
    rec = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    assert len(raw) == 84 + 50 * n, f"{path.name}: not a binary STL of {n} facets"
    return np.frombuffer(raw, dtype=rec, count=n, offset=84)


def test_files_exist_and_are_small(geometry):
    sizes = {p.name: p.stat().st_size for p in (hub.TOP_STL, hub.BOTTOM_STL)}
    assert sum(sizes.values()) < 4e6, sizes
    assert geometry["files"] == {"top": "hub_top.stl", "bottom": "hub_bottom.stl",
                                 "format": "binary STL, metres, outward normals"}  # fmt: skip
    assert geometry["design"] == {k: getattr(D, k) for k in geometry["design"]}, "JSON written from DESIGN"


@pytest.mark.parametrize("name", ["top", "bottom"])
def test_closed_and_outward(name, meshes, geometry):
    pts, tri = meshes[name]
    check_watertight(tri, name)
    vol = mesh_volume(pts, tri)
    assert vol > 0, "outward normals enclose a positive volume"
    block = D.block_size**2 * D.block_thickness
    assert 0.9 * block < vol < block, "a block with a cavity cut into its face"
    assert vol == pytest.approx(geometry["mesh"][name]["volume"], rel=1e-6)
    # the generator still makes these files
    p2, t2 = hub.build_dies(D)[name]
    assert len(t2) == len(tri) and mesh_volume(p2, t2) == pytest.approx(vol, rel=1e-6)
    # stored facet normals agree with the vertex order (counter-clockwise seen from outside)
    rec = _stl_records(hub.TOP_STL if name == "top" else hub.BOTTOM_STL)
    v = rec["v"].astype(float)
    cross = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    assert np.all(np.einsum("ij,ij->i", cross, rec["n"]) > 0)
    # the die face (the land, in the closed position at z_land) faces the other die
    z_land = D.z_land_top + D.stroke if name == "top" else D.z_land_bottom
    land = np.all(np.abs(pts[tri][:, :, 2] - z_land) < 1e-7, axis=1)
    tri_n = np.cross(pts[tri[:, 1]] - pts[tri[:, 0]], pts[tri[:, 2]] - pts[tri[:, 0]])
    assert land.sum() > 100
    assert np.all(np.sign(tri_n[land, 2]) == (-1.0 if name == "top" else 1.0))
    # positions: the bottom die's parting face at z = 0, the top die at the start of the stroke
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    assert np.allclose(lo[:2], -0.5 * D.block_size, atol=1e-6) and np.allclose(hi[:2], 0.5 * D.block_size, atol=1e-6)
    if name == "bottom":
        assert hi[2] == pytest.approx(0.0, abs=1e-9) and lo[2] == pytest.approx(-D.block_thickness, abs=1e-8)
    else:
        assert lo[2] == pytest.approx(D.flash_gap + D.stroke, abs=1e-8)


def _closed_form_volume(g: dict) -> float:
    """Cavity volume [m^3] from elementary solids (web disc, boss frusta, rib prisms, chamfers),
    independent of the height-field code; accurate to about 0.2%."""
    t, c = math.tan(math.radians(g["draft_deg"])), g["chamfer"]
    R, web, gap = 0.5 * g["parting_diameter"], g["web_thickness"], g["flash_gap"]
    rb = 0.5 * g["boss_diameter"]
    wall = 0.5 * (web - gap)
    v = math.pi * R**2 * web - 2.0 * 2.0 * math.pi * R * (0.5 * wall * t * wall)  # disc less the drafted edges

    def frustum(h: float) -> float:
        r2 = rb - h * t
        return math.pi * h / 3.0 * (rb**2 + rb * r2 + r2**2)

    v += frustum(g["boss_height_top"]) + frustum(g["boss_height_bottom"])
    v += 2.0 * (2.0 * math.pi * rb * 0.5 * c**2)  # root chamfer rings of the two bosses
    h, w = g["rib_height"], g["rib_width"]
    section = 0.5 * (w + (w - 2.0 * h * t)) * h + c**2  # trapezoid and its two root chamfers
    v += 4.0 * section * (g["rib_end_radius"] - rb)
    return v


def test_cavity_volume_analytic(geometry):
    v = geometry["cavity_volume"]
    assert v == pytest.approx(hub.cavity_volume(D, n_r=2000, n_theta=300), rel=1e-4), "JSON matches the code"
    assert v == pytest.approx(_closed_form_volume(geometry["design"]), rel=0.01)
    # a Cartesian midpoint rule over the quarter agrees with the polar one
    h = 0.05e-3
    xs = (np.arange(round(D.parting_radius / h)) + 0.5) * h
    X, Y = np.meshgrid(xs, xs)
    inside = np.hypot(X, Y) < D.parting_radius
    assert 4.0 * h * h * float(np.sum(hub.cavity_height(X, Y, D)[inside])) == pytest.approx(v, rel=2e-3)


def test_cavity_volume_from_meshes(meshes, geometry):
    v = geometry["cavity_volume"]
    # height-field integral of the two STL faces inside the parting diameter (top die lowered to closed)
    vm = hub.mesh_cavity_volume(meshes["top"], meshes["bottom"], D.stroke, D.parting_radius)
    assert vm == pytest.approx(v, rel=2e-3)
    # winding-number count of lattice points between the dies, in the wedge 0 <= y <= x (one eighth)
    h = 0.5e-3
    xs = (np.arange(round(D.parting_radius / h)) + 0.5) * h
    z0, z1 = D.z_web_bottom - D.boss_height_bottom, D.z_web_top + D.boss_height_top
    zs = z0 + (np.arange(round((z1 - z0) / h)) + 0.5) * h  # cell faces on the flat die faces
    X, Y, Z = np.meshgrid(xs, xs, zs, indexing="ij")
    q = np.c_[X.ravel(), Y.ravel(), Z.ravel()]
    q = q[(q[:, 1] <= q[:, 0] + 1e-12) & (np.hypot(q[:, 0], q[:, 1]) < D.parting_radius)]
    weight = np.where(np.abs(q[:, 0] - q[:, 1]) < 1e-12, 0.5, 1.0)
    lowered = q + np.array([0.0, 0.0, D.stroke])  # the top-die STL is at the start of the stroke
    solid = points_inside_surface(*meshes["top"], lowered) | points_inside_surface(*meshes["bottom"], q)
    vw = 8.0 * h**3 * float(np.sum(weight[~solid]))
    assert vw == pytest.approx(v, rel=0.01)


def test_billet_outside_dies_and_sized(meshes, geometry):
    b = geometry["billet"]
    v = geometry["cavity_volume"]
    assert 1.03 <= b["volume"] / v <= 1.08
    assert b["volume"] == pytest.approx(math.pi * b["radius"] ** 2 * b["height"], rel=1e-12)
    assert b["radius"] < geometry["derived"]["web_edge_inner_radius"], "fits inside the web floor"
    assert b["z_bottom"] == pytest.approx(D.z_web_bottom), "rests on the bottom die's web floor"
    # analytically: clear of the top die at t = 0 everywhere over the billet
    r = np.linspace(0.0, b["radius"], 200)
    th = np.linspace(0.0, 0.5 * math.pi, 200)
    R, T = np.meshgrid(r, th)
    top0 = hub.top_face_z(R * np.cos(T), R * np.sin(T), D, D.stroke)
    assert top0.min() - b["z_top"] == pytest.approx(b["clearance_to_top_die_at_t0"]) and top0.min() > b["z_top"]
    # from the meshes: lattice and skin points of the billet (10 um inside) are outside both dies
    e, n = 10e-6, 48
    a = np.linspace(0.0, 2.0 * math.pi, 4 * n, endpoint=False)
    zz = np.linspace(b["z_bottom"] + e, b["z_top"] - e, n)
    side = np.c_[
        np.tile((b["radius"] - e) * np.cos(a), n), np.tile((b["radius"] - e) * np.sin(a), n), np.repeat(zz, len(a))
    ]
    g = np.linspace(-b["radius"] + e, b["radius"] - e, n)
    GX, GY = np.meshgrid(g, g)
    disc = np.hypot(GX, GY) < b["radius"] - e
    faces = [np.c_[GX[disc], GY[disc], np.full(disc.sum(), z)] for z in (b["z_bottom"] + e, b["z_top"] - e)]
    q = np.concatenate([side, *faces])
    for name in ("top", "bottom"):
        assert not np.any(points_inside_surface(*meshes[name], q)), f"billet inside the {name} die at t = 0"


def test_fill_measures():
    h = 0.5e-3
    xs = (np.arange(round(D.parting_radius / h)) + 0.5) * h
    zs = np.arange(D.z_web_bottom - D.boss_height_bottom, D.z_web_top + D.boss_height_top, h) + 0.5 * h
    X, Y, Z = np.meshgrid(xs, xs, zs, indexing="ij")
    q = np.c_[X.ravel(), Y.ravel(), Z.ravel()]
    full = hub.fill_fraction(q, np.full(len(q), h**3), copies=4)
    assert full == pytest.approx(1.0, abs=0.01), "a quarter lattice filling the closed cavity"
    assert hub.open_cavity_volume(0.0, D) == pytest.approx(
        hub.cavity_volume(D) + D.stroke * math.pi * D.parting_radius**2
    )
    assert hub.top_die_offset(0.0, D) == pytest.approx(D.stroke) and hub.top_die_offset(D.duration, D) == 0.0
    probes = hub.fill_probes(D)
    assert np.all(hub.in_cavity(np.array(list(probes.values())), None, D)), "probes lie in the closed cavity"
