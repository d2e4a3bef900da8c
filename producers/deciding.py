"""``gate produce --until-decided FILE``: stop a run once every claim of a file is final.

After each batch of rows the runner posts, `UntilDecided.check` posts every claim of
the file (``POST /claims``: the service evaluates it on the data stored so far, one
look of the claim on new data) and reads each verdict's ``sequential.final``. Once
every one is final, the run stops handing out items: the items in flight are finished
and posted, and the rest are not run, with the reason in the summary. Running the
plan again resumes as usual (and stops at once if the claims are still decided).

A claim file's claims arrive here merged with its defaults (the CLI reads the file);
this module talks to the service over HTTP only, as every producer does.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from .client import GateClient


@dataclass
class UntilDecided:
    """The claims that must all be final, and what the last check found."""

    client: GateClient
    claims: Sequence[Mapping[str, Any]]
    source: str
    checks: int = 0
    last: dict[str, str] = field(default_factory=dict)

    def _state(self, claim: Mapping[str, Any]) -> tuple[bool, str]:
        verdict = self.client.post("/claims", f"claim {claim['name']}", dict(claim))
        if "verdict" not in verdict:  # preregistered only: nothing decided
            return False, "registered"
        look = verdict.get("sequential") or {}
        final = bool(look.get("final"))
        where = f" at look {look.get('look')}" if look else ""
        return final, f"{verdict['verdict']}{where}{'' if final else ' (not final)'}"

    def check(self) -> str | None:
        """Post every claim once; the reason to stop when all are final, else None."""
        self.checks += 1
        states = {str(c["name"]): self._state(c) for c in self.claims}
        self.last = {name: text for name, (_, text) in states.items()}
        if not all(final for final, _ in states.values()):
            return None
        listed = ", ".join(f"{name} {text}" for name, text in self.last.items())
        return f"every claim of {self.source} is final ({listed})"
