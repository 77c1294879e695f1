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


def _step(coupling, system, name: str, tick: int, time_of) -> None:
    """One doStep of ``name`` from t_k: its step m h, the same every time (as other
    masters pass it; an FMU summing its steps sees one constant), except the last,
    which ends exactly at the stop time."""
    m = system.multiples[name]
    size = m * system.scenario.step
    if tick + m >= system.ticks:
        size = time_of(system.ticks) - time_of(tick)
    coupling.instances[name].do_step(time_of(tick), size)


def jacobi_step(coupling, system, tick: int, time_of) -> None:
    stepping = due(system, tick)
    coupling.transfer(targets=stepping)
    for name in stepping:
        _step(coupling, system, name, tick, time_of)
    after_step = system.scenario.output_visibility == "after_step"
    if system.single_rate:  # every component's step ends at the next tick
        for name in stepping:
            coupling.refresh(name)
        return
    for name in system.order:  # those whose step ends at the next tick: now visible
        if (tick + 1) % system.multiples[name] == 0 or (after_step and name in stepping):
            coupling.refresh(name)


def gauss_seidel_step(coupling, system, tick: int, time_of) -> None:
    for name in due(system, tick):
        coupling.transfer(targets=(name,))
        _step(coupling, system, name, tick, time_of)
        if system.multiples[name] == 1 or system.scenario.output_visibility == "after_step":
            coupling.refresh(name)  # its step ends at the next tick (or OSP semantics): pass it on now
    for name in system.order:  # slower ones: visible at their own communication points
        if system.multiples[name] > 1 and (tick + 1) % system.multiples[name] == 0:
            coupling.refresh(name)


SCHEMES = {"jacobi": jacobi_step, "gauss_seidel": gauss_seidel_step}
