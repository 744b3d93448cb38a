"""The simulated six-sensor UV imager (uv_imager node) of the TTI suite."""
