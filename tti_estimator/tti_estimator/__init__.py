"""TTI estimator nodes: aoa_rings, param_match, curve_fit (and beyond the thesis: fusion, tracker)."""
