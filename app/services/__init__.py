"""Use cases shared by the REST API (``app.api``) and the pages (``app.web``).

Each function takes a database session (the caller's one transaction), the
caller's team id and plain values or the schemas of ``app.schemas``; it raises
:mod:`app.core.errors` for anything the user can fix.
"""
