"""Finding producers through the ``gate.producers`` entry-point group."""

from __future__ import annotations

from importlib.metadata import entry_points

from .base import Producer


class UnknownProducer(LookupError):
    pass


def known_producers() -> list[str]:
    return sorted(ep.name for ep in entry_points(group="gate.producers"))


def load_producer(name: str) -> Producer:
    matches = [ep for ep in entry_points(group="gate.producers") if ep.name == name]
    if not matches:
        raise UnknownProducer(
            f"no producer named {name!r} (known: {', '.join(known_producers()) or 'none'})"
        )
    factory = matches[0].load()
    producer: Producer = factory()
    return producer
