"""api tokens: open mode only where an admin released the revoked tokens

Once any token has existed the store stays out of open mode (revoking the last token
used to open it again, and so admit the revoked token); ``gate token open-mode
--confirm`` marks every revoked token released, and only released tokens (and no active
one) leave the store open.

Revision ID: 0007_harden_token_open_mode
Revises: 0006
Create Date: 2026-12-21 23:30:00.000000
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0007_harden_token_open_mode"
down_revision: str | None = "0006"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("api_tokens") as batch:
        batch.add_column(
            sa.Column("open_mode_released", sa.Boolean(), nullable=False, server_default=sa.false())
        )


def downgrade() -> None:
    with op.batch_alter_table("api_tokens") as batch:
        batch.drop_column("open_mode_released")
