"""The comparison's reports: JSON text (NaN errors become null) and the self-contained HTML
page (images as base64 data URIs, the polar plot as inline SVG, a sortable table).

    report_json(report)                        the JSON text of report.json
    report_html(report, images, polar)         the HTML text of report.html

Files are written by ``core.imageio`` (``write_text``, ``write_png``: atomic).
"""

from __future__ import annotations

import base64
import html
import json
import math
import os

import numpy as np

from . import frequencies
from .imageio import png_bytes

#: How the reports, the sheet and the plots spell each frequency.
FREQUENCY_LABELS = {f: label.lower() for f, label in frequencies.LABELS.items()}


def data_uri_png(rgb) -> str:
    return "data:image/png;base64," + base64.b64encode(png_bytes(rgb)).decode("ascii")


def _json_safe(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.generic):
        return _json_safe(value.item())
    return value


def report_json(report: dict) -> str:
    """JSON text of a report (NaN errors become null)."""
    return json.dumps(_json_safe(report), indent=2, default=str)


_SORT_JS = """
document.querySelectorAll('table.sortable').forEach(function (table) {
  table.querySelectorAll('th').forEach(function (th, col) {
    th.addEventListener('click', function () {
      var body = table.tBodies[0], rows = Array.from(body.rows);
      var up = th.getAttribute('data-order') !== 'up';
      table.querySelectorAll('th').forEach(function (h) { h.removeAttribute('data-order'); });
      th.setAttribute('data-order', up ? 'up' : 'down');
      rows.sort(function (a, b) {
        var x = a.cells[col].getAttribute('data-value'), y = b.cells[col].getAttribute('data-value');
        var nx = parseFloat(x), ny = parseFloat(y);
        var c = (isNaN(nx) || isNaN(ny)) ? String(x).localeCompare(String(y)) : nx - ny;
        return up ? c : -c;
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
// report.html#sort=rmse (or time, max, model, ...) opens the table sorted by that column.
var wanted = location.hash.match(/sort=([a-z]+)/);
if (wanted) {
  var th = document.querySelector('th[data-key="' + wanted[1] + '"]');
  if (th) { th.click(); }
}
"""

_CSS = """
body { background: #111215; color: #ddd; font-family: sans-serif; margin: 20px; }
h1 { font-size: 20px; } h2 { font-size: 16px; margin-top: 28px; }
table { border-collapse: collapse; margin: 10px 0; }
th, td { border: 1px solid #333; padding: 4px 10px; text-align: right; }
th { background: #222; cursor: pointer; user-select: none; }
th[data-order=up]::after { content: ' \\25B2'; } th[data-order=down]::after { content: ' \\25BC'; }
td.name { text-align: left; } td img { display: block; width: 160px; image-rendering: pixelated; }
.grid { display: flex; flex-wrap: wrap; gap: 24px; align-items: flex-start; }
.muted { color: #888; } figure { margin: 0; } figcaption { font-size: 12px; color: #aaa; }
"""


def _colour_note(report: dict) -> str:
    """The HTML paragraph saying which view the images are shown through, and the heat
    maps' scale (empty when the report says neither)."""
    view, scale = report.get("view") or {}, report.get("heat_map_scale")
    parts = []
    if view.get("label"):
        parts.append(f"Images are shown through {html.escape(view['label'])} "
                     f"({html.escape(str(view.get('source', '')))}), as Blender shows "
                     "the render; errors stay linear.")
    if scale:
        parts.append("Difference maps: the largest channel of |cell &minus; reference| in "
                     f"linear values, black at 0 to white at {scale:.4g}.")
    return f'<p class="muted" id="colour">{" ".join(parts)}</p>' if parts else ""


def report_html(report: dict, images: dict, polar: str = "") -> str:
    """The self-contained HTML report: ``report`` as written to report.json; ``images``
    {'sheet': uint8, 'reference': uint8, (model, frequency): uint8, ('heat', model,
    frequency): uint8} become base64 data URIs; ``polar`` is inline SVG."""
    esc = html.escape
    rows = []
    for cell in report["cells"]:
        key = (cell["model"], cell["frequency"])
        thumb = f'<img alt="{esc(cell["model"])} {esc(cell["frequency"])}" ' \
                f'src="{data_uri_png(images[key])}">' if key in images else ""
        failed = esc(f"FAILED: {cell['error']}") if cell.get("error") else ""
        heat = images.get(("heat", *key))
        heat_td = (f'<td><img alt="difference" src="{data_uri_png(heat)}"></td>'
                   if heat is not None else "")

        def num(value, fmt):
            if value is None or (isinstance(value, float) and not math.isfinite(value)):
                return '<td data-value="">n/a</td>'
            return f'<td data-value="{value:.9g}">{format(value, fmt)}</td>'

        rows.append(f'<tr><td class="name" data-value="{esc(cell["model"])}">{esc(cell["model"])}'
                    f'</td><td class="name" data-value="{esc(cell["frequency"])}">'
                    f'{esc(FREQUENCY_LABELS.get(cell["frequency"], cell["frequency"]))}</td>'
                    + num(None if cell.get("seconds") is None else cell["seconds"] * 1e3,
                          ".2f") + num(cell.get("rmse"), ".5f")
                    + num(cell.get("max"), ".4f")
                    + f'<td data-value="{cell.get("pixels", 0)}">{cell.get("pixels", 0)}</td>'
                    + f'<td data-value="">{failed or thumb}</td>{heat_td}</tr>')
    has_heat = any(isinstance(k, tuple) and k and k[0] == "heat" for k in images)
    ref = report.get("reference", {})
    scene = report.get("scene", {})
    head = ('<tr><th data-key="model">model</th><th data-key="frequency">frequency</th>'
            '<th data-key="time">time (ms)</th><th data-key="rmse">RMSE</th>'
            '<th data-key="max">max error</th><th data-key="pixels">pixels</th>'
            '<th data-key="image">image</th>'
            + ('<th data-key="difference">difference</th>' if has_heat else "") + "</tr>")
    took = (f'FAILED: {esc(str(ref["error"]))}' if ref.get("error")
            else f'{ref.get("seconds") or 0:.2f} s')
    ref_img = (f'<figure><img alt="reference" style="width:320px" '
               f'src="{data_uri_png(images["reference"])}"><figcaption>Reference: Cycles, '
               f'{ref.get("samples", "?")} samples, {took}</figcaption>'
               f'</figure>' if "reference" in images else "")
    sheet_img = (f'<img alt="comparison sheet" style="max-width:100%" '
                 f'src="{data_uri_png(images["sheet"])}">' if "sheet" in images else "")
    notes = "".join(f"<li>{esc(str(n))}</li>" for n in report.get("notes", []))
    colour = _colour_note(report)
    explorer = report.get("files", {}).get("explorer")
    shown = ",".join(dict.fromkeys(c["model"] for c in report["cells"]))
    explorer_link = (f'<p><a href="{esc(os.path.basename(explorer))}#models={esc(shown)}">Open the model '
                     f'explorer</a>: these models\' parameters, lobes, lit spheres and albedo, '
                     f'live.</p>' if explorer else "")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>Shading Models: comparison of {esc(str(scene.get('file', '')))}</title>
<style>{_CSS}</style></head><body>
<h1>Shading Models: comparison sheet of {esc(str(scene.get('file', '')))}</h1>
<p class="muted">Objects: {esc(', '.join(scene.get('objects', [])))}. Lights: {esc(', '.join(scene.get('lights', [])))}.
{scene.get('resolution', ['?', '?'])[0]} x {scene.get('resolution', ['?', '?'])[1]} px. Errors are in linear radiance over the pixels covered
both in the cell and in the reference; time is the software render of the cell. Click a column heading to sort.</p>
{colour}
{explorer_link}
<div class="grid">{ref_img}<figure>{polar}<figcaption>Each model's lobe (reflected radiance per unit irradiance) over the plane of incidence</figcaption></figure></div>
<h2>Cells</h2>
<table class="sortable" id="cells"><thead>{head}</thead><tbody>
{''.join(rows)}
</tbody></table>
<h2>The sheet</h2>
{sheet_img}
<ul class="muted">{notes}</ul>
<script>{_SORT_JS}</script>
</body></html>
"""
