"""What the SSP and OSP-IS readers share beyond XML: the unit conversions this master derives
for a system's connections, and an imported LinearTransformation read as the unit conversion
or as the connection's gain and offset (the signal blocks of cosim.core.scenario.Connection)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional


def link_conversions(system) -> dict:
    """("component.variable" source, target) -> the Conversion the master applies on that link."""
    return {(f"{link.source.component}.{link.source.variable.name}",
             f"{link.target.component}.{link.target.variable.name}"): link.convert for link in system.links}


def same_conversion(convert, factor: float, offset: float) -> bool:
    """An imported factor and offset equal the derived conversion (relative 1e-12, absolute 1e-12)."""
    return abs(convert.factor - factor) <= 1e-12 * abs(factor) and abs(convert.offset - offset) <= 1e-12


def refuse_sums(scenario, system, form: str, why: str) -> None:
    """ScenarioError naming every connection that adds several outputs into one input,
    which ``form`` cannot hold (``why``)."""
    from ..errors import ScenarioError
    summed = sorted({link.connection for link in system.links if link.terms > 1})
    if summed:
        problems = [f"connections[{i}] ({' + '.join(scenario.connections[i].sources)} -> "
                    f"{scenario.connections[i].target}): sums {len(scenario.connections[i].sources)} outputs into "
                    f"one input; {form} {why}" for i in summed]
        raise ScenarioError(problems, scenario.source or scenario.name)


@dataclass(frozen=True)
class Transformation:
    """An imported LinearTransformation on the connection ``data["connections"][index]``
    (``source`` -> ``target``): target = factor * source + offset, applied instead of the
    unit conversion. ``refused``: why one that is not the unit conversion cannot be read
    where the units differ (None: it becomes the connection's gain and offset)."""
    index: int
    source: str
    target: str
    factor: float
    offset: float
    at: str
    refused: Optional[str] = None


def as_gain_and_offset(convert, factor: float, offset: float) -> tuple[float, float]:
    """(gain, offset) of a connection whose conversion, gain * convert + offset (the
    master's: cosim.core.system), is target = factor * source + offset, to the bit where
    such floats are near (so an exported gain and offset read back exactly): the gains
    among the floats nearest factor / convert.factor for which gain * convert.factor is
    ``factor`` (several where convert.factor < 1), each with the offsets nearest
    offset - gain * convert.offset; otherwise the plain quotient and difference."""
    guess = factor / convert.factor
    gains = [g for g in _nearby(guess, 32) if g * convert.factor == factor] or [guess]
    for gain in gains:
        first = offset - gain * convert.offset
        for shift in _nearby(first, 32):
            if gain * convert.offset + shift == offset:
                return gain, shift
    return gains[0], offset - gains[0] * convert.offset


def _nearby(x: float, ulps: int) -> list:
    """x and the floats up to ``ulps`` steps either side of it, nearest first."""
    found, below, above = [x], x, x
    for _ in range(ulps):
        below, above = math.nextafter(below, -math.inf), math.nextafter(above, math.inf)
        found += [below, above]
    return found


def read_transformations(data: dict, transforms: list, build) -> dict:
    """Apply imported ``Transformation``s: one that equals the unit conversion the master
    derives (``same_conversion``) is that conversion; any other becomes the connection's gain
    and offset in ``data`` (or a ScenarioError naming it, where ``refused``). ``build(data)``
    -> the built system; returns link_conversions of the final system (a pair connected
    without the transformation too is missing from it: the caller names that)."""
    from ..errors import ScenarioError
    system = build(data)
    derived = link_conversions(system)
    types = {(f"{l.source.component}.{l.source.variable.name}", f"{l.target.component}.{l.target.variable.name}"):
             {l.source.variable.type, l.target.variable.type} for l in system.links}
    changed = False
    for t in transforms:
        convert = derived.get((t.source, t.target))
        if convert is None or same_conversion(convert, t.factor, t.offset):
            continue
        if t.refused and not convert.identity:
            raise ScenarioError(f"{t.at}: {t.refused} (the conversion of the connectors' units: factor "
                                f"{convert.factor}, offset {convert.offset}); refused")
        if types[t.source, t.target] != {"Real"}:
            raise ScenarioError(f"{t.at}: LinearTransformation factor {t.factor} offset {t.offset} between "
                                f"{' and '.join(sorted(types[t.source, t.target]))} variables: this master scales "
                                f"and shifts Real values only")
        gain, shift = as_gain_and_offset(convert, t.factor, t.offset)
        data["connections"][t.index].update(gain=gain, offset=shift)
        changed = True
    if changed:
        derived = link_conversions(build(data))
        for t in transforms:
            convert = derived.get((t.source, t.target))
            if convert is not None and not same_conversion(convert, t.factor, t.offset):
                raise ScenarioError(f"{t.at}: LinearTransformation factor {t.factor} offset {t.offset}: read as "
                                    f"gain and offset, the master converts by ({convert.factor}, {convert.offset})")
    return derived
