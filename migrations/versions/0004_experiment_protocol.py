"""experiments record the protocol that made their rows

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-16 06:50:00
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0004"
down_revision: str | None = "0003"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    # batch mode: SQLite cannot ALTER a table otherwise (a no-op wrapper on PostgreSQL)
    with op.batch_alter_table("experiments") as batch:
        batch.add_column(sa.Column("protocol", sa.Text(), nullable=True))
        batch.add_column(sa.Column("protocol_hash", sa.String(length=80), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("experiments") as batch:
        batch.drop_column("protocol_hash")
        batch.drop_column("protocol")
