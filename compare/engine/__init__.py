"""The engine layer: everything that runs a model, and the only layer that imports one.

A model is anything behind the protocol of `protocol` (`compare.Model`: `parameters` and
a call; optional outputs, units, accuracy, an order of accuracy); `models` is the registry
that resolves a name (`analytic`, `mbs`, `MODULE:NAME`) or an object into a model object
once, at the edge; `trucks` and `user_models` hold what the two kinds answer. A study's
plan (`plan`) is run by `sweep` on an executor (`executors`, in the order and with the time
left of `schedule`), each run through `guard` (a model's prints, exits and wall budget);
`provenance` records versions and the revision. The verification ladder (`verification`,
its one entry point) runs the trucks' rungs (`truck_rungs`) or those of any model or pair
(`model_rungs`, `model_checks`, `order_rung`), each a `rungs.Rung`. `runs` is one run of
several models side by side and the trucks' modes; `studies` what the API's study classes
share.
"""
