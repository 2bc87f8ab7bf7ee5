"""core.metrics: the errors of an image against a reference."""

import json
import math

import numpy as np
import pytest

from addon.core.metrics import error_metrics
from addon.core.report import report_json


def test_error_metrics_over_the_mask_only():
    ref = np.zeros((4, 5, 3), np.float32)
    img = ref.copy()
    img[0, 0] = (0.3, 0.0, 0.0)
    img[3, 4] = 100.0  # outside the mask: ignored
    mask = np.ones((4, 5), bool)
    mask[3, 4] = False
    e = error_metrics(img, ref, mask)
    assert e["pixels"] == 19
    assert e["max"] == pytest.approx(0.3)
    assert e["rmse"] == pytest.approx(math.sqrt(0.09 / (19 * 3)))
    none = error_metrics(img, ref, np.zeros((4, 5), bool))
    assert none["pixels"] == 0 and math.isnan(none["rmse"])
    assert json.loads(report_json({"e": none}))["e"]["rmse"] is None
    with pytest.raises(ValueError, match="differ"):
        error_metrics(img, ref[:2])
