"""initial schema

Revision ID: 0001
Revises: (none)
Create Date: 2026-12-13 13:53:08.088688
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op



revision: str = '0001'
down_revision: str | None = None
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    
    op.create_table('teams',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('name', sa.String(length=120), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_teams')),
    sa.UniqueConstraint('name', name=op.f('uq_teams_name'))
    )
    op.create_table('coaches',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('team_id', sa.Integer(), nullable=False),
    sa.Column('email', sa.String(length=254), nullable=False),
    sa.Column('name', sa.String(length=120), nullable=False),
    sa.Column('password_hash', sa.String(length=255), nullable=False),
    sa.Column('role', sa.String(length=16), nullable=False),
    sa.Column('is_active', sa.Boolean(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.CheckConstraint("role IN ('owner', 'coach')", name=op.f('ck_coaches_role')),
    sa.ForeignKeyConstraint(['team_id'], ['teams.id'], name=op.f('fk_coaches_team_id_teams'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_coaches')),
    sa.UniqueConstraint('email', name=op.f('uq_coaches_email'))
    )
    with op.batch_alter_table('coaches', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_coaches_team_id'), ['team_id'], unique=False)

    op.create_table('machines',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('team_id', sa.Integer(), nullable=False),
    sa.Column('name', sa.String(length=200), nullable=False),
    sa.Column('ramp_angle_deg', sa.Float(), nullable=False),
    sa.Column('chair_mass_kg', sa.Float(), nullable=False),
    sa.Column('notes', sa.Text(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['team_id'], ['teams.id'], name=op.f('fk_machines_team_id_teams'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_machines')),
    sa.UniqueConstraint('team_id', 'name', name=op.f('uq_machines_team_id_name'))
    )
    op.create_table('training_plans',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('team_id', sa.Integer(), nullable=False),
    sa.Column('name', sa.String(length=200), nullable=False),
    sa.Column('start_date', sa.Date(), nullable=False),
    sa.Column('end_date', sa.Date(), nullable=False),
    sa.Column('goal', sa.Text(), nullable=False),
    sa.Column('notes', sa.Text(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['team_id'], ['teams.id'], name=op.f('fk_training_plans_team_id_teams'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_training_plans'))
    )
    with op.batch_alter_table('training_plans', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_training_plans_team_id'), ['team_id'], unique=False)

    op.create_table('api_tokens',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('team_id', sa.Integer(), nullable=False),
    sa.Column('name', sa.String(length=120), nullable=False),
    sa.Column('token_hash', sa.String(length=64), nullable=False),
    sa.Column('prefix', sa.String(length=16), nullable=False),
    sa.Column('created_by_coach_id', sa.Integer(), nullable=True),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('revoked_at', sa.DateTime(timezone=True), nullable=True),
    sa.ForeignKeyConstraint(['created_by_coach_id'], ['coaches.id'], name=op.f('fk_api_tokens_created_by_coach_id_coaches'), ondelete='SET NULL'),
    sa.ForeignKeyConstraint(['team_id'], ['teams.id'], name=op.f('fk_api_tokens_team_id_teams'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_api_tokens')),
    sa.UniqueConstraint('token_hash', name=op.f('uq_api_tokens_token_hash'))
    )
    with op.batch_alter_table('api_tokens', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_api_tokens_team_id'), ['team_id'], unique=False)

    op.create_table('athletes',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('team_id', sa.Integer(), nullable=False),
    sa.Column('name', sa.String(length=200), nullable=False),
    sa.Column('sex', sa.String(length=8), nullable=True),
    sa.Column('birth_year', sa.Integer(), nullable=True),
    sa.Column('notes', sa.Text(), nullable=False),
    sa.Column('plan_id', sa.Integer(), nullable=True),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.CheckConstraint("sex IS NULL OR sex IN ('female', 'male', 'other')", name=op.f('ck_athletes_sex')),
    sa.ForeignKeyConstraint(['plan_id'], ['training_plans.id'], name=op.f('fk_athletes_plan_id_training_plans'), ondelete='SET NULL'),
    sa.ForeignKeyConstraint(['team_id'], ['teams.id'], name=op.f('fk_athletes_team_id_teams'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_athletes'))
    )
    with op.batch_alter_table('athletes', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_athletes_plan_id'), ['plan_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_athletes_team_id_name'), ['team_id', 'name'], unique=False)

    op.create_table('login_sessions',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('token_hash', sa.String(length=64), nullable=False),
    sa.Column('coach_id', sa.Integer(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('expires_at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['coach_id'], ['coaches.id'], name=op.f('fk_login_sessions_coach_id_coaches'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_login_sessions')),
    sa.UniqueConstraint('token_hash', name=op.f('uq_login_sessions_token_hash'))
    )
    with op.batch_alter_table('login_sessions', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_login_sessions_coach_id'), ['coach_id'], unique=False)

    op.create_table('plan_phases',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('plan_id', sa.Integer(), nullable=False),
    sa.Column('name', sa.String(length=200), nullable=False),
    sa.Column('start_date', sa.Date(), nullable=False),
    sa.Column('end_date', sa.Date(), nullable=False),
    sa.Column('goal', sa.Text(), nullable=False),
    sa.ForeignKeyConstraint(['plan_id'], ['training_plans.id'], name=op.f('fk_plan_phases_plan_id_training_plans'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_plan_phases'))
    )
    with op.batch_alter_table('plan_phases', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_plan_phases_plan_id'), ['plan_id'], unique=False)

    op.create_table('anthropometrics',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('athlete_id', sa.Integer(), nullable=False),
    sa.Column('measured_on', sa.Date(), nullable=False),
    sa.Column('body_mass_kg', sa.Float(), nullable=False),
    sa.Column('limb_length_m', sa.Float(), nullable=False),
    sa.Column('moment_arm_ratio', sa.Float(), nullable=False),
    sa.CheckConstraint('body_mass_kg > 0', name=op.f('ck_anthropometrics_body_mass_positive')),
    sa.CheckConstraint('limb_length_m > 0', name=op.f('ck_anthropometrics_limb_length_positive')),
    sa.CheckConstraint('moment_arm_ratio > 0', name=op.f('ck_anthropometrics_moment_arm_ratio_positive')),
    sa.ForeignKeyConstraint(['athlete_id'], ['athletes.id'], name=op.f('fk_anthropometrics_athlete_id_athletes'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_anthropometrics')),
    sa.UniqueConstraint('athlete_id', 'measured_on', name=op.f('uq_anthropometrics_athlete_id_measured_on'))
    )
    op.create_table('test_sessions',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('team_id', sa.Integer(), nullable=False),
    sa.Column('athlete_id', sa.Integer(), nullable=False),
    sa.Column('machine_id', sa.Integer(), nullable=False),
    sa.Column('test_date', sa.Date(), nullable=False),
    sa.Column('start_knee_angle_deg', sa.Float(), nullable=False),
    sa.Column('notes', sa.Text(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('rep_count', sa.Integer(), nullable=False),
    sa.Column('mean_peak_velocity_m_s', sa.Float(), nullable=True),
    sa.Column('mean_time_to_peak_s', sa.Float(), nullable=True),
    sa.Column('fit_status', sa.String(length=16), nullable=True),
    sa.Column('fit_r', sa.Float(), nullable=True),
    sa.Column('fit_r_low', sa.Float(), nullable=True),
    sa.Column('fit_r_high', sa.Float(), nullable=True),
    sa.Column('fit_m_star_kg', sa.Float(), nullable=True),
    sa.Column('fit_m_star_low_kg', sa.Float(), nullable=True),
    sa.Column('fit_m_star_high_kg', sa.Float(), nullable=True),
    sa.Column('e1rm_kg', sa.Float(), nullable=True),
    sa.Column('body_mass_kg', sa.Float(), nullable=True),
    sa.Column('fitted_at', sa.DateTime(timezone=True), nullable=True),
    sa.CheckConstraint("fit_status IS NULL OR fit_status IN ('queued', 'running', 'done', 'failed')", name=op.f('ck_test_sessions_fit_status')),
    sa.ForeignKeyConstraint(['athlete_id'], ['athletes.id'], name=op.f('fk_test_sessions_athlete_id_athletes'), ondelete='CASCADE'),
    sa.ForeignKeyConstraint(['machine_id'], ['machines.id'], name=op.f('fk_test_sessions_machine_id_machines'), ondelete='RESTRICT'),
    sa.ForeignKeyConstraint(['team_id'], ['teams.id'], name=op.f('fk_test_sessions_team_id_teams'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_test_sessions'))
    )
    with op.batch_alter_table('test_sessions', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_test_sessions_athlete_id_test_date'), ['athlete_id', 'test_date'], unique=False)
        batch_op.create_index(batch_op.f('ix_test_sessions_machine_id'), ['machine_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_test_sessions_team_id_test_date'), ['team_id', 'test_date'], unique=False)

    op.create_table('fit_jobs',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('session_id', sa.Integer(), nullable=False),
    sa.Column('status', sa.String(length=16), nullable=False),
    sa.Column('attempts', sa.Integer(), nullable=False),
    sa.Column('claim_token', sa.String(length=32), nullable=True),
    sa.Column('enqueued_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('started_at', sa.DateTime(timezone=True), nullable=True),
    sa.Column('heartbeat_at', sa.DateTime(timezone=True), nullable=True),
    sa.Column('finished_at', sa.DateTime(timezone=True), nullable=True),
    sa.Column('error', sa.Text(), nullable=True),
    sa.CheckConstraint("status IN ('queued', 'running', 'done', 'failed')", name=op.f('ck_fit_jobs_status')),
    sa.ForeignKeyConstraint(['session_id'], ['test_sessions.id'], name=op.f('fk_fit_jobs_session_id_test_sessions'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_fit_jobs'))
    )
    with op.batch_alter_table('fit_jobs', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_fit_jobs_session_id'), ['session_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_fit_jobs_status_heartbeat_at'), ['status', 'heartbeat_at'], unique=False)

    op.create_table('recordings',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('session_id', sa.Integer(), nullable=False),
    sa.Column('original_filename', sa.String(length=255), nullable=False),
    sa.Column('sha256', sa.String(length=64), nullable=False),
    sa.Column('content', sa.LargeBinary(), nullable=False),
    sa.Column('size_bytes', sa.Integer(), nullable=False),
    sa.Column('format', sa.String(length=64), nullable=False),
    sa.Column('sample_rate_hz', sa.Float(), nullable=True),
    sa.Column('load_kg', sa.Float(), nullable=False),
    sa.Column('message', sa.Text(), nullable=False),
    sa.Column('mean_velocity_m_s', sa.Float(), nullable=True),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.CheckConstraint('load_kg > 0', name=op.f('ck_recordings_load_positive')),
    sa.ForeignKeyConstraint(['session_id'], ['test_sessions.id'], name=op.f('fk_recordings_session_id_test_sessions'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_recordings')),
    sa.UniqueConstraint('session_id', 'sha256', name=op.f('uq_recordings_session_id_sha256'))
    )
    with op.batch_alter_table('recordings', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_recordings_session_id'), ['session_id'], unique=False)

    op.create_table('fit_results',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('job_id', sa.Integer(), nullable=False),
    sa.Column('session_id', sa.Integer(), nullable=False),
    sa.Column('model_version', sa.String(length=64), nullable=False),
    sa.Column('result', sa.JSON(), nullable=False),
    sa.Column('inputs', sa.JSON(), nullable=False),
    sa.Column('r', sa.Float(), nullable=False),
    sa.Column('r_low', sa.Float(), nullable=True),
    sa.Column('r_high', sa.Float(), nullable=True),
    sa.Column('m_star_kg', sa.Float(), nullable=False),
    sa.Column('m_star_low_kg', sa.Float(), nullable=True),
    sa.Column('m_star_high_kg', sa.Float(), nullable=True),
    sa.Column('e1rm_kg', sa.Float(), nullable=True),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['job_id'], ['fit_jobs.id'], name=op.f('fk_fit_results_job_id_fit_jobs'), ondelete='CASCADE'),
    sa.ForeignKeyConstraint(['session_id'], ['test_sessions.id'], name=op.f('fk_fit_results_session_id_test_sessions'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_fit_results')),
    sa.UniqueConstraint('job_id', name=op.f('uq_fit_results_job_id'))
    )
    with op.batch_alter_table('fit_results', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_fit_results_session_id'), ['session_id'], unique=False)

    op.create_table('reps',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('recording_id', sa.Integer(), nullable=False),
    sa.Column('index', sa.Integer(), nullable=False),
    sa.Column('start_s', sa.Float(), nullable=False),
    sa.Column('end_s', sa.Float(), nullable=False),
    sa.Column('peak_velocity_m_s', sa.Float(), nullable=False),
    sa.Column('time_to_peak_s', sa.Float(), nullable=False),
    sa.Column('mean_velocity_m_s', sa.Float(), nullable=False),
    sa.Column('mean_propulsive_velocity_m_s', sa.Float(), nullable=False),
    sa.Column('duration_s', sa.Float(), nullable=False),
    sa.Column('displacement_m', sa.Float(), nullable=False),
    sa.Column('t_s', sa.LargeBinary(), nullable=False),
    sa.Column('v_m_s', sa.LargeBinary(), nullable=False),
    sa.Column('excluded', sa.Boolean(), nullable=False),
    sa.ForeignKeyConstraint(['recording_id'], ['recordings.id'], name=op.f('fk_reps_recording_id_recordings'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_reps')),
    sa.UniqueConstraint('recording_id', 'index', name=op.f('uq_reps_recording_id_index'))
    )
    


def downgrade() -> None:
    
    op.drop_table('reps')
    with op.batch_alter_table('fit_results', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_fit_results_session_id'))

    op.drop_table('fit_results')
    with op.batch_alter_table('recordings', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_recordings_session_id'))

    op.drop_table('recordings')
    with op.batch_alter_table('fit_jobs', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_fit_jobs_status_heartbeat_at'))
        batch_op.drop_index(batch_op.f('ix_fit_jobs_session_id'))

    op.drop_table('fit_jobs')
    with op.batch_alter_table('test_sessions', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_test_sessions_team_id_test_date'))
        batch_op.drop_index(batch_op.f('ix_test_sessions_machine_id'))
        batch_op.drop_index(batch_op.f('ix_test_sessions_athlete_id_test_date'))

    op.drop_table('test_sessions')
    op.drop_table('anthropometrics')
    with op.batch_alter_table('plan_phases', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_plan_phases_plan_id'))

    op.drop_table('plan_phases')
    with op.batch_alter_table('login_sessions', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_login_sessions_coach_id'))

    op.drop_table('login_sessions')
    with op.batch_alter_table('athletes', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_athletes_team_id_name'))
        batch_op.drop_index(batch_op.f('ix_athletes_plan_id'))

    op.drop_table('athletes')
    with op.batch_alter_table('api_tokens', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_api_tokens_team_id'))

    op.drop_table('api_tokens')
    with op.batch_alter_table('training_plans', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_training_plans_team_id'))

    op.drop_table('training_plans')
    op.drop_table('machines')
    with op.batch_alter_table('coaches', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_coaches_team_id'))

    op.drop_table('coaches')
    op.drop_table('teams')
    
