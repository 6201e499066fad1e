"""The ABAQUS deck is well-formed (ABAQUS itself is not available: the deck is parsed back)."""

import math

import numpy as np
import pytest

from granucol import load_case
from granucol.export import PROBLEMS, export_problem
from granucol.export.inp import parse

SMALL = {"mesh.nr": 4, "mesh.nz": 6}
MODELS = ("elastic", "drucker-prager", "cap")


def _deck(problem, model, dialect="abaqus", substitute_elastic=False, **over):
    case = load_case("alumina-pmma", {**SMALL, **over})
    return case, export_problem(case, problem, dialect, model=model,
                                substitute_elastic=substitute_elastic)


def _defined(blocks):
    names = {"NSET": set(), "ELSET": set(), "SURFACE": set(), "MATERIAL": set(),
             "AMPLITUDE": set()}
    for b in blocks:
        if b.keyword == "NODE" and "NSET" in b.params:
            names["NSET"].add(b.params["NSET"])
        if b.keyword == "ELEMENT" and "ELSET" in b.params:
            names["ELSET"].add(b.params["ELSET"])
        for kw, key in (("NSET", "NSET"), ("ELSET", "ELSET"), ("SURFACE", "NAME"),
                        ("MATERIAL", "NAME"), ("AMPLITUDE", "NAME")):
            if b.keyword == kw:
                names[kw].add(b.params[key])
    return names


@pytest.mark.parametrize("problem", PROBLEMS)
@pytest.mark.parametrize("model", MODELS)
def test_every_reference_is_defined(problem, model):
    _, deck = _deck(problem, model)
    blocks = parse(deck.text)
    assert all(line.startswith(("*", "**")) or not line.lstrip().startswith("*")
               for line in deck.text.splitlines())
    names = _defined(blocks)
    for b in blocks:
        for key, kind in (("ELSET", "ELSET"), ("NSET", "NSET"), ("MATERIAL", "MATERIAL"),
                          ("AMPLITUDE", "AMPLITUDE"), ("INTERACTION", None)):
            if key in b.params and b.keyword not in ("NSET", "ELSET", "NODE", "ELEMENT") and kind:
                assert b.params[key] in names[kind], (b.keyword, b.params)
        if b.keyword in ("BOUNDARY", "DLOAD"):
            for row in b.data:
                target = row[0]
                assert target.isdigit() or target in names["NSET"] | names["ELSET"], row
        if b.keyword == "CONTACT PAIR":
            slave, master = b.data[0]
            assert {slave, master} <= names["SURFACE"]
            assert b.params["INTERACTION"] in {x.params["NAME"] for x in blocks
                                               if x.keyword == "SURFACE INTERACTION"}
        if b.keyword == "SURFACE" and b.params.get("TYPE", "ELEMENT") == "ELEMENT":
            assert b.data[0][0] in names["ELSET"]
        if b.keyword == "RIGID BODY":
            assert b.params["ANALYTICAL SURFACE"] in names["SURFACE"]
    steps = [b for b in blocks if b.keyword == "STEP"]
    ends = [b for b in blocks if b.keyword == "END STEP"]
    assert len(steps) == len(ends) >= 1


@pytest.mark.parametrize("problem", PROBLEMS)
def test_mesh_counter_clockwise_and_complete(problem):
    case, deck = _deck(problem, "elastic")
    blocks = parse(deck.text)
    nodes = {}
    for b in blocks:
        if b.keyword == "NODE":
            for row in b.data:
                nodes[int(row[0])] = (float(row[1]), float(row[2]))
    column = next(b for b in blocks if b.keyword == "ELEMENT" and b.params["ELSET"] == "COLUMN")
    assert column.params["TYPE"] == "CAX4"
    assert deck.n_nodes == (4 + 1) * (6 + 1) and len(column.data) == 4 * 6
    assert len(nodes) == deck.n_nodes + 1  # + the rigid body's reference node
    used = set()
    R, L = case.column.radius, case.column.length
    area = 0.0
    for row in column.data:
        ids = [int(v) for v in row[1:]]
        used.update(ids)
        xy = np.array([nodes[i] for i in ids])
        x, y = xy[:, 0], xy[:, 1]
        signed = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
        assert signed > 0  # counter-clockwise in (r, y)
        area += signed
    assert used == set(range(1, deck.n_nodes + 1))
    length = L if problem == "mobilization" else (350.0 if problem == "long-column" else 50.0)
    assert math.isclose(area, R * length, rel_tol=1e-12)


def test_faces_and_wall_surface_geometry():
    case, deck = _deck("long-column", "elastic")
    blocks = parse(deck.text)
    nodes = {int(r[0]): (float(r[1]), float(r[2])) for b in blocks if b.keyword == "NODE"
             for r in b.data}
    elems = {int(r[0]): [int(v) for v in r[1:]] for b in blocks if b.keyword == "ELEMENT"
             for r in b.data}
    elsets = {b.params["ELSET"]: [int(v) for r in b.data for v in r] for b in blocks
              if b.keyword == "ELSET"}
    face_nodes = {"S1": (0, 1), "S2": (1, 2), "S3": (2, 3), "S4": (3, 0)}
    R = case.column.radius
    where = {"WALL": (0, R), "TOP": (1, 350.0), "BOTTOM": (1, 0.0)}
    for b in blocks:
        if b.keyword == "SURFACE" and b.params["NAME"] in where:
            elset, face = b.data[0]
            coord, value = where[b.params["NAME"]]
            for e in elsets[elset]:
                for k in face_nodes[face]:
                    assert nodes[elems[e][k]][coord] == pytest.approx(value)
    rigid = next(b for b in blocks if b.keyword == "SURFACE" and b.params.get("TYPE") == "SEGMENTS")
    (_, x0, y0), (_, x1, y1) = rigid.data
    assert float(x0) == float(x1) == R and float(y0) < 0 < 350.0 < float(y1)


def test_cap_and_drucker_prager_cards_present_for_abaqus_only():
    _, abq = _deck("uniaxial-strain", "cap")
    kws = [b.keyword for b in parse(abq.text)]
    assert "CAP PLASTICITY" in kws and "CAP HARDENING" in kws and not abq.notes
    _, dp = _deck("uniaxial-strain", "drucker-prager")
    assert "DRUCKER PRAGER" in [b.keyword for b in parse(dp.text)]
    _, ccx = _deck("uniaxial-strain", "cap", dialect="calculix", substitute_elastic=True)
    kws = [b.keyword for b in parse(ccx.text)]
    assert "CAP PLASTICITY" not in kws and "ELASTIC" in kws
    assert any("elastic part only" in n for n in ccx.notes)


def test_loads_match_the_case():
    case, deck = _deck("mobilization", "elastic")
    blocks = parse(deck.text)
    dload = [r for b in blocks if b.keyword == "DLOAD" for r in b.data]
    assert dload == [["BOTTOM_ELEMENTS", "P1", f"{case.loading.support:.12g}"]]
    held = next(b for b in blocks if b.keyword == "DLOAD")
    assert held.params.get("AMPLITUDE") == "HOLD"  # granucol holds the support constant
    platen = [r for b in blocks if b.keyword == "BOUNDARY" for r in b.data if r[0] == "TOP"]
    assert float(platen[0][3]) < 0  # pushed down (-y) into the column
