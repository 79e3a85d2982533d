"""``approxkit reproduce``: the paper's experiment end to end, measured, and taken further.

`settings` holds the sizes of a quick and a full run; each stage module computes one part
(`table1`, `table2`, `cases`, `controlled`) into plain result objects (`results`), and
`figures` and `report` render them. `run.reproduce` ties the stages together.
"""
