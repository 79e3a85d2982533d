"""Renderers of an explorer `Study`: a rich table, stable JSON, matplotlib plots.

They only read the result model (`approxkit.explore.model`); nothing here measures or stores.
"""
