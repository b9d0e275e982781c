"""overview summaries

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-13 14:26:07.388016

Per-athlete test count and two latest fitted sessions, per-recording included-rep count:
the team overview and progress read these instead of aggregating every rep.
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = '0002'
down_revision: str | None = '0001'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table('athletes', schema=None) as batch_op:
        batch_op.add_column(sa.Column('test_count', sa.Integer(), server_default='0', nullable=False))
        batch_op.add_column(sa.Column('latest_session_id', sa.Integer(), nullable=True))
        batch_op.add_column(sa.Column('previous_session_id', sa.Integer(), nullable=True))

    with op.batch_alter_table('recordings', schema=None) as batch_op:
        batch_op.add_column(sa.Column('rep_count', sa.Integer(), server_default='0', nullable=False))

    # Fill the summaries of existing rows (the app keeps them up to date from here on).
    op.execute(
        "UPDATE recordings SET rep_count = (SELECT count(*) FROM reps "
        "WHERE reps.recording_id = recordings.id AND NOT reps.excluded)"
    )
    latest = (
        "(SELECT s.id FROM test_sessions s WHERE s.athlete_id = athletes.id "
        "AND s.fit_r IS NOT NULL ORDER BY s.test_date DESC, s.id DESC LIMIT 1 OFFSET {})"
    )
    op.execute(
        "UPDATE athletes SET "
        "test_count = (SELECT count(*) FROM test_sessions s WHERE s.athlete_id = athletes.id), "
        f"latest_session_id = {latest.format(0)}, previous_session_id = {latest.format(1)}"
    )



def downgrade() -> None:
    with op.batch_alter_table('recordings', schema=None) as batch_op:
        batch_op.drop_column('rep_count')

    with op.batch_alter_table('athletes', schema=None) as batch_op:
        batch_op.drop_column('previous_session_id')
        batch_op.drop_column('latest_session_id')
        batch_op.drop_column('test_count')

