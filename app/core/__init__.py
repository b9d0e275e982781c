"""What every resource of the app shares: settings, the database, errors, request dependencies.

- :mod:`app.core.config`: the settings (environment variables with the ``LEGPRESS_`` prefix);
- :mod:`app.core.db`: the database engine, sessions and transactions;
- :mod:`app.core.errors`: the app's errors (:class:`~app.core.errors.AppError` and the use
  cases' errors with their HTTP status);
- :mod:`app.core.deps`: the request's database session (one transaction per request).
"""
