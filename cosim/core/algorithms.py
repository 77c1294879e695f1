"""How time advances: fixed-step co-simulation on integer ticks (t = t0 + k h, never
accumulated; the last step ends exactly at the stop time), multi-rate.

Each component steps every ``m`` base steps (its step = m h); a component about to
step at tick k first receives its inputs from the current outputs of its sources.

A component's outputs are visible (to connections and logging) as they were at its
latest communication point: a slow component's outputs are held between its own
communication points, as OSP's libcosim does. ``output_visibility = "after_step"``
shows them as soon as it has stepped instead, as ecos does (m - 1 base steps earlier).

* Jacobi (default): all components due at tick k read the outputs as they were at
  tick k, then all step. Every connection delays a signal by the receiver's step:
  an input is held over [t_k, t_k + m h] at its value at t_k. Outputs computed by a
  step become visible when that step's end is reached.
* Gauss-Seidel: components step one after the other in ``order``; the new outputs of
  a component stepping one base step are visible as soon as it has stepped, so one
  due later in the order already receives them (no delay on those connections; the
  others delay as in Jacobi). Slower components' outputs are held until their
  communication point, as in Jacobi.
"""
from __future__ import annotations


def due(system, tick: int) -> list[str]:
    if system.single_rate:
        return system.order
    return [name for name in system.order if tick % system.multiples[name] == 0]


class _Plan:
    """What one base step calls, looked up once: per component (in ``order``) its
    multiple m, its transfer functions, its doStep (bound to the instance) and its refresh
    functions; and the times. Time is t_k = t0 + k h from the integer tick k; a
    component's step is m h, the same every time (as other masters pass it; an FMU
    summing its steps sees one constant), except the last, which ends exactly at the
    stop time."""

    def __init__(self, coupling, system, time_of):
        self.order = list(system.order)
        self.multiples = [system.multiples[name] for name in self.order]
        self.writes = [coupling.writes(name) for name in self.order]
        self.steps = [coupling.instances[name].do_step for name in self.order]
        self.reads = [coupling.reads(name) for name in self.order]
        self.h = system.scenario.step
        self.ticks = system.ticks
        self.time_of = time_of
        self.after_step = system.scenario.output_visibility == "after_step"

    def size(self, m: int, tick: int) -> float:
        if tick + m >= self.ticks:
            return self.time_of(self.ticks) - self.time_of(tick)
        return m * self.h


def jacobi(coupling, system, time_of):
    """Jacobi: returns step(tick)."""
    plan = _Plan(coupling, system, time_of)
    if system.single_rate:  # every component steps every tick; its step ends at the next tick
        writes = [w for ws in plan.writes for w in ws]
        steps, reads = plan.steps, [r for rs in plan.reads for r in rs]
        h, last = plan.h, plan.ticks - 1

        def step(tick: int) -> None:
            for write in writes:
                write()
            t = time_of(tick)
            size = 1 * h if tick != last else time_of(tick + 1) - t
            for do_step in steps:
                do_step(t, size)
            for read in reads:
                read()
        return step
    parts = list(zip(plan.multiples, plan.writes, plan.steps, plan.reads))
    after_step = plan.after_step

    def step_multirate(tick: int) -> None:
        stepping = [part for part in parts if tick % part[0] == 0]
        for _, writes, _, _ in stepping:
            for write in writes:
                write()
        t = time_of(tick)
        for m, _, do_step, _ in stepping:
            do_step(t, plan.size(m, tick))
        for m, _, _, reads in parts:  # those whose step ends at the next tick: now visible
            if (tick + 1) % m == 0 or (after_step and tick % m == 0):
                for read in reads:
                    read()
    return step_multirate


def gauss_seidel(coupling, system, time_of):
    """Gauss-Seidel: returns step(tick)."""
    plan = _Plan(coupling, system, time_of)
    parts = list(zip(plan.multiples, plan.writes, plan.steps, plan.reads))
    after_step = plan.after_step

    def step(tick: int) -> None:
        t = time_of(tick)
        for m, writes, do_step, reads in parts:
            if m == 1 or tick % m == 0:
                for write in writes:
                    write()
                do_step(t, plan.size(m, tick))
                if m == 1 or after_step:  # its step ends at the next tick (or OSP semantics): pass it on now
                    for read in reads:
                        read()
        for m, _, _, reads in parts:  # slower ones: visible at their own communication points
            if m > 1 and (tick + 1) % m == 0:
                for read in reads:
                    read()
    return step


def schedule(coupling, system) -> list:
    """The calls of a base step at tick k, in the order the scheme's step(tick) makes
    them, for cosim/core/batch.py: ("write" | "step" | "read", m, r, component, function),
    each made when (k + r) % m == 0 (m = the component's multiple; "step" is its
    doStep, of m h, or to the stop time for the last). tests/cosim/core/test_batch.py
    checks that both give the same results to the bit, for every scheme and rate."""
    order = list(system.order)
    multiples = {name: system.multiples[name] for name in order}
    after_step = system.scenario.output_visibility == "after_step"

    def reads(name):  # a component's outputs become visible when its step ends (or at once)
        m = multiples[name]
        for read in coupling.reads(name):
            yield ("read", m, 1, name, read)
            if after_step and m > 1:
                yield ("read", m, 0, name, read)
    calls = []
    if system.scenario.algorithm == "jacobi":
        for name in order:
            calls += [("write", multiples[name], 0, name, write) for write in coupling.writes(name)]
        calls += [("step", multiples[name], 0, name, None) for name in order]
        for name in order:
            calls += list(reads(name))
        return calls
    for name in order:  # Gauss-Seidel
        m = multiples[name]
        calls += [("write", m, 0, name, write) for write in coupling.writes(name)]
        calls.append(("step", m, 0, name, None))
        if m == 1 or after_step:
            calls += [("read", m, 0, name, read) for read in coupling.reads(name)]
    for name in order:
        if multiples[name] > 1:
            calls += [("read", multiples[name], 1, name, read) for read in coupling.reads(name)]
    return calls


SCHEMES = {"jacobi": jacobi, "gauss_seidel": gauss_seidel}
