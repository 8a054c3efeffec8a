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
