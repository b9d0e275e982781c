"""Moved to :mod:`app.team.trends`; this name stays while :mod:`app.web.views` imports it."""

from app.team.trends import *  # noqa: F403
