"""Figures from result files (the last step of config -> run -> result file -> figure).

Every figure is drawn from the datasets of one HDF5 result file, read through
:func:`fricobs.results.read`; nothing is recomputed here (display-only array
operations such as a norm or masking non-finite values are the exception).
States are read by name (the file's ``states``), never by column position.

The figure kinds, by the result file's root attribute ``kind`` (``fricobs plot --list-kinds``
lists them with their descriptions; the first of each is its default):

* ``simulation`` (:mod:`.simulation`): ``states``, ``friction``, ``torque``, ``phase``,
  ``mode``, ``projection`` (also of several runs over each other); ``adaptation`` (:mod:`.adaptive`).
* ``arm`` (:mod:`.arm`): ``joints``, ``joint-phase``, ``arm`` (a planar chain in its plane).
* ``gain_map`` and ``lyapunov_regions`` (:mod:`.maps`): ``gain_map``, ``lyapunov``.
* ``rest_set`` (:mod:`.rest_set`): ``rest_set`` (an arm's rest set, from ``equilibrium-set ARM -o``).
* ``sweep`` (:mod:`.sweep`): ``bifurcation``, ``coexistence``.
* ``branch`` (:mod:`.branch`): ``branch``.
* ``fold_curve`` (:mod:`.fold_curve`): ``fold_curve``.

Each kind is registered once, beside its builder, in :mod:`.registry`; :mod:`._common`
holds the style, labels, reading and reproducible saving; :mod:`.render` draws and writes
figures of any kind.
"""

from __future__ import annotations

from . import registry
from ._common import (
    DPI,
    FORMATS,
    KEY_LABELS,
    LOGE,
    STYLE,
    X1,
    X2,
    XH,
    E,
    T,
    U,
    config_name,
    config_of,
    file_kind,
    load,
    output_format,
    parameter_text,
    save,
)
from .adaptive import plot_adaptation
from .arm import plot_arm_plane, plot_joint_phase, plot_joints
from .branch import plot_branch, stability_runs
from .fold_curve import plot_fold_curve
from .identify import plot_design, plot_friction_fit
from .maps import plot_gain_map, plot_lyapunov
from .registry import Kind, check_kind, default_kind, describe, kinds_for
from .render import Plot, default_output, figure, plot, plot_many
from .rest_set import plot_rest_set, rest_set_intervals
from .simulation import plot_friction, plot_mode, plot_phase, plot_projection, plot_states, plot_torque
from .sweep import CLASS_STYLE, plot_bifurcation, plot_coexistence

# the imports of .adaptive, .arm, .branch, .fold_curve, .identify, .maps, .rest_set, .simulation and .sweep
# above have registered their kinds
KINDS: dict[str, tuple[str, ...]] = registry.by_file()  # figure kinds per result-file kind, default first
ALL_KINDS: tuple[str, ...] = registry.all_kinds()
DESCRIPTIONS: dict[str, str] = dict(registry.describe(list(ALL_KINDS)))

__all__ = [
    "ALL_KINDS", "CLASS_STYLE", "DESCRIPTIONS", "DPI", "E", "FORMATS", "KEY_LABELS", "KINDS", "LOGE", "STYLE",
    "T", "U", "X1", "X2", "XH",
    "Kind", "Plot",
    "check_kind", "config_name", "config_of", "default_kind", "default_output", "describe", "figure", "file_kind",
    "kinds_for", "load", "output_format", "parameter_text", "plot", "plot_many", "save", "stability_runs",
    "plot_bifurcation", "plot_branch", "plot_coexistence", "plot_fold_curve", "plot_friction", "plot_gain_map",
    "plot_lyapunov",
    "plot_mode", "plot_phase", "plot_projection", "plot_states", "plot_torque", "plot_design", "plot_friction_fit",
    "plot_arm_plane", "plot_joint_phase", "plot_joints", "plot_adaptation", "plot_rest_set", "rest_set_intervals",
]
