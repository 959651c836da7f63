"""The observer's advisor (issue 14): the advice map computed ahead by a worker process, read
without waiting, recomputed only when the WOB leaves its range or the parameters change."""

from __future__ import annotations

import os
import signal
import time

from drillstring_observer.core.advice.advice import AdviceConfig
from drillstring_observer.core.advice.stick_map import MapConfig
from drillstring_observer.ros.advisor import Advisor
from drillstring_sim.core.params import DrillStringParams

P = DrillStringParams()
FAST = AdviceConfig(duration=20.0, pre=20.0, tolerance=0.02, phases=2)  # the plumbing, not the accuracy: few short runs


def wait_for(cond, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(0.1)
    return cond()


def test_the_advisor_reads_a_map_made_ahead_in_another_process():
    adv = Advisor(FAST, MapConfig(0.9, 1.0, 2))
    try:
        adv.update(P, 125.0, 15000.0)
        t = time.perf_counter()
        # never waits on a simulation (a map takes seconds); 0.5 s, not less: a loaded 2-core machine can leave
        # this thread unscheduled for tens of ms while the worker process and the map thread run
        assert adv.current() is None and time.perf_counter() - t < 0.5
        assert adv.maps_started == 1
        assert wait_for(lambda: adv.current() is not None, 600.0), adv.error
        worker = adv._worker
        assert worker.pid != os.getpid() and worker.poll() is None
        a = adv.current()
        assert 195.0 < a.motor_voltage < 225.0 and adv.map.complete
        # the driller follows it: the voltage changes, the WOB stays in range: the same map answers
        adv.update(P, a.motor_voltage, 14000.0)
        t = time.perf_counter()
        b = adv.current()
        assert time.perf_counter() - t < 0.5 and adv.maps_started == 1
        assert b.voltage == a.motor_voltage and b.motor_voltage < a.motor_voltage  # less WOB needs less speed
        adv.update(P, 125.0, 20000.0)  # the WOB leaves the range
        assert adv.maps_started == 2 and adv.current() is None and adv.map.covers(20000.0)
        adv.update(P.replace(Cb=P.Cb * 2), 125.0, 20000.0)  # new parameters
        assert adv.maps_started == 3 and adv.map.plant.params != P
        adv.update(P.replace(Cb=P.Cb * 2), 125.0, 19500.0)  # within the range being computed
        assert adv.maps_started == 3
    finally:
        adv.close()
    assert wait_for(lambda: worker.poll() is not None, 60.0)


def test_the_worker_takes_a_long_strings_plant():
    """The worker's protocol with a ``StringPlant`` (what the node hands over with a long string's geometry): the
    plant pickled in, the row out; at 400 V the 500 m string turns steadily, so the row says no stick-slip."""
    import io
    import pickle

    from drillstring_observer.core.advice.plant import StringPlant
    from drillstring_observer.ros.advisor import _serve
    from drillstring_sim.core.distributed.presets import rig_geometry

    plant = StringPlant(P, rig_geometry(500.0), elements=6)
    task = io.BytesIO(pickle.dumps((1, 0, (plant, 15000.0, 400.0, FAST, None, 1))))
    out = io.BytesIO()
    handler = signal.getsignal(signal.SIGINT)
    try:
        _serve(task, out)
    finally:
        signal.signal(signal.SIGINT, handler)  # _serve ignores Ctrl-C (its parent ends it)
    gen, i, row = pickle.loads(out.getvalue())
    assert (gen, i) == (1, 0) and row.wob == 15000.0 and row.voltage == 0.0, row
