"""Bringup of the TTI suite: record, play, echo, the pipeline runner and the demo."""
