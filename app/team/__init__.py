"""The team's read model: an athlete's progress and the team overview, for the API and pages."""
