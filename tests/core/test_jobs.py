"""jobs: the command line's input checked once (numbers, frames, names, parameters,
output patterns, folders), every refusal one CliError line naming the option."""

import argparse
import math
from pathlib import Path

import pytest

from addon import jobs
from addon.jobs import CliError


@pytest.mark.parametrize("text", ["0", "11", "1.5", "", "+", "1" * 21, " 3x"])
def test_whole_refuses_what_is_not_a_whole_number_in_range(text):
    with pytest.raises(CliError) as error:
        jobs.whole("--samples", text, 1, 10)
    assert str(error.value) == f"--samples {text!r}: expected a whole number from 1 to 10"
    assert error.value.code == 2


@pytest.mark.parametrize("text, bounds, shown", [
    ("nan", (0.0, 90.0, False), "within [0, 90]"), ("inf", (0.0, math.inf, False), "of at least 0"),
    ("0", (0.0, math.inf, True), "above 0"), ("1e999", (0.0, 1.5, True), "within (0, 1.5]"),
    ("abc", (-1.0, 1.0, False), "within [-1, 1]")])
def test_number_refuses_non_finite_and_out_of_range_saying_the_range(text, bounds, shown):
    low, high, above_low = bounds
    with pytest.raises(CliError) as error:
        jobs.number("--x", text, low, high, above_low=above_low)
    assert str(error.value) == f"--x '{text}': expected a finite number {shown}"


def test_padded_text_is_accepted_and_as_type_gives_argparse_the_refusal():
    assert jobs.whole("--n", " +7 ", 1, 10) == 7
    assert jobs.number("--x", " 2.5 ", 0.0, 5.0) == 2.5 and jobs.number("--x", "5", 0, 5) == 5.0
    parse = jobs.as_type(jobs.whole, 1, 3)
    assert parse("2") == 2 and parse.__name__ == "whole"
    with pytest.raises(argparse.ArgumentTypeError, match="^'4': expected a whole number"):
        parse("4")


def test_names_are_split_on_commas_and_none_may_come_twice():
    args = argparse.Namespace(objects=["a, b", "c,"], object=["d, e "])
    assert jobs.object_names(args) == ["a", "b", "c", "d, e "]
    with pytest.raises(CliError, match=r"^--objects: 'a' given more than once"):
        jobs.object_names(argparse.Namespace(objects=["a,b"], object=["a"]))
    assert jobs.parse_frequencies(["pixel,vertex"]) == ["phong", "gouraud"]
    with pytest.raises(CliError, match=r"^unknown frequency 'sideways' \(valid frequencies: "
                                       r"flat, gouraud, phong\)"):
        jobs.parse_frequencies(["sideways"])
    assert jobs.parse_models(["all"]) == jobs.parse_models(None)
    with pytest.raises(CliError, match="^--models: 'lambert' given more than once"):
        jobs.parse_models(["lambert", "lambert"])


def test_params_are_typed_and_checked_against_every_model_that_has_them():
    assert jobs.parse_params(["diffuse=0.8, 0.2 0.1", "shininess=64"],
                             ["lambert", "blinn_phong"]) == {"diffuse": (0.8, 0.2, 0.1),
                                                             "shininess": 64.0}
    for bad, message in (("shininess", "expected NAME=VALUE"),
                         ("nope=1", "none of the models lambert has a parameter 'nope'"),
                         ("diffuse=red", "--param diffuse=red: ")):
        with pytest.raises(CliError, match=message):
            jobs.parse_params([bad], ["lambert"])


def test_levels_and_frames_are_ranges_within_their_limits():
    assert jobs.parse_levels("2-4") == [2, 3, 4] and jobs.parse_levels("3") == [3]
    with pytest.raises(CliError, match="levels go from 0 to at most 7"):
        jobs.parse_levels("5-3")
    assert jobs.parse_frames("3:5") == range(3, 6) and jobs.parse_frames(None) is None
    with pytest.raises(CliError, match="the range ends before it starts"):
        jobs.parse_frames("5-3")


def test_output_patterns_take_only_the_documented_tokens():
    assert jobs._check_tokens("out/{model}_{frame:04d}.png") == {"model", "frame"}
    assert jobs.output_path("out/{model}_####.exr", model="phong", frame=7) == \
        Path("out/phong_0007.exr")
    for bad in ("{model.__class__}", "{frame!r}", "{model:04d}", "{secret}"):
        with pytest.raises(CliError, match=r"^--output .*(is not allowed|is not a number)"):
            jobs._check_tokens(bad)


def test_writable_folder_makes_what_is_missing_and_only_empty_ones_go_again(tmp_path):
    deep = tmp_path / "a" / "b"
    assert jobs.writable_folder(deep) == deep and deep.is_dir()
    assert list(deep.iterdir()) == []  # the probe file is gone
    (tmp_path / "a" / "kept.txt").write_text("a result")
    jobs.remove_created_folders()
    assert not deep.exists() and (tmp_path / "a" / "kept.txt").exists()
    assert jobs.created_folders == []
    (tmp_path / "a file").write_text("")
    with pytest.raises(CliError, match="^cannot write to ") as error:
        jobs.writable_folder(tmp_path / "a file" / "out")
    assert error.value.code == 1
