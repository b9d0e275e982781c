"""The coach's browser: server-rendered HTML pages over the services' use cases."""
