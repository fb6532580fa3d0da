"""What a saved sweep, study or map Dataset holds, read by the analyses that make it and by the
figures and commands that show it (analyses layer, below both: it imports no figure).
"""

from __future__ import annotations


def train_meshes(ds, var: str = "poincare_y") -> list[str]:
    """The meshes of a train's sweep, study or map that have variables of their own
    (``<var>_<mesh>``); empty for a pair."""
    if "mesh" not in ds.dims:
        return []
    return [str(m) for m in ds["mesh"].values if f"{var}_{m}" in ds]


def is_physical(ds) -> bool:
    """Whether the map's case reports physical units (um, N): its meshes know b and k_m."""
    return "dte_ptp_um" in ds


def default_quantity(ds) -> str:
    """What ``map.png`` contours by default: the dynamic factor for a physical case, the rms of
    y otherwise."""
    return "dynamic_factor" if is_physical(ds) else "y_rms"
