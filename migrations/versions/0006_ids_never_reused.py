"""ids never reused; tokens die with their creator

Revision ID: 0006
Revises: 0005
Create Date: 2026-12-17 18:05:00

SQLite hands out ``max(rowid) + 1``: the id of the newest row, once deleted, went to the
next row of any team, and an id a team's tool had kept pointed at another team's row
(issue 14, item 9). Every table is rebuilt ``INTEGER PRIMARY KEY AUTOINCREMENT``, whose
ids only grow; ``sqlite_sequence`` starts at each table's largest id now. PostgreSQL's
identity sequences never reuse an id: nothing to do there but the foreign key below.

An API token made in the app belongs to the coach who made it and dies with their
account (issue 14, item 7): ``api_tokens.created_by_coach_id`` cascades on delete (it was
SET NULL, which turned the token into a team token nobody answers for). Tokens made with
``legpress create-token`` have no creator and belong to the team.

SQLite rebuilds a table by copy and drop, and dropping a parent table with foreign keys on
would cascade to its children's rows: the rebuild runs with foreign keys off (which SQLite
allows only outside a transaction) and checks them all before it commits, as SQLite's
documented procedure for altering a table does. Each ``CREATE TABLE`` is the stored one with
its id column rewritten (each rewrite must match exactly once, or the migration stops): an
Alembic batch copy reflects every table and made each freshly migrated test database
0.5 s slower.
"""

import re
from collections.abc import Sequence

from alembic import op

revision: str = '0006'
down_revision: str | None = '0005'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

TABLES = (
    'teams', 'coaches', 'machines', 'training_plans', 'api_tokens', 'athletes',
    'login_sessions', 'plan_phases', 'anthropometrics', 'test_sessions', 'fit_jobs',
    'recordings', 'fit_results', 'reps',
)
TOKEN_CREATOR_FK = 'fk_api_tokens_created_by_coach_id_coaches'
TOKEN_CREATOR_SQL = (
    'CONSTRAINT fk_api_tokens_created_by_coach_id_coaches FOREIGN KEY(created_by_coach_id) '
    'REFERENCES coaches (id) ON DELETE {}'
)
PLAIN_ID = re.compile(r'\bid INTEGER NOT NULL,')
AUTOINCREMENT_ID = 'id INTEGER NOT NULL PRIMARY KEY AUTOINCREMENT,'
NAMED_PK = re.compile(r',\s*CONSTRAINT pk_(\w+) PRIMARY KEY \(id\)')


def _once(pattern: re.Pattern[str] | str, new: str, sql: str, table: str) -> str:
    """``sql`` with ``pattern`` replaced by ``new``; it must occur exactly once."""
    regex = pattern if isinstance(pattern, re.Pattern) else re.compile(re.escape(pattern))
    out, count = regex.subn(lambda _m: new, sql)
    if count != 1:
        raise RuntimeError(f'unexpected schema of {table}: {regex.pattern!r} found {count} times')
    return out


def _with_autoincrement(table: str, sql: str) -> str:
    sql = _once(NAMED_PK, '', sql, table)
    return _once(PLAIN_ID, AUTOINCREMENT_ID, sql, table)


def _without_autoincrement(table: str, sql: str) -> str:
    sql = _once(AUTOINCREMENT_ID, 'id INTEGER NOT NULL,', sql, table)
    return _once(re.compile(r'\n\)$'), f', \n\tCONSTRAINT pk_{table} PRIMARY KEY (id)\n)', sql, table)


def _rebuild_sqlite(rewrite, token_creator: tuple[str, str]) -> None:
    """Rebuild every table with its ``CREATE TABLE`` rewritten, by SQLite's documented
    procedure: foreign keys off (outside a transaction), new table, copy, drop, rename, the
    indexes again, every foreign key checked before the commit."""
    bind = op.get_bind()
    # The PRAGMA is a no-op inside a transaction, and SQLAlchemy's autocommit mode still
    # begins one here (app.core.db emits BEGIN itself): end and restart the migration's
    # transaction on the driver's connection, around the rebuild.
    raw = bind.connection.dbapi_connection
    raw.execute('COMMIT')
    raw.execute('PRAGMA foreign_keys=OFF')
    raw.execute('BEGIN')
    done = False
    try:
        for table in TABLES:
            _rebuild_table(bind, table, rewrite, token_creator)
        broken = bind.exec_driver_sql('PRAGMA foreign_key_check').fetchall()
        if broken:
            raise RuntimeError(f'foreign keys broken by the rebuild: {broken[:5]}')
        done = True
    finally:
        raw.execute('COMMIT' if done else 'ROLLBACK')
        raw.execute('PRAGMA foreign_keys=ON')
        raw.execute('BEGIN')


def _rebuild_table(bind, table: str, rewrite, token_creator: tuple[str, str]) -> None:
    sql, = bind.exec_driver_sql(
        "SELECT sql FROM sqlite_master WHERE type = 'table' AND name = ?", (table,)
    ).one()
    indexes = bind.exec_driver_sql(
        "SELECT sql FROM sqlite_master WHERE type = 'index' AND tbl_name = ? "
        'AND sql IS NOT NULL',
        (table,),
    ).scalars().all()
    new_sql = rewrite(table, sql)
    if table == 'api_tokens':
        old, new = (TOKEN_CREATOR_SQL.format(x) for x in token_creator)
        new_sql = _once(old, new, new_sql, table)
    new_sql = _once(
        re.compile(r'^CREATE TABLE "?' + table + r'"? \('), f'CREATE TABLE "_new_{table}" (',
        new_sql, table,
    )
    bind.exec_driver_sql(new_sql)
    bind.exec_driver_sql(f'INSERT INTO "_new_{table}" SELECT * FROM "{table}"')
    bind.exec_driver_sql(f'DROP TABLE "{table}"')
    bind.exec_driver_sql(f'ALTER TABLE "_new_{table}" RENAME TO "{table}"')
    for index_sql in indexes:
        bind.exec_driver_sql(index_sql)


def _token_creator_fk(ondelete: str) -> None:
    op.drop_constraint(TOKEN_CREATOR_FK, 'api_tokens', type_='foreignkey')
    op.create_foreign_key(
        TOKEN_CREATOR_FK, 'api_tokens', 'coaches', ['created_by_coach_id'], ['id'],
        ondelete=ondelete,
    )


def upgrade() -> None:
    if op.get_bind().dialect.name == 'sqlite':
        _rebuild_sqlite(_with_autoincrement, ('SET NULL', 'CASCADE'))
    else:
        _token_creator_fk('CASCADE')


def downgrade() -> None:
    if op.get_bind().dialect.name == 'sqlite':
        _rebuild_sqlite(_without_autoincrement, ('CASCADE', 'SET NULL'))
    else:
        _token_creator_fk('SET NULL')
