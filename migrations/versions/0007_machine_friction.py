"""machine friction

Revision ID: 0007
Revises: 0006
Create Date: 2026-12-17 18:10:00

A machine carries its measured friction [N] (issue 12, finding 4): a constant force
against the sled's or stack's motion that the fit's dynamics now include
(engine.dynamics, engine.params.Machine.friction_n). Machines stored before this
revision read 0 N, which is the model they were fitted with.
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = '0007'
down_revision: str | None = '0006'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    # add_column is in place on SQLite too (no batch copy of machines, which sessions reference)
    op.add_column(
        'machines', sa.Column('friction_n', sa.Float(), server_default='0', nullable=False)
    )


def downgrade() -> None:
    # in place as well (SQLite >= 3.35 drops a column itself; a batch copy of machines would
    # be refused by the sessions' ON DELETE RESTRICT)
    op.drop_column('machines', 'friction_n')
