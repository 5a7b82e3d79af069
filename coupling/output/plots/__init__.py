"""Figures (matplotlib): the estimate's, the accuracy study's, the sweep's."""
