"""Colour bands in Blender: a ColorRamp (``ShaderNodeValToRGB.color_ramp``) to a model's
canonical band and back. The one conversion: the settings' band nodes, the panel's widget,
the generated material's copy and the command line's ``@material:node`` all use it.

A model's band (``core.inputs``, type ``colorband``) is a tuple of stops ``(position, (r,
g, b, a))`` sorted by position; its interpolation is the model's enum input
``<band>_interpolation`` (2.79's names, lower case). A ColorRamp holds the same: its
``elements`` (position, color) kept sorted by Blender, and its ``interpolation``, whose five
items are 2.79's own (``INTERPOLATIONS``). 2.79's band is RGB only: a ramp in HSV or HSL
colour mode interpolates otherwise, so reading one is refused (``BandError``). Blender
stores positions and channels as float32: a band written and read back is the float32
rounding of what was written (exactly it when its values are float32 numbers).
"""

from __future__ import annotations

import numpy as np

#: The model's interpolation choice -> the ColorRamp's interpolation (2.79's CONSTANT,
#: LINEAR, EASE, CARDINAL, B_SPLINE; the same code runs both: tests/blender).
INTERPOLATIONS = {"ease": "EASE", "cardinal": "CARDINAL", "linear": "LINEAR",
                  "b_spline": "B_SPLINE", "constant": "CONSTANT"}
CHOICES = {item: choice for choice, item in INTERPOLATIONS.items()}
#: The node that holds a band.
NODE_IDNAME = "ShaderNodeValToRGB"
#: Blender's limit of stops (MAXCOLORBAND), as the model's (ir.MAX_COLORBAND_STOPS).
MAX_STOPS = 32
#: A model's interpolation input of band ``x`` is ``x`` + this (2.79's naming).
INTERPOLATION_SUFFIX = "_interpolation"


class BandError(ValueError):
    """A ColorRamp that is not a band the model takes (its colour mode)."""


def interpolation_input(model, band: str) -> str | None:
    """The name of ``band``'s interpolation input in ``model`` (an enum whose choices are
    ColorRamp interpolations), or None."""
    name = band + INTERPOLATION_SUFFIX
    spec = model.inputs.get(name)
    if spec is None or spec.type != "enum" or not set(spec.choices) <= set(INTERPOLATIONS):
        return None
    return name


def read(color_ramp) -> tuple:
    """(band, interpolation choice) of a ColorRamp: the stops in Blender's order (sorted by
    position), each value as Blender stores it (float32, as a Python float)."""
    if color_ramp.color_mode != "RGB":
        raise BandError(f"its colour mode is {color_ramp.color_mode}: 2.79's band is RGB "
                        "(set the ColorRamp's Color Mode to RGB)")
    elements = color_ramp.elements
    count = len(elements)
    positions = np.empty(count, np.float32)
    colours = np.empty(count * 4, np.float32)
    elements.foreach_get("position", positions)
    elements.foreach_get("color", colours)
    rows = colours.reshape(count, 4).tolist()
    band = tuple((float(p), tuple(row)) for p, row in zip(positions.tolist(), rows))
    return band, CHOICES[color_ramp.interpolation]


def write(color_ramp, band, interpolation: str | None = None) -> None:
    """Make ``color_ramp`` hold ``band`` (canonical: validated and sorted by the caller) and,
    when given, the interpolation choice ``interpolation``; colour mode RGB."""
    if not 1 <= len(band) <= MAX_STOPS:
        raise ValueError(f"a ColorRamp holds 1 to {MAX_STOPS} stops; got {len(band)}")
    if color_ramp.color_mode != "RGB":
        color_ramp.color_mode = "RGB"
    if interpolation is not None and color_ramp.interpolation != INTERPOLATIONS[interpolation]:
        color_ramp.interpolation = INTERPOLATIONS[interpolation]
    elements = color_ramp.elements
    while len(elements) > 1:  # (the last element cannot be removed)
        elements.remove(elements[len(elements) - 1])
    elements[0].position = band[0][0]
    for position, _ in band[1:]:  # in order: each new one sorts at the end (or a tie)
        elements.new(position)
    # The colours once every position is there: Blender sorts on each position set, and
    # stops at equal positions are interchangeable until their colours are given.
    elements.foreach_set("color", np.array([rgba for _, rgba in band], np.float32).ravel())


def digest(color_ramp) -> tuple:
    """Everything of a ColorRamp the shading reads (to notice an edit), without checks."""
    elements = color_ramp.elements
    positions = np.empty(len(elements), np.float32)
    colours = np.empty(len(elements) * 4, np.float32)
    elements.foreach_get("position", positions)
    elements.foreach_get("color", colours)
    return (color_ramp.interpolation, color_ramp.color_mode, positions.tobytes(),
            colours.tobytes())


def band_node(tree, name: str):
    """The ColorRamp node named ``name`` in node tree ``tree`` (None when there is none)."""
    node = tree.nodes.get(name) if tree is not None else None
    return node if node is not None and node.bl_idname == NODE_IDNAME else None
