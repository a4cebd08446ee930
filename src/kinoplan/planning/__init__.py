"""kinoplan.planning."""
