"""rep start angles

Revision ID: 0005
Revises: 0004
Create Date: 2026-12-17 18:00:00

Each rep keeps the start knee angle the session's latest fit estimated from its travel,
and that estimate's standard uncertainty (issue 12, finding 3). Null until a fit has used
the rep, and for a rep the latest fit did not use.
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = '0005'
down_revision: str | None = '0004'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    # Nullable columns without a constraint: added in place on SQLite too (no table copy).
    op.add_column('reps', sa.Column('start_knee_angle_deg', sa.Float(), nullable=True))
    op.add_column('reps', sa.Column('start_knee_angle_sd_deg', sa.Float(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table('reps', schema=None) as batch_op:
        batch_op.drop_column('start_knee_angle_sd_deg')
        batch_op.drop_column('start_knee_angle_deg')
