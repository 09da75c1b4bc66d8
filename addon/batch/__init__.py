"""Batch checks: many inputs times a method/engine matrix, run one after another (--jobs 1), on
local worker processes or a running Dask scheduler (runner.py), with summary.json, JUnit XML and
--resume (outputs.py). tasks.py says what is checked and where its report goes; worker.py runs
one task in whatever process holds the bpy."""
