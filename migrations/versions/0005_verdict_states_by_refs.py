"""verdict data states name only the entities an experiment's rows reference; claims
indexed by experiment

A verdict's data state used to hash the versions of every entity of its
experiment's kinds (all 10,700 of a large store, read on every claim and every
/verdicts); it now hashes those the experiment's rows name (`entity_refs`), as
`db.claims.data_state` computes it. A stored verdict whose state equals the old
state of the current data is current: its state is rewritten in the new form so
it stays current. Any other keeps its old state, which no new state equals, so it
stays stale. The index on claims.experiment lets one experiment's claims (the
filtered dashboard) be read without reading the others.

Revision ID: 0005
Revises: 0004
Create Date: 2026-12-16 07:20:00
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0005"
down_revision: str | None = "0004"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def _sha(text: str) -> str:
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()


def _states(connection: sa.Connection, experiment_id: int, kinds: list[str]) -> tuple[str, str]:
    """(old, new) state of one experiment's current data."""
    n_rows = connection.execute(
        sa.text("SELECT count(*) FROM results WHERE experiment_id = :e"), {"e": experiment_id}
    ).scalar_one()
    every = connection.execute(
        sa.text(
            "SELECT kind, name, version FROM entities WHERE kind IN :kinds ORDER BY kind, name"
        ).bindparams(sa.bindparam("kinds", expanding=True)),
        {"kinds": kinds or [""]},
    ).all()
    named = connection.execute(
        sa.text(
            "SELECT e.kind, e.name, e.version FROM entity_refs r JOIN entities e "
            "ON e.kind = r.kind AND e.name = r.name WHERE r.experiment_id = :e "
            "ORDER BY e.kind, e.name"
        ),
        {"e": experiment_id},
    ).all()
    old = f"rows={n_rows};entities={_sha(';'.join(f'{k}/{n}@{v}' for k, n, v in every))}"
    new = f"rows={n_rows};refs={_sha(';'.join(f'{k}/{n}@{v}' for k, n, v in named))}"
    return old, new


def _rewrite_states(*, to_new: bool) -> None:
    """Rewrite each experiment's still-current verdict states from one form to the other."""
    connection = op.get_bind()
    experiments = connection.execute(sa.text("SELECT id, name, spec FROM experiments")).all()
    for experiment_id, name, spec in experiments:
        kinds = sorted(set(json.loads(spec).get("entities", {}).values()))
        old, new = _states(connection, experiment_id, kinds)
        source, target = (old, new) if to_new else (new, old)
        connection.execute(
            sa.text(
                "UPDATE verdicts SET data_state = :target WHERE data_state = :source AND claim_id "
                "IN (SELECT id FROM claims WHERE experiment = :name)"
            ),
            {"target": target, "source": source, "name": name},
        )


def upgrade() -> None:
    op.create_index(op.f("ix_claims_experiment"), "claims", ["experiment"], unique=False)
    _rewrite_states(to_new=True)


def downgrade() -> None:
    _rewrite_states(to_new=False)
    op.drop_index(op.f("ix_claims_experiment"), table_name="claims")
