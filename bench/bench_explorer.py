"""Benchmark: frames per second of the model explorer's lit sphere (256 x 256) in headless
Chromium, per model and shading frequency, and the rate of whole redraws (lobes, albedo
curve and spheres) while the light or a slider moves.

The page is the real explorer.html with a script appended that renders each sphere
repeatedly for ``--seconds``, in ten bursts, and writes the best and the median burst's
rate into the DOM (read back with --dump-dom). Headless Chromium here has no GPU: the canvas is drawn by the CPU, and the
JavaScript (the emitted model code and the page's rasterizer) is what is measured.

    .venv-bpy5.3/bin/python bench/bench_explorer.py [--seconds 2] [--models blinn_phong,cook_torrance] [--colorbands]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from addon.core import bundled  # noqa: E402
from addon.core.explorer import explorer_html  # noqa: E402
from tests import browser  # noqa: E402

MEASURE = """
<script>
(function () {
  var sm = window.shadingModels, budget = %(seconds)s * 1000, results = [];
  // Frames per second in bursts of a tenth of the budget: the best burst is the one the
  // other work on the machine disturbed least; the median is typical.
  function rate(fn) {
    fn();  // warm up: the first call compiles
    var rates = [];
    for (var b = 0; b < 10; b++) {
      var frames = 0, start = performance.now(), now = start;
      while (now - start < budget / 10) { fn(); frames++; now = performance.now(); }
      rates.push(frames / ((now - start) / 1000));
    }
    rates.sort(function (x, y) { return x - y; });
    return {best: rates[9], median: (rates[4] + rates[5]) / 2};
  }
  var canvas = document.createElement("canvas");
  canvas.width = canvas.height = 256;
  %(models)s.forEach(function (id) {
    [["phong", 16], ["gouraud", 16], ["gouraud", 64], ["flat", 16], ["flat", 64]].forEach(function (s) {
      sm.state.freq = s[0]; sm.state.res = s[1];
      var k = 0;
      var fps = rate(function () {
        k++; sm.state.light = [Math.sin(k / 50) * 0.6, 0.5, Math.sqrt(1 - 0.25 - 0.36 * Math.pow(Math.sin(k / 50), 2))];
        sm.renderSphere(id, canvas);
      });
      results.push({model: id, frequency: s[0], segments: s[0] === "phong" ? null : s[1], fps: fps});
    });
  });
  sm.state.freq = "phong"; sm.state.models = %(models)s;
  sm.draw();  // builds nothing new: the page's cards are for the hash's models
  var k = 0, first = %(models)s[0], name = sm.models.filter(function (m) { return m.id === first; })[0]
    .inputs.filter(function (i) { return i.type === "float"; })[0].name, start = sm.state.params[first][name];
  // A light drag redraws the spheres and the plots (the albedo curve is cached: it depends
  // on the parameters only); a slider redraws everything, the albedo curve recomputed.
  var light = rate(function () { k++; sm.state.light = [0.6 * Math.sin(k / 50), 0.5, Math.sqrt(0.75 - 0.36 * Math.pow(Math.sin(k / 50), 2))]; sm.draw(); });
  var slider = rate(function () { k++; sm.state.params[first][name] = start * (1 + 0.1 * Math.sin(k)); sm.draw(); });
  var pre = document.createElement("pre"); pre.id = "sm-bench";
  pre.textContent = JSON.stringify({spheres: results, redraw_light: light, redraw_slider: slider,
                                    slider: first + "." + name, agent: navigator.userAgent});
  document.body.appendChild(pre);
})();
</script>
"""


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="per measurement")
    parser.add_argument("--models", default="blinn_phong,cook_torrance")
    parser.add_argument("--colorbands", action="store_true",
                        help="the models with their colour bands (as `explore` writes the page)")
    args = parser.parse_args(argv)
    if browser.CHROMIUM is None:
        print("Chromium is not installed (apt-get install -y chromium)", file=sys.stderr)
        return 1
    registry = bundled(colorbands=args.colorbands)
    ids = [m.strip() for m in args.models.split(",") if m.strip()]
    for model_id in ids:
        registry[model_id]  # an unknown id raises with the list of models
    page = explorer_html(registry).replace(
        "</body>", MEASURE % {"seconds": args.seconds, "models": json.dumps(ids)} + "</body>")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "bench.html"
        path.write_text(page, encoding="utf-8")
        dom, console = browser.dump_dom(path.as_uri(), timeout=600)
    if console:
        print("\n".join(console), file=sys.stderr)
        return 1
    start = dom.index('<pre id="sm-bench">') + len('<pre id="sm-bench">')
    result = json.loads(dom[start:dom.index("</pre>", start)])
    print(f"Explorer lit sphere, 256 x 256, {result['agent'].split(' ')[-2]}, headless, no GPU")
    print(f"{'model':<16}{'frequency':<12}{'segments':>9}{'best fps':>10}{'median':>9}")
    for row in result["spheres"]:
        print(f"{row['model']:<16}{row['frequency']:<12}{row['segments'] or '-':>9}"
              f"{row['fps']['best']:>10.1f}{row['fps']['median']:>9.1f}")
    for key, what in (("redraw_light", "the light moves"),
                      ("redraw_slider", f"a slider ({result['slider']}) moves")):
        print(f"whole redraw (lobes, albedo, {len(ids)} per-pixel spheres) as {what}: best "
              f"{result[key]['best']:.1f}, median {result[key]['median']:.1f} per second")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
