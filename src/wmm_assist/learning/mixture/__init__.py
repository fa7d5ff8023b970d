"""Gaussian mixtures: GMM by EM with a k-means start (eqs 23-24), GMR (eq 27) and the
per-Gaussian virtual springs of the demonstrator's impedance (eqs 25-26)."""
