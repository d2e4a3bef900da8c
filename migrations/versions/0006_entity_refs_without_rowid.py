"""entity_refs is a WITHOUT ROWID table on SQLite

Its primary key (experiment_id, kind, name) is all it holds. As a rowid table SQLite
kept two B-trees for it, the rows and the key's index, and every ingested batch
wrote a reference into both; a WITHOUT ROWID table is the key's B-tree alone.
The table is rebuilt with its rows copied (batch mode). PostgreSQL has no rowid:
a no-op there.

Revision ID: 0006
Revises: 0005
Create Date: 2026-12-16 16:40:00
"""

from __future__ import annotations

from collections.abc import Sequence

from alembic import op

revision: str = "0006"
down_revision: str | None = "0005"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def _rebuild(*, with_rowid: bool) -> None:
    if op.get_bind().dialect.name != "sqlite":
        return
    with op.batch_alter_table(
        "entity_refs", recreate="always", table_kwargs={"sqlite_with_rowid": with_rowid}
    ):
        pass


def upgrade() -> None:
    _rebuild(with_rowid=False)


def downgrade() -> None:
    _rebuild(with_rowid=True)
