"""core.plots: the polar plot (pixels and SVG), the Pareto front and the error-time plot."""

import numpy as np

from addon.core import bundled
from addon.core.lobes import lobe_curves
from addon.core.plots import PALETTE, error_time_plot, pareto_front, polar_plot_image, polar_svg


def test_polar_plot_image_and_svg():
    registry = bundled()
    curves = lobe_curves({"lambert": (registry["lambert"], {}),
                              "blinn_phong": (registry["blinn_phong"], {})}, 30.0)
    image = polar_plot_image(curves, 30.0, 300)
    assert image.dtype == np.uint8 and image.shape[1] == 300
    colors = {tuple(c) for c in image.reshape(-1, 3)}
    assert PALETTE[0] in colors and PALETTE[1] in colors
    svg = polar_svg(curves, 30.0)
    assert svg.startswith("<svg") and svg.count("<polyline") == 2 and "blinn_phong" in svg


def test_pareto_front_and_plot():
    points = [(1.0, 0.5), (2.0, 0.6), (3.0, 0.1), (0.5, 0.9), (4.0, 0.1), (5.0, 0.01)]
    assert pareto_front(points) == [3, 0, 2, 5]
    image = error_time_plot({"flat": [(0.01, 0.1, 0), (0.02, 0.05, 1)],
                                 "phong": [(0.05, 0.001, 0), (0.1, 0.0, 1)]}, "TEST")
    assert image.shape == (380, 560, 3) and (image != 255).any()
