"""Figures: the paper's, the study plots, symbols, maps and domains."""
