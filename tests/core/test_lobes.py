"""core.lobes: the lobe curves over the plane of incidence."""

import math

import numpy as np
import pytest

from addon.core import bundled
from addon.core.lobes import lobe_curves, lobe_orthographic


def test_lobe_curves_equal_an_orthographic_view_per_direction():
    registry = bundled()
    models = {m.id: (m, {}) for m in registry if m.id in ("lambert", "phong", "cook_torrance")}
    curves = lobe_curves(models, 40.0, angles=[-60.0, -10.0, 0.0, 40.0, 75.0])
    for mid, (model, params) in models.items():
        angles, values = curves[mid]
        for a, v in zip(angles, values):
            assert v == pytest.approx(lobe_orthographic(model, params, 40.0, a), rel=1e-9,
                                      abs=1e-12)
    # Lambert is flat: rho/pi * cos(incidence), whatever the outgoing direction.
    lam = curves["lambert"][1]
    assert np.allclose(lam, 0.8 / math.pi * math.cos(math.radians(40)), rtol=1e-9)
    # Phong peaks at the mirror direction, which leans towards +X.
    full = lobe_curves({"phong": models["phong"]}, 40.0)["phong"]
    assert full[0][np.argmax(full[1])] == pytest.approx(40.0, abs=1.0)
