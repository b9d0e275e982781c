"""legpress app: the service around the engine (web, API, database, worker, CLI)."""
