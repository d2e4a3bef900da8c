"""The shared base of every wire model: strict, closed, immutable."""

from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, BaseModel, ConfigDict, StringConstraints

NAME_PATTERN = r"^[a-z0-9][a-z0-9._-]{0,127}$"


def _no_nul(text: str) -> str:
    if "\x00" in text:
        raise ValueError(
            "holds a NUL character (U+0000), which the gate does not store (PostgreSQL "
            "cannot keep it in text, and it makes a CSV export binary); remove it"
        )
    return text


#: Text that may reach storage or a CSV file: NUL is refused (a raw JSON body is checked
#: before any model, by ``schemas.jsonbody``; this holds for models built in Python).
NoNul = AfterValidator(_no_nul)

#: Names of experiments, claims, keys, measures, entities and kinds.
Name = Annotated[str, StringConstraints(pattern=NAME_PATTERN)]


class WireModel(BaseModel):
    """Base of all wire models: unknown fields are errors, instances are frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True)
