"""output_patterns: render --output's tokens, checked once, and each output's path."""

from pathlib import Path

import pytest

from addon import output_patterns
from addon.output_patterns import PatternError


def test_output_patterns_take_only_the_documented_tokens():
    assert output_patterns.check_tokens("out/{model}_{frame:04d}.png") == {"model", "frame"}
    assert output_patterns.output_path("out/{model}_####.exr", model="phong", frame=7) == \
        Path("out/phong_0007.exr")
    for bad in ("{model.__class__}", "{frame!r}", "{model:04d}", "{secret}"):
        with pytest.raises(output_patterns.PatternError,
                           match=r"^--output .*(is not allowed|is not a number)"):
            output_patterns.check_tokens(bad)


def test_a_pattern_must_name_each_cell_apart_and_end_in_png_or_exr():
    check = output_patterns.check_pattern
    assert check("out/{model}_{frequency}_#.png", {"model", "frequency", "frame"},
                 ["phong", "lambert"], ["flat", "gouraud"], range(1, 3), "cycles") == ".png"
    with pytest.raises(PatternError, match="must end in .png or .exr"):
        check("out/{model}.jpg", {"model"}, ["phong"], ["flat"], range(1, 2), "cycles")
    with pytest.raises(PatternError, match="several renders would share a file name"):
        check("out/{model}.png", {"model"}, ["phong"], ["flat", "gouraud"], range(1, 2),
              "cycles")
    with pytest.raises(PatternError, match="longer than 255 bytes"):
        check("out/" + "x" * 256 + "{model}.png", {"model"}, ["phong"], ["flat"],
              range(1, 2), "cycles")
