"""Co-simulation master: scenarios of FMUs and Python blocks."""
