"""The tour notebook runs from top to bottom without an error (nbclient, a real kernel)."""

import os

import nbformat
from nbclient import NotebookClient

from conftest import REPO


def test_the_tour_notebook_runs() -> None:
    path = os.path.join(REPO, "examples", "notebooks", "tour.ipynb")
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": os.path.dirname(path)}}).execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors, errors
    images = sum(1 for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if "image/png" in o.get("data", {}))
    assert images >= 4, f"expected the tour's plots, found {images}"
    html = [o["data"]["text/html"] for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if "text/html" in o.get("data", {})]
    assert any("<svg" in h and "Thesis6" in h for h in html), "the model shows its drawing"
    assert any("F_L" in h and "<table" in h for h in html), "a result's DataFrame"
