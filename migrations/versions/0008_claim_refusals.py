"""claim refusals: the latest refused post of each claim name, for its page

A refused claim (a guard such as a volume-confounded contrast, a spec its experiment
cannot answer, a cost over the time limit) stores no claim version; its page showed a
bare 404. The latest refusal of each name is kept with its spec and reason.

Revision ID: 0008_claim_refusals
Revises: 0007_harden_token_open_mode
Create Date: 2026-12-22 06:15:00.000000
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0008_claim_refusals"
down_revision: str | None = "0007_harden_token_open_mode"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.create_table(
        "claim_refusals",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("name", sa.String(length=128), nullable=False),
        sa.Column("experiment", sa.String(length=128), nullable=False),
        sa.Column("spec", sa.Text(), nullable=False),
        sa.Column("reason", sa.Text(), nullable=False),
        sa.Column("refused_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("id"),
        sa.UniqueConstraint("name"),
    )


def downgrade() -> None:
    op.drop_table("claim_refusals")
