"""cli_parser: each subcommand's options, defaults and handler, and argparse's errors as
the one line every other bad input gets (exit 2)."""

import pytest

from addon import cli_parser, jobs
from addon.core.numerics import REFERENCE_SAMPLES
from addon.jobs import CliError

HANDLERS = ("compare", "render", "shade", "bench", "fit", "models", "explore", "shade_sphere",
            "main_command")


@pytest.fixture
def parser():
    return cli_parser.build({name: name for name in HANDLERS})


@pytest.mark.parametrize("argv, handler", [
    (["compare"], "compare"), (["render"], "render"), (["shade"], "shade"),
    (["bench"], "bench"), (["fit", "--model", "lambert"], "fit"), (["models"], "models"),
    (["explore"], "explore"), (["shade-sphere"], "shade_sphere"), (["demo"], "main_command")])
def test_each_command_runs_its_handler(parser, argv, handler):
    assert parser.parse_args(argv).run == handler


def test_the_defaults_are_the_documented_ones(parser):
    compare = parser.parse_args(["compare"])
    assert (compare.samples, compare.shadows, compare.heatmaps, compare.reference,
            compare.output, compare.incidence) == (REFERENCE_SAMPLES, "scene", True, "direct",
                                                   "out", 45.0)
    render = parser.parse_args(["render"])
    assert (render.engine, render.output) == ("software", "out/{model}_{frequency}_####.png")
    shade = parser.parse_args(["--models-dir", "mine", "shade", "a.blend", "b.blend"])
    assert (shade.file, shade.model, shade.frequency, shade.models_dir) == \
        (["a.blend", "b.blend"], "blinn_phong", "gouraud", ["mine"])
    assert parser.parse_args(["explore", "--output", "x"]).out == "x"


def test_a_bad_number_is_one_line_naming_command_option_and_help(parser):
    with pytest.raises(CliError) as error:
        parser.parse_args(["compare", "--samples", "0"])
    assert str(error.value) == (f"compare: --samples '0': expected a whole number from 1 to "
                                f"{jobs.MAX_SAMPLES} (see shading_models compare --help)")
    assert error.value.code == 2


def test_other_argparse_errors_are_one_line_too(parser):
    with pytest.raises(CliError, match=r"^render: argument --workers: not allowed with "
                                       r"argument --scheduler \(see shading_models render"):
        parser.parse_args(["render", "--scheduler", "tcp://x:1", "--workers", "2"])
    with pytest.raises(CliError, match=r"^argument command: invalid choice: 'paint'"):
        parser.parse_args(["paint"])
    with pytest.raises(CliError, match=r"^fit: the following arguments are required: --model"):
        parser.parse_args(["fit"])
    with pytest.raises(CliError, match=r"^shade: argument --shadows: invalid choice: 'maybe'"):
        parser.parse_args(["shade", "--shadows", "maybe"])


def test_bounds_come_from_jobs(parser):
    assert parser.parse_args(["render", "--workers", str(jobs.MAX_WORKERS)]).workers == \
        jobs.MAX_WORKERS
    for argv in (["render", "--workers", str(jobs.MAX_WORKERS + 1)],
                 ["bench", "--reference-level", str(cli_parser.MAX_LEVEL + 1)],
                 ["compare", "--incidence", "90.5"], ["bench", "--max-error", "0"]):
        with pytest.raises(CliError):
            parser.parse_args(argv)
