"""Entities: the things unit keys name (robots, tasks), with their attributes."""

from __future__ import annotations

from typing import Any

from pydantic import Field

from ._base import Name, WireModel


class EntityAttributes(WireModel):
    """Body of ``PUT /entities/{kind}/{name}``."""

    attributes: dict[str, Any] = Field(default_factory=dict)


class Entity(WireModel):
    """An entity, e.g. a morphology with its ``class`` and ``features``."""

    kind: Name
    name: Name
    attributes: dict[str, Any] = Field(default_factory=dict)


class EntityInfo(WireModel):
    kind: Name
    name: Name
    attributes: dict[str, Any]
    version: int
    updated_at: str
