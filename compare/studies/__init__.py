"""The studies layer: named studies of the trucks that each write a page of the docs.

`reproduce` (the paper's study against its Table 2), `calibrate` (the road the paper
omits), `ride` and `ride_page` (ISO 8608 roads and ISO 2631-1 comfort), `teaching*` and
`workshop*` (the lecture notebook, the tutorial, their pages and figures), `explore` and
`explore_runs` (the models on sliders in a browser), `animation` (the truck as a GIF), and
`regenerate` (every committed result rebuilt, or checked, from a clean tree). They run
through the API and the engine, and are the only modules besides the engine's registry
that know the trucks by name.
"""
