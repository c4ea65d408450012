"""Plots of the analyses (matplotlib, imported on use): the noise study's SD along S and its
Cartesian spread (:mod:`~trunkrs.analysis.plots.robustness`), the workspace maps
(:mod:`~trunkrs.analysis.plots.workspace`) and the MuJoCo comparison
(:mod:`~trunkrs.analysis.plots.validation`)."""
