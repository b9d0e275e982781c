"""rep quality and units

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-17 14:40:00

Each rep keeps how it started (from rest, touch-and-go), its quality flags and a
confidence (issue 11), and whether its exclusion is the coach's own choice rather than
the default for a flagged or touch-and-go rep; each recording keeps the acceleration
unit stated at upload, so re-reading the file uses it again.

Existing reps were all read as reps from rest with no flag: start_kind "rest", no
flags, confidence 1. Every exclusion made before this revision was a coach's, so
``coach_decided`` starts equal to ``excluded``.
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = '0004'
down_revision: str | None = '0003'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


UNITS_CHECK = "units IS NULL OR units IN ('m/s^2', 'g')"


def upgrade() -> None:
    if op.get_bind().dialect.name == 'sqlite':
        # Not a batch (table copy): dropping the old recordings table would cascade to every
        # rep (foreign keys are on). SQLite adds a column with its CHECK in place.
        op.execute(
            'ALTER TABLE recordings ADD COLUMN units VARCHAR(8) '
            f'CONSTRAINT ck_recordings_units CHECK ({UNITS_CHECK})'
        )
    else:
        op.add_column('recordings', sa.Column('units', sa.String(length=8), nullable=True))
        op.create_check_constraint(op.f('ck_recordings_units'), 'recordings', UNITS_CHECK)

    with op.batch_alter_table('reps', schema=None) as batch_op:
        batch_op.add_column(
            sa.Column('start_kind', sa.String(length=16), server_default='rest', nullable=False)
        )
        batch_op.add_column(
            sa.Column('flags', sa.JSON(), server_default=sa.text("'[]'"), nullable=False)
        )
        batch_op.add_column(
            sa.Column('confidence', sa.Float(), server_default='1', nullable=False)
        )
        batch_op.add_column(
            sa.Column('coach_decided', sa.Boolean(), server_default=sa.false(), nullable=False)
        )
        batch_op.create_check_constraint(
            op.f('ck_reps_start_kind'), "start_kind IN ('rest', 'touch_and_go')"
        )
        batch_op.create_check_constraint(
            op.f('ck_reps_confidence_range'), 'confidence >= 0 AND confidence <= 1'
        )

    op.execute(sa.text('UPDATE reps SET coach_decided = excluded'))


def downgrade() -> None:
    with op.batch_alter_table('reps', schema=None) as batch_op:
        batch_op.drop_constraint(op.f('ck_reps_confidence_range'), type_='check')
        batch_op.drop_constraint(op.f('ck_reps_start_kind'), type_='check')
        batch_op.drop_column('coach_decided')
        batch_op.drop_column('confidence')
        batch_op.drop_column('flags')
        batch_op.drop_column('start_kind')

    if op.get_bind().dialect.name == 'sqlite':
        op.execute('ALTER TABLE recordings DROP COLUMN units')  # in place, as upgrade added it
    else:
        op.drop_constraint(op.f('ck_recordings_units'), 'recordings', type_='check')
        op.drop_column('recordings', 'units')
