"""Timing a joint path: TOPP-RA, closed-form straight motions, jerk bounds, splines."""
