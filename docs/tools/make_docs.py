"""Remake every image and number of the docs from the current code (``make docs``).

    .venv-bpy5.3/bin/python docs/tools/make_docs.py [--only STEP ...] [--list]
    python docs/tools/make_docs.py --check        (no Blender: the text steps, changing nothing)

Steps, in order (each page keeps the command that makes its figure; this script runs what
the pages show, so a page cannot show a command that does not make its image):

  inputs         docs/models.md: each model's parameter list, from its file
  numbers        the numbers the pages state between <!-- number NAME --> and
                 <!-- /number --> (NUMBERS below: each measured from the code)
  commands       every ```sh block of README.md and docs/*.md that writes into
                 docs/images/, run as shown (this Python in place of .venv-bpy*/bin/python),
                 but for the blocks a step of their own runs (BLOCK_STEPS):
  ramps          the block of docs/models.md that makes docs/images/ramps_sheet.png (the
                 comparison sheet of sample_blends/ramps.blend)
  demo           what make demo writes, its sheet copied to docs/images/lookdev_sheet.png
                 and its report's screenshot (report_chromium.png, where Chromium is)
  panel          docs/panel.txt and README's sketch of the panel (panel_sketch.py)
  explorer       docs/explorer.json and its plots (explorer_numbers.py; the screenshot
                 docs/images/explorer.png only where Chromium is installed)
  time-vs-error  bench/bench_time_vs_error.py into docs/images/, its table into
                 docs/comparing.md (about two minutes)
  fit            docs/fitting.md's tables (docs/tools/fit_table.py; about 7 minutes)

The pages' images are made with the main Blender (the Makefile's MAIN_BLENDER);
docs/images/MADE_WITH.txt records which, and tests/blender/test_docs.py compares the
documented commands' outputs with the images on that Blender. ``--check`` exits 1 and
lists the pages whose parameter lists or numbers differ from what the code gives
(tests/core/test_docs_numbers.py runs the same check).
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
IMAGES = DOCS / "images"
sys.path.insert(0, str(ROOT))

#: How a page writes the venv's Python; the script runs its own in its place.
VENV_PYTHON = re.compile(r"(?<![\w/.-])\.venv-bpy[\d.]+/bin/python\b")
SH_BLOCK = re.compile(r"```sh\n(.*?)```", re.S)


def pages() -> list[Path]:
    return [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]


# -- inputs: each model's parameters, from its file ---------------------------------------

INPUTS_BLOCK = re.compile(r"<!-- inputs (\w+) -->\n.*?<!-- /inputs -->", re.S)


def input_list(inputs: dict) -> str:
    """Parameters as the page lists them: the values ``models`` prints."""
    from addon.cli import _bounds_text

    lines = ["| parameter | type | default | range or choices | meaning |", "|---|---|---|---|---|"]
    for name, spec in inputs.items():
        default = spec.default
        if isinstance(default, (list, tuple)):
            default = ", ".join(f"{v:g}" for v in default)
        elif isinstance(default, bool):
            default = str(default).lower()
        elif isinstance(default, float):
            default = f"{default:g}"
        bounds = _bounds_text(spec).replace("one of ", "").replace("range ", "")
        lines.append(f"| `{name}` | {spec.type} | {default} | {bounds} | {spec.description} |")
    return "\n".join(lines)


def inputs_of(name: str) -> dict:
    """'common': the light falloff's parameters every model has (core.lighting); a model
    id: that model's own, without the common ones it keeps as they are."""
    from addon.core import lighting, models

    if name == "common":
        return dict(lighting.COMMON_INPUTS)
    return {n: spec for n, spec in models.bundled()[name].inputs.items()
            if lighting.COMMON_INPUTS.get(n) != spec}


def with_inputs(text: str) -> str:
    return INPUTS_BLOCK.sub(lambda m: f"<!-- inputs {m[1]} -->\n{input_list(inputs_of(m[1]))}"
                                      f"\n<!-- /inputs -->", text)


# -- numbers: what the pages state, measured ---------------------------------------------

NUMBER = re.compile(r"<!-- number (\w+) -->(.*?)<!-- /number -->")
#: Times a run measures (the demo step writes them); no check compares them, since a time
#: depends on the machine.
MEASURED = re.compile(r"<!-- measured (\w+) -->(.*?)<!-- /measured -->")


def largest_model_kb() -> str:
    """The largest bundled model file, in KB (docs/limits.md)."""
    biggest = max(p.stat().st_size for p in (ROOT / "nodegroups").glob("*.toml"))
    return f"{biggest / 1000:.0f}"


def explorer_mb() -> str:
    """The size of the explorer page of every bundled model, as ``explore`` writes it (with
    their colour bands), in MB (docs/explorer.md)."""
    from addon.core import bundled
    from addon.core.explorer import write_explorer

    with tempfile.TemporaryDirectory() as folder:
        page = write_explorer(folder, bundled(colorbands=True))
        return f"{page.stat().st_size / 1e6:.2f}"


def model_count() -> str:
    from addon.core import bundled

    return str(len(list(bundled())))


def demo_cells() -> str:
    """The demo sheet's cells: every bundled model at each of the three frequencies."""
    from addon import cli
    from addon.core import bundled

    return str(len(list(bundled())) * len(cli.RENDER_FREQUENCIES))


def max_level() -> str:
    from addon import cli

    return str(cli.MAX_LEVEL)


#: name -> the function that measures it (no Blender needed for any of these)
NUMBERS = {f.__name__: f for f in (largest_model_kb, explorer_mb, model_count, demo_cells,
                                   max_level)}


def with_numbers(text: str, measured: dict) -> str:
    def value(match):
        if match[1] not in NUMBERS:
            raise KeyError(f"unknown number {match[1]!r} (make_docs.NUMBERS)")
        if match[1] not in measured:
            measured[match[1]] = NUMBERS[match[1]]()
        return f"<!-- number {match[1]} -->{measured[match[1]]}<!-- /number -->"

    return NUMBER.sub(value, text)


def stale_pages() -> list[str]:
    """Pages whose parameter lists or numbers differ from what the code gives now."""
    measured, stale = {}, []
    for page in pages():
        text = page.read_text()
        if with_numbers(with_inputs(text), measured) != text:
            stale.append(str(page.relative_to(ROOT)))
    return stale


def write_text_steps() -> None:
    measured = {}
    for page in pages():
        text = page.read_text()
        new = with_numbers(with_inputs(text), measured)
        if new != text:
            page.write_text(new)
            print(f"updated {page.relative_to(ROOT)}")


# -- commands: what the pages show, run ---------------------------------------------------

def image_blocks() -> list[tuple[Path, str]]:
    """(page, block) of every sh block that writes into docs/images/."""
    found = []
    for page in pages():
        for block in SH_BLOCK.findall(page.read_text()):
            code = re.sub(r"#.*", "", block)  # a comment naming docs/images writes nothing
            if "docs/images/" in code and VENV_PYTHON.search(code):
                found.append((page, block))
    return found


def runnable(block: str, python: str = sys.executable) -> str:
    """The block as bash runs it: the page's venv Python replaced by ``python``."""
    return VENV_PYTHON.sub(lambda m: python, block)


def run_block(block: str, cwd=ROOT) -> None:
    subprocess.run(["bash", "-e", "-c", runnable(block)], cwd=cwd, check=True)


#: Steps that run one page block alone (``--only NAME``): step -> the image its block writes.
BLOCK_STEPS = {"ramps": "ramps_sheet.png"}


def block_step(block: str) -> str | None:
    """The step of its own that runs ``block`` (BLOCK_STEPS), or None: the commands step."""
    return next((step for step, image in BLOCK_STEPS.items()
                 if f"docs/images/{image}" in block), None)


def commands(step: str | None = None) -> None:
    """The page blocks of ``step`` (None: every block no step of its own runs), as shown."""
    for page, block in image_blocks():
        if block_step(block) != step:
            continue
        print(f"{page.relative_to(ROOT)}:\n{block}", flush=True)
        run_block(block)


def ramps() -> None:
    commands("ramps")


def write_measured(values: dict) -> None:
    for page in pages():
        text = page.read_text()
        new = MEASURED.sub(lambda m: f"<!-- measured {m[1]} -->{values.get(m[1], m[2])}"
                                     f"<!-- /measured -->", text)
        if new != text:
            page.write_text(new)
            print(f"updated {page.relative_to(ROOT)}")


def demo() -> None:
    out = ROOT / "out"
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "addon", "demo"], cwd=ROOT, check=True)
    seconds = time.perf_counter() - start
    shutil.copyfile(out / "sheet.png", IMAGES / "lookdev_sheet.png")
    write_measured({"demo_seconds": f"{seconds:.0f}"})
    report_screenshot()


#: The report's screenshot (docs/comparing.md): the demo's report, sorted by RMSE.
REPORT_VIEW, REPORT_SIZE = "sort=rmse", (1300, 1500)


def report_screenshot() -> None:
    """docs/images/report_chromium.png from the demo's out/report.html, where Chromium is
    installed (tests/browser.py); elsewhere the image is left as it is, and said so."""
    from tests import browser

    page = ROOT / "out" / "report.html"
    if browser.CHROMIUM is None:
        print("Chromium is not installed: docs/images/report_chromium.png is left as it is")
        return
    console = browser.screenshot(f"{page.as_uri()}#{REPORT_VIEW}",
                                 IMAGES / "report_chromium.png", REPORT_SIZE)
    if console:
        raise SystemExit("the report logged: " + "; ".join(console))


def panel() -> None:
    subprocess.run([sys.executable, str(DOCS / "tools" / "panel_sketch.py"),
                    str(DOCS / "panel.txt")], cwd=ROOT, check=True)


def explorer() -> None:
    from tests import browser

    argv = ["--screenshot"] if browser.CHROMIUM else []
    if not argv:
        print("Chromium is not installed: docs/images/explorer.png is left as it is")
    subprocess.run([sys.executable, str(DOCS / "tools" / "explorer_numbers.py"), *argv],
                   cwd=ROOT, check=True)


TIME_VS_ERROR = re.compile(r"<!-- time_vs_error -->\n.*?<!-- /time_vs_error -->", re.S)


def time_vs_error_section(report: dict) -> str:
    """docs/comparing.md's account of a time-against-error run: when and where it ran, the
    table (each cell: ms, RMSE; **P** on the model's Pareto front) and the --max-error
    picks, from the run's JSON."""
    from addon.cli import pick_line
    from addon.core.plots import pareto_front

    machine = report["machine"]
    lines = [f"Measured {machine['date']}, bpy {machine['blender']}, numpy {machine['numpy']}, "
             f"{machine['cpus']} CPU cores, no GPU, {report['scene']['resolution'][0]} x "
             f"{report['scene']['resolution'][1]} px, best of {report['repeats']} "
             f"({machine['wall_seconds']:.0f} s). Each cell: time in ms, RMSE; **P** marks "
             f"the model's Pareto front (no other setting is both faster and more exact).",
             "", "| model | level | faces | flat: ms, RMSE | Gouraud: ms, RMSE | "
                 "per pixel: ms, RMSE |", "|---|---|---|---|---|---|"]
    for model in dict.fromkeys(r["model"] for r in report["rows"]):
        rows = [r for r in report["rows"] if r["model"] == model]
        front = {id(rows[k]) for k in pareto_front([(r["seconds"], r["rmse"]) for r in rows])}
        for level in dict.fromkeys(r["level"] for r in rows):
            cells = {r["frequency"]: r for r in rows if r["level"] == level}
            text = [f"{cells[f]['seconds'] * 1e3:.1f}, {cells[f]['rmse']:.2g}"
                    + (" **P**" if id(cells[f]) in front else "") if f in cells else ""
                    for f in ("flat", "gouraud", "phong")]
            faces = next(iter(cells.values()))["faces"]
            lines.append(f"| {model} | {level} | {faces} | " + " | ".join(text) + " |")
    if report.get("picks"):
        lines += ["", f"The cheapest setting per object under RMSE {report['max_error']:g} "
                      f"(`--max-error`), from the same run:", "", "```"]
        lines += [pick_line(pick) for pick in report["picks"]]
        lines.append("```")
    return "\n".join(lines)


def time_vs_error() -> None:
    import json

    subprocess.run([sys.executable, str(ROOT / "bench" / "bench_time_vs_error.py"),
                    "--output", str(IMAGES)], cwd=ROOT, check=True)
    report = json.loads((IMAGES / "time_vs_error.json").read_text())
    page = DOCS / "comparing.md"
    text, count = TIME_VS_ERROR.subn(
        lambda m: f"<!-- time_vs_error -->\n{time_vs_error_section(report)}\n"
                  f"<!-- /time_vs_error -->", page.read_text())
    if count != 1:
        raise SystemExit(f"{page}: no <!-- time_vs_error --> block")
    page.write_text(text)


FIT_TABLE = re.compile(r"<!-- fit_table -->\n.*?<!-- /fit_table -->", re.S)


def fit() -> None:
    """docs/fitting.md's tables: fit_table.py's output (every sample material, every model;
    then the lookdev sheet's RMSE with the rule and with the fit)."""
    result = subprocess.run([sys.executable, str(DOCS / "tools" / "fit_table.py")], cwd=ROOT,
                            check=True, capture_output=True, text=True)
    table = result.stdout[result.stdout.index("| file |"):].strip()
    page = DOCS / "fitting.md"
    text, count = FIT_TABLE.subn(lambda m: f"<!-- fit_table -->\n{table}\n<!-- /fit_table -->",
                                 page.read_text())
    if count != 1:
        raise SystemExit(f"{page}: no <!-- fit_table --> block")
    page.write_text(text)


STEPS = {"inputs": write_text_steps, "numbers": write_text_steps, "commands": commands,
         "ramps": ramps, "demo": demo, "panel": panel, "explorer": explorer, "time-vs-error": time_vs_error,
         "fit": fit}


def made_with() -> None:
    import bpy
    import numpy

    (IMAGES / "MADE_WITH.txt").write_text(
        f"bpy {bpy.app.version_string}, numpy {numpy.__version__}, "
        f"{time.strftime('%Y-%m-%d')}\n")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", choices=list(STEPS), help="these steps alone")
    parser.add_argument("--list", action="store_true", help="list the steps and the page "
                        "blocks the commands step runs")
    parser.add_argument("--check", action="store_true",
                        help="change nothing; exit 1 if a page's lists or numbers are stale")
    args = parser.parse_args(argv)
    if args.list:
        for name in STEPS:
            print(name)
        for page, block in image_blocks():
            print(f"  {page.relative_to(ROOT)}: {block.splitlines()[0][:100]}")
        return 0
    if args.check:
        stale = stale_pages()
        for page in stale:
            print(f"{page}: stale (run make docs)")
        return 1 if stale else 0
    done = set()
    for name in args.only or STEPS:
        step = STEPS[name]
        if step in done:
            continue
        print(f"== {name}", flush=True)
        step()
        done.add(step)
    if set(args.only or STEPS) - {"inputs", "numbers"}:
        made_with()
    return 0


if __name__ == "__main__":
    sys.exit(main())
