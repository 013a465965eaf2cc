"""Plotting: one function per figure. Each takes computed results and returns a Figure; none
computes anything itself."""
