"""Gaussian mixtures: the mixture model (eqs 23-24, ``gaussian_mixture``), its EM fit with a
k-means start (``gmm``, ``kmeans``), GMR (eq 27, ``gmr``) and the per-Gaussian virtual springs of
the demonstrator's impedance (eqs 25-26, ``springs``)."""
