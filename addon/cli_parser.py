"""The command line's parser: the top-level options and one builder per subcommand (what
each takes, its defaults and help), argparse's errors as one line. ``cli`` gives the
handlers that run the commands; ``jobs`` checks the numbers and names."""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

from .core import budget
from .core.frequencies import RENDERED
from .core.numerics import REFERENCE_SAMPLES
from .jobs import (MAX_OUTPUTS, MAX_SAMPLES, MAX_WORKERS, PROG, SHADOW_CHOICES, CliError, as_type,
                   number, whole)
from . import jobs

MAIN_OUTPUT = Path("out")
RENDER_FREQUENCIES = RENDERED
ENGINES = ("software", "cycles", "eevee", "workbench")
#: The deepest Subdivision level bench's --reference-level accepts (each level is 4x the
#: faces; --levels goes to jobs.HIGHEST_LEVEL).
MAX_LEVEL = 10


def _shadows_option(sub):
    sub.add_argument("--shadows", choices=tuple(SHADOW_CHOICES), default="scene",
                     help="scene: each light's Cast Shadow and each object's shadow "
                          "visibility (default); on: every light casts; off: the classic "
                          "formula alone")


def _farm_options(sub, cell):
    farm = sub.add_mutually_exclusive_group()
    farm.add_argument("--scheduler", metavar="ADDRESS",
                      help=f"run each {cell} as a task on a running Dask scheduler, e.g. "
                           "tcp://farm:8786 (workers need the files at the same paths: "
                           "docs/farm.md)")
    farm.add_argument("--workers", type=as_type(whole, 1, MAX_WORKERS), metavar="N",
                      help=f"run each {cell} as a task on N local worker processes (their "
                           "scheduler listens on 127.0.0.1 only)")


def _common(sub, file_help="the .blend file", nargs="?"):
    sub.add_argument("file", nargs=nargs, help=file_help)
    sub.add_argument("--objects", action="append", metavar="NAMES",
                     help="mesh objects, comma-separated (default: every renderable mesh)")
    sub.add_argument("--object", action="append", metavar="NAME",
                     help="one mesh object by its exact name, commas and spaces included "
                          "(repeatable; with or instead of --objects)")
    sub.add_argument("--param", action="append", metavar="NAME=VALUE",
                     help="a model parameter, e.g. shininess=64 or diffuse=0.8,0.2,0.1; "
                          "a colour band (shade, render) as JSON stops, e.g. "
                          "diffuse_ramp='[[0,[0,0,0,1]],[0.5,[1,1,1,1]]]', or read from a "
                          "ColorRamp node of the file: diffuse_ramp='@MATERIAL:NODE' (a "
                          "material's node, else a node group's; its interpolation too)")
    sub.add_argument("--json", action="store_true", help="print a machine-readable report")
    sub.add_argument("--quiet", action="store_true", help="no progress on stderr")
    # argparse %-formats help texts: a literal percent sign is written %%
    sub.add_argument("--max-memory", type=as_type(number, 0.0, jobs.MAX_MEMORY_GB,
                                                  above_low=True), metavar="GB",
                     help=f"memory budget of the job (default: "
                          f"{budget.DEFAULT_FRACTION * 100:.0f}%% of the memory available "
                          "when it starts)")


class _Parser(argparse.ArgumentParser):
    """argparse with its errors as one line (argparse prints the usage too): the command,
    the option and what is wrong, exit 2."""

    def error(self, message):
        # "argument --samples: '0': expected ..." -> "--samples '0': expected ...", the
        # wording of every other bad number (jobs.whole, jobs.number)
        message = re.sub(r"^argument (\S+?)(?:/\S+)?: (?=')", r"\1 ", message)
        command = self.prog.removeprefix(PROG).strip()
        raise CliError(f"{command + ': ' if command else ''}{message} "
                       f"(see {self.prog} --help)")


def build(handlers: dict) -> argparse.ArgumentParser:
    """The command line's parser; ``handlers`` maps each command's handler name (compare,
    render, ...) to the function that runs it (``cli``'s)."""
    top = _Parser(
        prog=PROG, description="Classic shading models, headless. With no arguments: the "
                               "comparison sheet of sample_blends/lookdev.blend into out/.")
    top.add_argument("--models-dir", action="append", metavar="DIR", default=[],
                     help="a folder of your own model .toml files, loaded beside the bundled "
                          "ones (repeatable; give it before the command)")
    sub = top.add_subparsers(dest="command")

    _add_compare(sub, handlers)
    _add_render(sub, handlers)
    _add_shade(sub, handlers)
    _add_bench(sub, handlers)
    _add_fit(sub, handlers)
    _add_models(sub, handlers)
    _add_explore(sub, handlers)
    _add_shade_sphere(sub, handlers)
    _add_demo(sub, handlers)
    return top


def _add_compare(sub, handlers):
    compare = sub.add_parser("compare", help="the comparison sheet: models x frequencies "
                                             "next to a Cycles reference")
    _common(compare, "the .blend file (default: the open file, else sample_blends/lookdev.blend)")
    compare.add_argument("--models", action="append", help="model ids (default: all)")
    compare.add_argument("--frequencies", action="append",
                         help="flat, gouraud, phong (per pixel); default: all three")
    compare.add_argument("--samples", type=as_type(whole, 1, MAX_SAMPLES),
                         default=REFERENCE_SAMPLES,
                         help=f"Cycles samples per pixel of the reference (default "
                              f"{REFERENCE_SAMPLES})")
    compare.add_argument("--resolution", metavar="WxH", help="override the scene's resolution")
    compare.add_argument("--camera", help="camera object (default: the scene's)")
    compare.add_argument("--heatmaps", action=argparse.BooleanOptionalAction, default=True,
                         help="difference heat maps next to the cells (default: on)")
    compare.add_argument("--view-transform", help="show the sheet through this view transform "
                         "(default: the scene's colour management, e.g. AgX, Filmic, Standard)")
    compare.add_argument("--linear-exr", action="store_true", help="also write each cell and "
                         "the reference as a linear float EXR (and its PNG) into OUTPUT/cells")
    compare.add_argument("--fit", action="store_true",
                         help="each cell uses the model's parameters fitted to the object's "
                              "look as Cycles renders it, not the starting rule's")
    compare.add_argument("--incidence", type=as_type(number, 0.0, 90.0), default=45.0,
                         help="angle of incidence of the polar lobe plot, degrees (default 45)")
    compare.add_argument("--output", default=str(MAIN_OUTPUT), help="output folder (default out/)")
    _farm_options(compare, "cell and the reference")
    _shadows_option(compare)
    compare.add_argument("--reference", choices=("direct", "full"), default="direct",
                         help="direct: the same Principled BSDF, lights and shadows, no "
                              "indirect light (default: a cell's error is its model); full: "
                              "path tracing with indirect light")
    compare.set_defaults(run=handlers["compare"])


def _add_render(sub, handlers):
    render = sub.add_parser("render", help="render models x frequencies x frames")
    _common(render)
    render.add_argument("--models", action="append", help="model ids (default blinn_phong)")
    render.add_argument("--frequencies", action="append",
                        help="flat, gouraud, phong (per pixel); flat_normal for the Blender "
                             "engines; default phong")
    render.add_argument("--engine", choices=ENGINES, default="software")
    render.add_argument("--resolution", metavar="WxH")
    render.add_argument("--samples", type=as_type(whole, 1, MAX_SAMPLES),
                        help=f"Cycles / EEVEE samples (1 to {MAX_SAMPLES})")
    render.add_argument("--camera", help="camera object (default: the scene's)")
    render.add_argument("--frames", metavar="A-B",
                        help=f"frame or range within Blender's {jobs.FRAME_MIN} to "
                             f"{jobs.FRAME_MAX} (default: the current frame)")
    render.add_argument("--view-transform", help="for PNG output (default: the scene's colour "
                        "management; EXR is always linear)")
    render.add_argument("--yes", action="store_true",
                        help=f"allow a job of more than {MAX_OUTPUTS} files")
    render.add_argument("--output", default="out/{model}_{frequency}_####.png",
                        help="file pattern with {model} {frequency} {engine} {frame} or #### "
                             "(.png or .exr; default out/{model}_{frequency}_####.png)")
    _farm_options(render, "file (model x frequency x frame)")
    _shadows_option(render)
    render.set_defaults(run=handlers["render"])


def _add_shade(sub, handlers):
    shade = sub.add_parser("shade", help="the software pass on a file's meshes; save the file")
    _common(shade, "the .blend file(s): each is shaded and saved over itself", nargs="*")
    shade.add_argument("--model", default="blinn_phong")
    shade.add_argument("--frequency", default="gouraud", help="flat or gouraud")
    shade.add_argument("--output", help="save to this .blend instead of over the file")
    _farm_options(shade, "file")
    _shadows_option(shade)
    shade.set_defaults(run=handlers["shade"])


def _add_bench(sub, handlers):
    bench = sub.add_parser("bench", help="benchmarks: --time-vs-error")
    _common(bench, "the .blend file (default: the open file, else "
                   "sample_blends/gouraud_highlight.blend)")
    bench.add_argument("--time-vs-error", action="store_true",
                       help="time and error for each model, frequency and tessellation level")
    bench.add_argument("--models", action="append", help="model ids (default: all)")
    bench.add_argument("--frequencies", action="append")
    bench.add_argument("--levels", default="0-5",
                       help=f"Subdivision Surface levels, a level or a range from 0 to "
                            f"{jobs.HIGHEST_LEVEL} (default 0-5)")
    bench.add_argument("--reference-level", type=as_type(whole, 0, MAX_LEVEL),
                       help="level of the per-pixel reference (default: highest level + 1)")
    bench.add_argument("--repeats", type=as_type(whole, 1, jobs.MAX_REPEATS), default=3,
                       help="best of N timings")
    bench.add_argument("--max-error", type=as_type(number, 0.0, math.inf, above_low=True),
                       metavar="E",
                       help="pick, per object, the cheapest setting with RMSE under E")
    bench.add_argument("--resolution", metavar="WxH")
    bench.add_argument("--camera")
    bench.add_argument("--output", default="out/bench", help="output folder (default out/bench)")
    bench.set_defaults(run=handlers["bench"])


def _add_fit(sub, handlers):
    fit = sub.add_parser("fit", help="fit a model to each material's Principled BSDF as "
                                     "Cycles renders it")
    _common(fit)
    fit.add_argument("--model", required=True, help="the model id to fit")
    fit.set_defaults(run=handlers["fit"])


def _add_models(sub, handlers):
    models = sub.add_parser("models", help="list the models and their parameters")
    models.add_argument("--json", action="store_true")
    models.set_defaults(run=handlers["models"])


def _add_explore(sub, handlers):
    explore = sub.add_parser("explore", help="the model explorer: sliders, lobes, a lit "
                                             "sphere and albedo in one HTML page")
    explore.add_argument("--models", action="append", help="model ids (default: all)")
    explore.add_argument("--out", "--output", dest="out", default=str(MAIN_OUTPUT),
                         help="output folder (default out/)")
    explore.add_argument("--json", action="store_true", help="print a machine-readable report")
    explore.set_defaults(run=handlers["explore"])


def _add_shade_sphere(sub, handlers):
    sphere = sub.add_parser("shade-sphere", help="the software pass of every model on a "
                                                 "built-in UV sphere, timed (no Blender)")
    sphere.add_argument("--json", action="store_true", help="print a machine-readable report")
    sphere.set_defaults(run=handlers["shade_sphere"])


def _add_demo(sub, handlers):
    demo = sub.add_parser("demo", help="what make demo runs: the comparison sheet of "
                                       "sample_blends/lookdev.blend into out/ (as no command)")
    demo.set_defaults(run=handlers["main_command"])
