"""The paper's published results (its Table 2, spec section 8), for comparison only.

Each entry: parameter -> (SI worst, [membership in set 1, 2, 3, 4]), in the
paper's row order (the order of firetruck_core.parameters.NAMES).
"""

from __future__ import annotations

CITATION = ("F. Hajdu, G. Molnarka, R. Kuti: One-at-a-Time Sensitivity Study of a Nonlinear "
            "Fire Truck Suspension Model, FME Transactions (2019), Table 2")

TABLE2: dict[str, tuple[float, list[float]]] = {
    "m": (4.28, [0, 0.85, 0.05, 0.1]),
    "m_f": (0, [1, 0, 0, 0]),
    "m_r": (0.003, [1, 0, 0, 0]),
    "J": (0.028, [1, 0, 0, 0]),
    "k_fs": (0.7, [0.96, 0.035, 0.005, 0]),
    "k_rs": (1.4, [0.77, 0.1, 0.13, 0]),
    "k_ft": (0.75, [0.99, 0, 0.01, 0]),
    "k_rt": (12.98, [0.78, 0, 0.18, 0.04]),
    "c_fs": (0.019, [1, 0, 0, 0]),
    "c_rs": (0.17, [0.82, 0.18, 0, 0]),
    "c_ft": (0, [1, 0, 0, 0]),
    "c_rt": (0, [1, 0, 0, 0]),
    "a": (1.65, [0.8, 0.14, 0.06, 0]),
    "b": (0.1, [0, 1, 0, 0]),
    "s_fs": (7.8, [0.705, 0.125, 0, 0.17]),
    "s_rs": (2.9, [0, 0, 0.3, 0.7]),
    "d_fs": (0.012, [1, 0, 0, 0]),
    "d_rs": (0.55, [0.79, 0.21, 0, 0]),
    "s_ft": (0.022, [1, 0, 0, 0]),
    "s_rt": (22, [0, 0.98, 0, 0.02]),
    "lambda": (135, [0, 0.64, 0.18, 0.18]),
    "v": (2.5, [0.3, 0.23, 0.36, 0.11]),
    "A": (10, [0, 0.995, 0, 0.005]),
}
