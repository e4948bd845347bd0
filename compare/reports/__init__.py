"""The reports layer: a store in, markdown, JSON and figures out, never a model run.

`oat` and `oat_figures` report a one-at-a-time study, `gsa` and `gsa_figures` a global
one, `against` two stores of one plan side by side, `ladder_figures` a verification
ladder's per-point table and figures. `results` and `global_result` are the objects the
API returns for a store (`StudyResult`, `GlobalResult`, `open_result`, `write_report`).
Every word of a report follows the output it analyses: its name and unit as the store
records them (`outputs`); `markdown` holds the one number and table helper, `figures` the
one figure style (units on every axis, legends outside the data, at least 150 dpi).
"""
