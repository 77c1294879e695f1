"""What the SSP and OSP-IS readers share beyond XML: the unit conversions this master derives
for a system's connections, against which an imported LinearTransformation is checked."""
from __future__ import annotations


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
