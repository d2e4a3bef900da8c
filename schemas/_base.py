"""The shared base of every wire model: strict, closed, immutable."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, StringConstraints

NAME_PATTERN = r"^[a-z0-9][a-z0-9._-]{0,127}$"

#: Names of experiments, claims, keys, measures, entities and kinds.
Name = Annotated[str, StringConstraints(pattern=NAME_PATTERN)]


class WireModel(BaseModel):
    """Base of all wire models: unknown fields are errors, instances are frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True)
