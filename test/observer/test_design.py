from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from drillstring_observer.core.estimation.augmented import POLE_PRESETS, check_observable
from drillstring_observer.core.estimation.design import augmented_system, design_observer, parse_poles
from drillstring_observer.core.estimation.gains import design_names
from drillstring_observer.errors import ObserverDesignError
from drillstring_sim.core.model import linear_model
from drillstring_sim.core.params import DrillStringParams

P = DrillStringParams()


def test_augmented_matrices_come_from_the_model():
    s = augmented_system(P)
    lm = linear_model(P)
    assert np.array_equal(s.Az[:4, :4], lm.A) and np.array_equal(s.Az[:4, 4:], lm.E)
    assert np.all(s.Az[4] == 0) and np.array_equal(s.Bz[:4], lm.B) and s.Bz[4, 0] == 0
    assert np.array_equal(s.Cz, np.hstack([lm.C, np.zeros((2, 1))]))


def test_unobservable_setup_is_refused():
    s = augmented_system(P)
    blind = dataclasses.replace(s, Cz=s.Cz[1:], output_names=("current",), output_scale=s.output_scale[1:])
    # current alone sees the top speed (back-emf), so it is still observable; drop the coupling too
    Az = s.Az.copy()
    Az[3, 1] = 0.0
    blind = dataclasses.replace(blind, Az=Az)
    with pytest.raises(ObserverDesignError, match="not observable"):
        check_observable(blind)


@pytest.mark.parametrize("poles", ["paper", "paper-perturbed", "-5,-20,-40,-60,-80"])
def test_pole_placement_is_exact(poles):
    d = design_observer(P, "poles", poles)
    want = np.sort(parse_poles(poles, 5))
    got = np.sort(np.linalg.eigvals(d.system.Az - d.Kz @ d.system.Cz).real)
    assert np.all(np.abs(got - want) <= 1e-6 * np.abs(want))
    for dt in (1e-3, 1e-2, 1e-1):
        obs = d.discrete(dt)
        zg = np.sort(np.abs(np.linalg.eigvals(obs.F)))
        # eigenvalues of a non-normal F are computable to ~eps·cond·|F| only: poles 1e-6 of the
        # spectral radius (e^{-130·0.1} next to e^{-1}) are checked against that scale
        assert np.allclose(zg, np.sort(np.exp(want * dt)), rtol=1e-6, atol=1e-6 * zg.max())


def test_preset_pole_sets_are_the_papers():
    assert POLE_PRESETS["paper"] == (-10, -50, -70, -100, -130)
    assert POLE_PRESETS["paper-perturbed"] == (-10, -100, -110, -120, -130)


@pytest.mark.parametrize(
    "bad,match",
    [("1,2,3,4,5", "negative"), ("-1,-2", "need 5 poles"), ("fast", "comma list"), ("-1,-1,-2,-3,-4", "distinct")],
)
def test_bad_poles(bad, match):
    with pytest.raises(ObserverDesignError, match=match):
        design_observer(P, "poles", bad)


@pytest.mark.parametrize("variant", ["current", "torque"])
@pytest.mark.parametrize("dt", [1e-3, 1e-2, 1e-1])
def test_kalman_is_stable_at_every_rate(variant, dt):
    d = design_observer(P, "kalman", variant=variant)
    assert np.max(np.abs(np.linalg.eigvals(d.discrete(dt).F))) < 1.0


def test_unknown_design_name():
    with pytest.raises(ObserverDesignError, match="design must be"):
        design_observer(P, "lqg")


def test_designs_are_selected_by_registered_name(monkeypatch):
    """A design is one registered class: design_observer, its label and its recursion come from it."""
    from drillstring_observer.core.estimation import gains

    assert design_names() == ("kalman", "poles")

    class Halved(gains.GainDesign):  # the Kalman recursion, named and labelled on its own
        name = "halved"
        uses_tuning = True

        def label(self, design):
            return "halved-kalman"

        def discretise(self, design, dt):
            return gains.DESIGNS["kalman"].discretise(design, dt)

    monkeypatch.setitem(gains.DESIGNS, "halved", Halved())
    assert "halved" in design_names()
    d = design_observer(P, "halved")
    assert d.label == "halved-kalman" and d.design == "halved"
    assert np.array_equal(d.discrete(0.01).F, design_observer(P, "kalman").discrete(0.01).F)
    with pytest.raises(ObserverDesignError, match="design must be 'kalman' or 'poles' or 'halved'"):
        design_observer(P, "lqg")
