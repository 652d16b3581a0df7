"""The files of a results folder: the tables streamed and converted a day at a time
(:mod:`~pvcosim.results.tables`), the run metrics accumulated step by step
(:mod:`~pvcosim.results.metrics`) and the JSON and CSV files beside them
(:mod:`~pvcosim.results.files`). The recorder service writes them; the report, the Python
API, the dashboard and ``pvcosim recover`` read them.

Columns and units: docs/results.md.
"""
