"""`cellarray.similarity` against `cellc similarity --format json`: the same distance, root
and steps; identical arrays at 0, mirror images at 1; arrays of different cell types and a
malformed fingerprint refused with the reason."""

import json

import pytest

import cellarray as ca
from conftest import Cellc

A = "[# | 3 | 1 ; 2 | 1 | #]"


@pytest.mark.parametrize(
    "b",
    [A, "[# | 1 | 3 ; 1 | 2 | #]", "[# | 3 | 1 | 3 ; 2 | 1 | 2 | #]", "[# | 1 ; 1 | #]", "[# | 7 | 1 ; 3 | 1 | #]"],
)
def test_similarity_equals_the_cli(cellc: Cellc, b: str) -> None:
    got = ca.similarity(A, b)
    assert got == json.loads(cellc("similarity", A, b, "--format", "json"))
    assert got["distance"] == len(got["a"]["steps"]) + len(got["b"]["steps"])


def test_identical_zero_mirror_one() -> None:
    assert ca.similarity(A, A)["distance"] == 0
    image = ca.mirror(A)
    assert image is not None
    assert ca.similarity(A, image)["distance"] == 1


def test_models_of_different_cell_types_are_refused() -> None:
    m = ca.loads(
        "cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }\n"
        "cell Stiff { param k = 9.0; input theta; force = k*(xR - xL) + theta; }\n"
        "array P { cell = Spring; mass = 1.0; fingerprint = [# | 3 | 1 ; 2 | 1 | #]; }\n"
        "array Q { cell = Stiff; mass = 1.0; fingerprint = [# | 1 ; 1 | #]; }\n",
        "P",
    )
    q = ca.loads(
        "cell Stiff { param k = 9.0; input theta; force = k*(xR - xL) + theta; }\n"
        "array Q { cell = Stiff; mass = 1.0; fingerprint = [# | 1 ; 1 | #]; }\n",
        "Q",
    )
    with pytest.raises(ValueError, match="different cell types"):
        ca.similarity(m, q)
    assert ca.similarity(m, A)["distance"] == 0


def test_a_malformed_fingerprint_is_located() -> None:
    with pytest.raises(ValueError, match="E0300"):
        ca.similarity(A, "[# | 7 | 1 ; 1 | 1 | #]")


def test_a_topology_table_near_an_array_has_the_clis_distance_column(cellc: Cellc) -> None:
    import csv
    import io

    near = ca.topology_table(5, near=A)
    plain = ca.topology_table(5)
    assert plain.dtype.names is not None
    assert near.dtype.names == plain.dtype.names + ("distance",)
    assert list(near["fingerprint"]) == list(plain["fingerprint"])
    rows = list(csv.DictReader(io.StringIO(cellc("enumerate", "5", "--analyze", "--near", A))))
    assert [r["fingerprint"] for r in rows] == list(near["fingerprint"])
    assert [float(r["distance"]) for r in rows] == list(near["distance"])
    assert (near["distance"] >= 1).all() and (near["distance"] == near["distance"].round()).all()  # A has fewer cells
    # an array Model works as the target too, and the CLI's limits hold
    assert list(ca.topology_table(5, near=ca.loads(f"cell S {{ force = xR - xL; }}\narray X {{ cell = S; mass = 1; fingerprint = {A}; }}"))["distance"]) == list(near["distance"])
    with pytest.raises(ValueError, match="at most 16 cells"):
        ca.topology_table(17, near=A, end=1)
    with pytest.raises(TypeError, match="near must be a fingerprint"):
        ca.topology_table(5, near=3)  # type: ignore[arg-type]
