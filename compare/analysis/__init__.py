"""The analysis layer: pure functions on rows and arrays, the bottom of the engine.

What a study is and what its numbers mean, with no model run and no file written: the
designs (`designs`: OAT levels, Morris, Sobol', eFAST, delta, PAWN samples, groups, the
convergence subsets), the problem a global design samples (`problem`, `methods`), the
one-at-a-time indices and fuzzy sets (`sensitivity`), the global indices through SALib and
their warnings (`gsa`, `given_data`), the agreement of two models (`agreement`), the
observed order of accuracy and the grid convergence index (`order`), and the paper's
Table 2 with the checks of its findings (`paper`, `paper_checks`). It imports nothing of
`compare` but the errors module.
"""
