"""colour_bands: a ColorRamp as the model's colour band and back, the one conversion."""

import bpy
import pytest

from addon.blender.reading import colour_bands
from addon.core import models


@pytest.fixture
def ramp():
    group = bpy.data.node_groups.new("BandProbe", "ShaderNodeTree")
    node = group.nodes.new(colour_bands.NODE_IDNAME)
    yield node.color_ramp
    bpy.data.node_groups.remove(group)


@pytest.mark.parametrize("interpolation", sorted(colour_bands.INTERPOLATIONS))
def test_a_band_round_trips_exactly_with_its_interpolation(ramp, interpolation):
    band = ((0.0, (0.0, 0.0, 0.25, 1.0)), (0.5, (1.0, 0.5, 0.0, 0.75)),
            (0.5, (0.0, 1.0, 0.0, 1.0)), (1.0, (1.0, 1.0, 1.0, 0.0)))  # float32 values
    colour_bands.write(ramp, band, interpolation)
    assert colour_bands.read(ramp) == (band, interpolation)


def test_one_and_thirty_two_stops_and_no_more(ramp):
    one = ((0.25, (0.5, 0.5, 0.5, 1.0)),)
    colour_bands.write(ramp, one)
    assert colour_bands.read(ramp)[0] == one
    many = tuple((i / 32, (i / 32, 0.0, 1.0, 1.0)) for i in range(32))
    colour_bands.write(ramp, many)
    assert colour_bands.read(ramp)[0] == many
    with pytest.raises(ValueError, match="1 to 32 stops; got 33"):
        colour_bands.write(ramp, many + ((1.0, (0.0, 0.0, 0.0, 1.0)),))


def test_an_hsv_ramp_is_refused_and_an_edit_changes_the_digest(ramp):
    before = colour_bands.digest(ramp)
    ramp.elements[0].color = (0.25, 0.0, 0.0, 1.0)
    assert colour_bands.digest(ramp) != before
    ramp.color_mode = "HSV"
    with pytest.raises(colour_bands.BandError, match="its colour mode is HSV"):
        colour_bands.read(ramp)


def test_a_bands_interpolation_setting_is_found_by_its_name():
    model = models.registry(colorbands=True)["blender_internal"]
    assert colour_bands.interpolation_input(model, "diffuse_ramp") == \
        "diffuse_ramp_interpolation"
    assert colour_bands.interpolation_input(model, "no_such_ramp") is None
