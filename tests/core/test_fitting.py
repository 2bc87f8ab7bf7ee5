"""The fit in the core: fits to targets the models made themselves (the fit must recover
the parameters); the solver's own tests are in test_least_squares.py."""

import numpy as np
import pytest

from addon.core import fitting, models


@pytest.fixture(scope="module")
def registry():
    return models.registry()


@pytest.mark.parametrize("model_id, truth, start", [
    ("lambert", {"diffuse": (0.2, 0.5, 0.7)}, {}),
    ("phong", {"diffuse": (0.3, 0.4, 0.5), "specular": (0.2, 0.25, 0.3), "shininess": 30.0},
     {"shininess": 5.0}),
    ("blinn_phong", {"diffuse": (0.3, 0.4, 0.5), "specular": (0.2, 0.2, 0.2),
                     "shininess": 80.0, "normalize_specular": True}, {"shininess": 10.0}),
    ("cook_torrance", {"diffuse": (0.3, 0.4, 0.5), "specular": (0.6, 0.6, 0.6),
                       "roughness": 0.2, "ior": 1.6, "fresnel": "schlick"}, {}),
])
def test_fit_recovers_a_models_own_parameters(registry, model_id, truth, start):
    model = registry[model_id]
    samples = fitting.synthetic_samples(model, truth)
    result = fitting.fit(model, samples, start)
    assert result.error_after < 1e-6 < result.error_before
    assert result.matched
    for name, value in truth.items():
        if isinstance(value, tuple):
            assert np.allclose(result.params[name], value, rtol=1e-4), name
        elif isinstance(value, float):
            assert result.params[name] == pytest.approx(value, rel=1e-4), name
        else:
            assert result.params[name] == value, name
    assert result.error_after <= result.error_before


def test_fixed_parameters_are_held_and_a_mismatch_is_flagged(registry):
    shiny = fitting.synthetic_samples(registry["blinn_phong"],
                                      {"diffuse": (0.05,) * 3, "specular": (1.0,) * 3,
                                       "shininess": 500.0})
    lambert = fitting.fit(registry["lambert"], shiny, {"diffuse": (0.5,) * 3})
    assert not lambert.matched and lambert.error_after > 0.5
    assert "cannot match" in lambert.message
    shares = [share for _, share in lambert.by_phase.values()]
    assert sorted(lambert.by_phase) == [0.0, 30.0, 60.0, 90.0, 120.0, 150.0]
    assert sum(shares) == pytest.approx(1.0)
    held = fitting.fit(registry["blinn_phong"], shiny, {}, fixed={"shininess": 50.0})
    assert held.params["shininess"] == 50.0 and "shininess" not in held.fitted


def test_only_per_light_inputs_are_fitted_and_idle_choices_are_held(registry):
    lambert = registry["lambert"]
    assert "ambient" not in fitting.fitted_inputs(lambert)
    assert "diffuse" in fitting.fitted_inputs(lambert)
    samples = fitting.synthetic_samples(lambert, {"diffuse": (0.2, 0.5, 0.7)})
    result = fitting.fit(lambert, samples, {})
    if "falloff" in result.fitted:  # a falloff changes nothing under a sun: never tried
        assert result.params["falloff"] == lambert.resolve({})["falloff"]
        assert all(choice == {} or set(choice) <= {"falloff"} for choice, _ in result.runs)


def test_one_program_per_choice_serves_every_vector_and_both_sample_sets(registry,
                                                                          monkeypatch):
    """The fit compiles one program per choice of enums and bools it evaluates, never one
    per parameter vector or per subset of the samples; a coordinate the program does not
    read (a falloff coefficient under the sun) is never evaluated."""
    model = registry["blinn_phong"]
    samples = fitting.synthetic_samples(model, {"specular": (0.2, 0.2, 0.2), "shininess": 40.0})
    made = []
    original = fitting._fit_program

    def counting(model, resolved, free, light):
        made.append(tuple(resolved[n] for n in fitting._choice_inputs(
            model, fitting.fitted_inputs(model))))
        return original(model, resolved, free, light)

    monkeypatch.setattr(fitting, "_fit_program", counting)
    evaluated = []
    lm = fitting.levenberg_marquardt

    def watching(residuals, *args, **kwargs):
        run = []
        evaluated.append(run)

        def recorded(U):
            run.append(np.array(U))
            return residuals(U)
        return lm(recorded, *args, **kwargs)

    monkeypatch.setattr(fitting, "levenberg_marquardt", watching)
    result = fitting.fit(model, samples, {})
    assert result.error_after < 1e-6
    assert len(made) == len(set(made)) >= 1  # each choice compiled once
    assert result.evaluations > 10 * len(made)
    floats = fitting._float_inputs(model, fitting.fitted_inputs(model))
    columns = [name for name in floats for _ in range(3 if model.inputs[name].type == "color"
                                                      else 1)]
    assert any(name.startswith("falloff_") for name in columns)
    for run in evaluated:
        probes = np.concatenate(run)
        for k, name in enumerate(columns):
            if name.startswith("falloff_"):  # not read under the sun: never off its start
                assert np.all(probes[:, k] == probes[0, k]), name
