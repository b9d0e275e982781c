"""recording trace

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-13 15:15:00

Each recording keeps the engine's whole reconstructed velocity trace, thinned to at
most 50 Hz and stored as float32 bytes, so the upload result draws the rests between
reps too. Rows stored before this revision keep NULL (the page then draws the reps
alone) until their session is re-processed from its raw files.
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = '0003'
down_revision: str | None = '0002'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table('recordings', schema=None) as batch_op:
        batch_op.add_column(sa.Column('trace_t_s', sa.LargeBinary(), nullable=True))
        batch_op.add_column(sa.Column('trace_v_m_s', sa.LargeBinary(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table('recordings', schema=None) as batch_op:
        batch_op.drop_column('trace_v_m_s')
        batch_op.drop_column('trace_t_s')
