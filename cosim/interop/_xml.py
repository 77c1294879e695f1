"""XML helpers shared by the SSP and OSP-IS readers (ElementTree; elements matched by their
local name, whatever their namespace)."""
from __future__ import annotations

from ..errors import ScenarioError


def local(tag) -> str:
    """'{namespace}Name' -> 'Name' ('' for a comment or processing instruction)."""
    return tag.rpartition("}")[2] if isinstance(tag, str) else ""


def children(element, name: str) -> list:
    """The child elements with this local name."""
    return [c for c in element if local(c.tag) == name]


def child(element, name: str):
    """The first child element with this local name, or None."""
    found = children(element, name)
    return found[0] if found else None


def number(text, where: str) -> float:
    """An attribute's text as a float; a ScenarioError naming ``where`` otherwise."""
    try:
        return float(text)
    except (TypeError, ValueError):
        raise ScenarioError(f"{where}: expected a number, got {text!r}") from None
