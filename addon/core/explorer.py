"""The model explorer: one self-contained HTML page (no network, no external scripts, no
build step) with every model's parameters as sliders, its lobe, a lit sphere and its
directional albedo, live, computed by JavaScript emitted from the same IR as the numpy
pass (``js_backend``), so its numbers are the numpy pass's (tested in Chromium).

    write_explorer(out_dir, models)   -> out_dir/explorer.html
    explorer_html(models)             the page's text

The page is assembled here from two parts: its fixed text (``explorer_page``: the HTML,
the style sheet, the script) and the data it embeds (``explorer_data``), made once by the
core's own code: the tessellated spheres (``primitives.uv_sphere``, their face
normals by ``geometry.face_normals``), the quadrature of the albedo (``brdf``), the lobe's
angles, luminance weights and palette (``compare``). The page exposes

    window.shadingModels.models                       [{id, name, inputs: [...]}, ...]
    window.shadingModels.evaluate(id, params, N, L, V, E)   one light's RGB radiance
    window.shadingModels.albedo(id, params, thetas)   rho(theta_i) per channel

A URL hash sets the state, e.g. ``explorer.html#models=phong,lambert&theta=30&freq=gouraud
&res=16&light=0.3,0.5,0.81&phong.shininess=100``; the page keeps the hash up to date.
"""

from __future__ import annotations

import html
import json
from pathlib import Path

from .explorer_bands import BAND_CSS, BAND_JS
from .explorer_data import PAGE_ALBEDO_NODES, model_entry, page_data
from .explorer_page import CSS, PAGE, UI_JS
from .imageio import write_text
from .js_backend import JS_RUNTIME, JsBackendError

__all__ = ["PAGE_ALBEDO_NODES", "explorer_html", "write_explorer"]


def _script_json(value) -> str:
    return json.dumps(value, separators=(",", ":")).replace("</", "<\\/")


def explorer_html(models, report=None) -> str:
    """The page for ``models`` (an iterable of core Models, e.g. a Registry).

    A model the JavaScript backend cannot emit (an operation without JavaScript) is left
    out of the page, which says so and why, and ``report(message)`` is called with the
    reason; the other models are there."""
    models = list(models)
    entries, left_out = [], []
    for model in models:
        try:
            entries.append(model_entry(model))
        except JsBackendError as exc:
            left_out.append(f"{model.id}: {exc}")
            if report is not None:
                report(f"explorer: left out {model.id}: {exc}")
    code = ",\n".join(
        f"{json.dumps(e['id'])}: {{prepare: {e['code']['prepare']},\nshade: {e['code']['shade']}}}"
        for e in entries)
    described = [{k: v for k, v in e.items() if k != "code"} for e in entries]
    shown = [m for m in models if m.id in {e["id"] for e in entries}]
    notice = "".join(f"<p class=\"warning\">Not shown: {html.escape(line)}</p>"
                     for line in left_out)
    return (PAGE.replace("/*CSS*/", CSS)
            .replace("/*BAND_CSS*/", BAND_CSS)
            .replace("<!--NOTICE-->", notice)
            .replace("/*RUNTIME*/", JS_RUNTIME)
            .replace("/*BANDS*/", BAND_JS)
            .replace("/*CODE*/", code)
            .replace("/*MODELS*/", _script_json(described))
            .replace("/*DATA*/", _script_json(page_data(shown)))
            .replace("/*UI*/", UI_JS))


def write_explorer(out_dir, models, report=None) -> Path:
    """Write ``out_dir/explorer.html`` (atomically); returns its path. ``report`` as for
    explorer_html."""
    return write_text(Path(out_dir) / "explorer.html", explorer_html(list(models), report))

