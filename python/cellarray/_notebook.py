"""How a model shows itself in a notebook (``Model._repr_html_``): its drawing, as ``cellc
draw`` makes it, beside its sizes and its inputs, outputs and params."""

from __future__ import annotations

import html
from typing import TYPE_CHECKING, Iterable

if TYPE_CHECKING:
    from . import Model

#: Names listed in full up to this many; beyond, the first ones and a count.
SHOWN = 12


def _names(names: Iterable[str]) -> str:
    items = list(names)
    shown = ", ".join(f"<code>{html.escape(n)}</code>" for n in items[:SHOWN])
    more = f" … and {len(items) - SHOWN} more" if len(items) > SHOWN else ""
    return (shown + more) or "<i>none</i>"


def model_html(m: "Model") -> str:
    """The model as an HTML block: the drawing (or why there is none), a table of its sizes
    and names."""
    try:
        picture = f'<div style="max-width:100%;overflow:auto">{m.svg()}</div>'
    except ValueError as e:
        picture = f"<p><i>no drawing: {html.escape(str(e))}</i></p>"
    params = ", ".join(f"<code>{html.escape(k)}</code> = {v:g}" for k, v in list(m.params.items())[:SHOWN]) or "<i>none</i>"
    rows = [
        ("states", f"{len(m.state_names)}: {_names(m.state_names)}"),
        ("inputs", f"{len(m.input_names)}: {_names(m.input_names)}"),
        ("controls", _names(m.control_names)),
        ("outputs", f"{len(m.output_names)}: {_names(m.output_names)}"),
        ("params", params),
        ("linear", "yes" if m.is_linear else "no"),
    ]
    table = "".join(f'<tr><th style="text-align:left">{k}</th><td style="text-align:left">{v}</td></tr>' for k, v in rows)
    return f"<div><p><b>cellarray.Model <code>{html.escape(m.name)}</code></b></p>{picture}<table>{table}</table></div>"
