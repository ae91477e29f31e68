"""The collision engine: the arm's coal geometry, self pairs and the two-stage check."""
