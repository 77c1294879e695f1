"""Run an FMU at several communication steps and compare (the step-independence checks)."""
from __future__ import annotations

import math

from tests.fmus.host import Instance

DEG = math.pi / 180.0
STEPS = (0.05, 0.1, 0.5, 1.0)
STOP = 120.0


def simulate(path, h, start, schedule, outputs):
    """Run to STOP at step h; sample the outputs every 1 s. schedule(t) -> inputs."""
    fmu = Instance(path, f"step_{h}")
    try:
        fmu.initialize(start)
        samples = {0: fmu.get_many(outputs)}
        n = round(STOP / h)
        per_second = round(1.0 / h)
        for k in range(n):
            t = k * h
            for name, value in schedule(t).items():
                fmu.set(name, value)
            fmu.slave.doStep(t, h)
            if (k + 1) % per_second == 0:
                samples[(k + 1) // per_second] = fmu.get_many(outputs)
        return samples
    finally:
        fmu.close()


def largest_differences(path, start, schedule, outputs):
    runs = {h: simulate(path, h, start, schedule, outputs) for h in STEPS}
    reference = runs[STEPS[0]]
    worst = [0.0] * len(outputs)
    for h, samples in runs.items():
        assert samples.keys() == reference.keys()
        for second, values in samples.items():
            for i, (a, b) in enumerate(zip(values, reference[second])):
                worst[i] = max(worst[i], abs(a - b))
    return dict(zip(outputs, worst))
