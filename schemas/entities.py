"""Entities: the things unit keys name (robots, tasks), with their attributes."""

from __future__ import annotations

from typing import Any

from pydantic import ConfigDict, Field

from ._base import Name, WireModel

_ATTRIBUTES = (
    "free-form JSON facts about the entity that claims read, e.g. class (arm | quadruped | "
    "humanoid) and features (name -> float, the 13 morphology features)"
)


class EntityAttributes(WireModel):
    """Body of ``PUT /entities/{kind}/{name}``."""

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {"attributes": {"class": "arm", "features": {"dof": 6, "total_mass": 20.7}}}
            ]
        }
    )

    attributes: dict[str, Any] = Field(default_factory=dict, description=_ATTRIBUTES)


class Entity(WireModel):
    """An entity, e.g. a morphology with its ``class`` and ``features``."""

    kind: Name = Field(description="what sort of thing it is, e.g. morphology")
    name: Name = Field(description="its name within the kind, e.g. ur5e")
    attributes: dict[str, Any] = Field(default_factory=dict, description=_ATTRIBUTES)


class EntityInfo(WireModel):
    """An entity as the service stores it, with its version."""

    kind: Name = Field(description="what sort of thing it is, e.g. morphology")
    name: Name = Field(description="its name within the kind, e.g. ur5e")
    attributes: dict[str, Any] = Field(description=_ATTRIBUTES)
    version: int = Field(
        description="1 when created, +1 on every change of attributes (verdicts that used an "
        "older version are stale)"
    )
    updated_at: str = Field(description="when the attributes last changed (ISO 8601, UTC)")
