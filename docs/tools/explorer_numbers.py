"""Remake the numbers of docs/explorer.md: every bundled model's directional albedo and
reciprocity (core.brdf, float64), the albedo curves as a PNG and the lobes at 45 degrees.

    .venv-bpy5.3/bin/python docs/tools/explorer_numbers.py [--screenshot]

Writes docs/explorer.json (the numbers tests/core/test_brdf.py pins), docs/images/
explorer_albedo.png, docs/images/explorer_lobes.png, and the tables of docs/explorer.md
between its <!-- numbers --> and <!-- /numbers --> markers. About 20 s. With --screenshot
also docs/images/explorer.png: the page in headless Chromium (tests/browser.py).
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from addon.core import brdf, bundled  # noqa: E402
from addon.core.imageio import write_png, write_text  # noqa: E402
from addon.core.lobes import lobe_curves  # noqa: E402
from addon.core.plots import curve_plot, polar_plot_image  # noqa: E402
from addon.core.report import report_json  # noqa: E402

DOCS = ROOT / "docs"
NUMBERS = DOCS / "explorer.json"
PAGE = DOCS / "explorer.md"

#: The normalized Blinn-Phong lobe's (p + 8) / (8 pi) over a range of exponents, with twice
#: the table's nodes (the sharpest lobes grazing the horizon need them).
BLINN_SHININESS = (1.0, 4.0, 16.0, 32.0, 64.0, 256.0, 1000.0)
BLINN_NODES = (2 * brdf.ALBEDO_NODES[0], 2 * brdf.ALBEDO_NODES[1])


def blinn_sweep() -> list[dict]:
    model = bundled()["blinn_phong"]
    rows = []
    for p in BLINN_SHININESS:
        params = {**brdf.variants(model)["lobe"], "normalize_specular": True, "shininess": p}
        rho = brdf.directional_albedo(model, params, nodes=BLINN_NODES).max(axis=1)
        rows.append({"shininess": p, "normal_albedo": float(rho[0]),
                     "max_albedo": float(rho.max()),
                     "at_theta": float(brdf.ALBEDO_ANGLES[int(np.argmax(rho))]),
                     "quadrature_error": brdf.albedo_error(model, params, nodes=BLINN_NODES)})
    return rows


def table(rows) -> str:
    lines = ["| model | settings | rho at 0 deg | max rho (at) | quadrature error | "
             "max abs f(l,v) - f(v,l) (1/sr) | relative |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| `{r['model']}` | {r['variant']} | {r['normal_albedo']:.5f} | "
                     f"{r['max_albedo']:.5f} ({r['at_theta']:.0f} deg) | "
                     f"{r['quadrature_error']:.1e} | {r['reciprocity_absolute']:.3g} | "
                     f"{r['reciprocity_relative']:.2g} |")
    return "\n".join(lines)


def sweep_table(rows) -> str:
    lines = ["| shininess p | rho at 0 deg | max rho (at) | quadrature error |",
             "|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['shininess']:g} | {r['normal_albedo']:.5f} | "
                     f"{r['max_albedo']:.5f} ({r['at_theta']:.0f} deg) | "
                     f"{r['quadrature_error']:.1e} |")
    return "\n".join(lines)


def albedo_sheet(rows) -> np.ndarray:
    """One panel per model (its settings as curves), two panels a row."""
    panels = []
    for model in dict.fromkeys(r["model"] for r in rows):
        series = {r["variant"].upper(): (r["thetas"], r["albedo"]) for r in rows
                  if r["model"] == model}
        panels.append(curve_plot(series, f"{model.upper()}: ALBEDO AGAINST INCIDENCE",
                                 "ANGLE OF INCIDENCE (DEG)", (0.0, 90.0)))
    height = max(p.shape[0] for p in panels)
    panels = [np.pad(p, ((0, height - p.shape[0]), (0, 0), (0, 0)), constant_values=255)
              for p in panels]
    if len(panels) % 2:
        panels.append(np.full_like(panels[0], 255))
    return np.concatenate([np.concatenate(panels[k:k + 2], axis=1)
                           for k in range(0, len(panels), 2)], axis=0)


SCREENSHOT_VIEW = "models=blinn_phong,cook_torrance,phong&theta=45&freq=gouraud&res=16"


def screenshot(path: Path) -> None:
    import tempfile

    from addon.core.explorer import write_explorer
    from tests import browser

    with tempfile.TemporaryDirectory() as folder:
        page = write_explorer(folder, bundled())
        console = browser.screenshot(f"{page.as_uri()}#{SCREENSHOT_VIEW}", path, (1300, 1020))
    if console:
        raise RuntimeError("the page logged: " + "; ".join(console))


#: The band editor's picture: a three-band cel look (constant interpolation) on Blender
#: Internal's diffuse, and a specular band, as `explore` writes the page.
BANDS_VIEW = ("models=blender_internal&theta=40&freq=phong&light=-0.45,0.55,0.7&E=3"
              "&blender_internal.use_diffuse_ramp=1&blender_internal.diffuse_ramp_interpolation=constant"
              "&blender_internal.diffuse_ramp=0,0.05,0.05,0.2,1;0.3,0.3,0.3,0.8,1;0.65,0.9,0.9,1,1"
              "&blender_internal.use_specular_ramp=1&blender_internal.specular_ramp_interpolation=constant"
              "&blender_internal.specular_ramp=0,0,0,0,0;0.45,1,1,0.8,1"
              "&blender_internal.diffuse_color=0.9,0.6,0.3&blender_internal.specular_hardness=30")
CARD = """<script>(function () {
function rect(e) { var r = e.getBoundingClientRect(); return [r.left, r.top, r.width, r.height].map(Math.round); }
var p = document.createElement("pre"); p.id = "sm-card";
p.textContent = JSON.stringify([rect(document.getElementById("model-blender_internal")),
  rect(document.getElementById("sphere-blender_internal")),
  rect(document.getElementById("band-blender_internal-diffuse_ramp").parentNode)]);
document.body.appendChild(p); })();</script>"""


def screenshot_bands(path: Path) -> None:
    """Blender Internal's card with its bands edited (BANDS_VIEW): its title and sphere
    above its diffuse band's editor, cut from a screenshot of the page."""
    import tempfile

    from addon.core.explorer import explorer_html
    from addon.core.imageio import read_png
    from tests import browser

    with tempfile.TemporaryDirectory() as folder:
        page = Path(folder) / "explorer.html"
        page.write_text(explorer_html([bundled(colorbands=True)["blender_internal"]])
                        .replace("</body>", CARD + "</body>"), encoding="utf-8")
        shot = Path(folder) / "shot.png"
        dom, console = browser.capture(f"{page.as_uri()}#{BANDS_VIEW}", shot, (1300, 2400))
        if console:
            raise RuntimeError("the page logged: " + "; ".join(console))
        start = dom.index('<pre id="sm-card">') + len('<pre id="sm-card">')
        card, sphere, editor = json.loads(dom[start:dom.index("</pre>", start)])
        image = read_png(shot)[..., :3]
        left, right = card[0], card[0] + card[2]
        top = image[card[1]:sphere[1] + sphere[3] + 2, left:right]
        band = image[editor[1] - 4:editor[1] + editor[3] + 4, left:right]
        write_png(path, np.concatenate([top, band]))


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if "--screenshot" in argv:
        screenshot(DOCS / "images" / "explorer.png")
        screenshot_bands(DOCS / "images" / "explorer_bands.png")
    registry = bundled()
    rows = [row for model in registry for row in brdf.study(model)]
    sweep = blinn_sweep()
    numbers = {"nodes": list(brdf.ALBEDO_NODES), "thetas": [float(t) for t in brdf.ALBEDO_ANGLES],
               "rows": rows, "blinn_phong_normalized": sweep}
    write_text(NUMBERS, report_json(numbers) + "\n")
    write_png(DOCS / "images" / "explorer_albedo.png", albedo_sheet(rows))
    curves = lobe_curves({m.id.upper(): (m, {}) for m in registry}, 45.0)
    write_png(DOCS / "images" / "explorer_lobes.png", polar_plot_image(curves, 45.0, 420))
    text = PAGE.read_text()
    block = (f"<!-- numbers -->\n{table(rows)}\n\nThe normalized Blinn-Phong lobe alone "
             f"(`normalize_specular = true`, `specular` 1, `diffuse` 0) over its exponent, "
             f"with {BLINN_NODES[0]} x {BLINN_NODES[1]} nodes:\n\n"
             f"{sweep_table(sweep)}\n<!-- /numbers -->")
    text, count = re.subn(r"<!-- numbers -->.*?<!-- /numbers -->", lambda m: block, text,
                          flags=re.S)
    if count != 1:
        print(f"{PAGE}: no <!-- numbers --> ... <!-- /numbers --> block", file=sys.stderr)
        return 1
    write_text(PAGE, text)
    print(table(rows))
    print()
    print(sweep_table(sweep))
    print(f"Wrote {NUMBERS}, docs/images/explorer_albedo.png, docs/images/explorer_lobes.png"
          f"{', docs/images/explorer.png, explorer_bands.png' if '--screenshot' in argv else ''} and the tables "
          f"of {PAGE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
