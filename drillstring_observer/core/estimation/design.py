"""Observer design for the PI unknown-input observer (paper eq. 12-16): the design
selected by name, with its cache of discretisations.

The augmented model is in ``augmented``, the exact discretisation in ``discretise`` and
the gain designs (``kalman``, ``poles``), registered by name, in ``gains``. Every design
gives the recursion  ẑ_k = F·ẑ_{k−1} + G1·w_{k−1} + G0·w_k  with w = (u, y), exact for
the sample period (the known input held, or linear between samples when it is a
measured torque).

"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from drillstring_observer.core.estimation.augmented import (
    AugmentedSystem,
    Variant,
    augmented_system,
    parse_poles,
)
from drillstring_observer.core.estimation.discretise import DiscreteObserver, input_foh
from drillstring_observer.core.estimation.gains import (
    DESIGNS,
    GainDesign,
    KalmanTuning,
    design_spec,
)
from drillstring_observer.errors import ObserverDesignError
from drillstring_sim.core.params import DrillStringParams


@dataclass
class ObserverDesign:
    """A designed observer: the continuous data plus a cache of discretisations."""

    system: AugmentedSystem
    design: str  # a name in DESIGNS
    poles: tuple[float, ...] = ()
    Kz: np.ndarray | None = None  # continuous PIO gain for `poles`
    tuning: KalmanTuning = field(default_factory=KalmanTuning)
    _cache: dict[int, DiscreteObserver] = field(default_factory=dict, repr=False)

    @property
    def spec(self) -> GainDesign:
        return DESIGNS[self.design]

    @property
    def label(self) -> str:
        return self.spec.label(self)

    @property
    def input_foh(self) -> bool:
        """Measured surface torque is continuous: linear between samples. Voltage is held."""
        return input_foh(self.system)

    def discrete(self, dt: float) -> DiscreteObserver:
        """The recursion for period ``dt`` (s), cached per microsecond-rounded period."""
        key = int(round(dt * 1e6))
        obs = self._cache.get(key)
        if obs is None:
            if key <= 0:
                raise ObserverDesignError(f"sample period must be > 0, got {dt!r}")
            obs = self.spec.discretise(self, key * 1e-6)
            if len(self._cache) > 4096:
                self._cache.clear()
            self._cache[key] = obs
        return obs


def design_observer(
    params: DrillStringParams,
    design: str = "kalman",
    poles: str | tuple[float, ...] = "paper",
    variant: Variant | str = Variant.CURRENT,
    tuning: KalmanTuning | None = None,
) -> ObserverDesign:
    """Build the observer design selected by name (one of ``design_names()``)."""
    spec = design_spec(design)
    try:
        variant = Variant(variant)
    except ValueError:
        raise ObserverDesignError(f"variant must be 'current' or 'torque', got {variant!r}") from None
    system = augmented_system(params, variant)
    pl = parse_poles(poles, system.n) if spec.uses_poles else None
    tuning = (tuning or KalmanTuning()).for_rig(params) if spec.uses_tuning else None
    key = (params, spec.name, pl, variant, tuning)
    hit = _MEMO.get(key)
    if hit is not None:
        return hit
    made = ObserverDesign(
        system, spec.name, pl or (), spec.continuous_gain(system, pl), tuning or KalmanTuning().for_rig(params)
    )
    if len(_MEMO) >= 32:
        _MEMO.clear()
    _MEMO[key] = made
    return made


# Designs are immutable (their discretisations are a cache): one per distinct set-up and
# process, so a node re-created or reconfigured back does not redo its designs.
_MEMO: dict[tuple, ObserverDesign] = {}
