"""Studies at scale: parameter grids and Monte Carlo plant draws over many controllers,
run on a local process pool or a Dask cluster, into an SQLite store that loses nothing.

Python API::

    from armtrack.studies import Sweep, run, load_results
    sweep = Sweep.from_toml("examples/sweep_gains.toml")
    run(sweep, "gains-out", workers=2)          # resumable: finished runs are skipped
    res = load_results("gains-out")
    df = res.to_pandas()                       # one row per run (needs pandas)

Sweep file (TOML)
-----------------
``base`` (required)
    The base scenario: a path relative to the sweep file, or an inline scenario table
    (the format of :mod:`armtrack.scenario.core`).
``controllers = ["afnnc", "rbf", ...]``
    Every grid point and plant draw runs with each (a paired comparison); default: the
    base scenario's controller. Each keeps the base's shared ``[gains]`` and its own
    parameters from ``[controller]``/``[controller_params.<name>]`` (else its defaults).
``[overrides]``
    Dot-path keys set on the base for every run, e.g. ``"duration_s" = 3.0``.
``[grid]``
    Dot-path keys into the scenario with lists of values: ``"controller.gamma_w" =
    [1e3, 1e4, 1e5]``, ``"gains.lam" = [20.0, 50.0]``, ``"plant.friction_coefficient" =
    [1.0, 2.0]``. ``mode = "product"`` (default, every combination) or ``"zip"`` (lists
    of one length, taken together). A ``controller.`` or ``gains.`` key applies to the
    controllers that have that parameter; one that lacks it runs once per combination
    of the other keys.
``[monte_carlo]``
    ``samples = N`` (>= 1) and ``seed = S``, and one table per uncertain parameter:
    ``link_mass`` (each link's mass, its inertia scaled with it), ``com_offset`` (each
    link's centre of mass, metres, ``axes = ["y"]`` to choose axes), ``coulomb_friction``,
    ``viscous_friction``, ``payload`` (scales the payload and the payload events by
    the same factor), ``disturbance_amplitude``, ``initial_error`` (q(0) − q_d(0)),
    ``disturbance_phase`` and ``reference_waypoints`` (offsets in rad added to each
    joint's phase and to the interior waypoints; ``apply = "absolute"``).
    Each table: ``dist = "uniform"`` (``low``, ``high``), ``"normal"`` (``mean``, ``std``)
    or ``"lognormal"`` (``mu``, ``sigma`` of log x), optional ``low``/``high`` bounds
    (the law truncated there), ``apply = "relative"`` (value = nominal·(1 + x), the
    default: ``low = -0.2, high = 0.2`` is ±20 %), ``"factor"`` (nominal·x) or
    ``"absolute"`` (x itself, e.g. the payload in kg; the centre-of-mass offset is always
    absolute), and optional ``joints = [1, 2]`` (1-based; default every joint/link).
    Draw ``k`` depends only on ``(seed, k)`` and on nothing else (not on the worker
    count, nor on the order, nor on the other distributions); the draw index pairs the
    controllers. The controllers' models keep the nominal values: a drawn plant is
    written as ``[plant.model_error]`` and plant values, so each is a scenario that
    re-runs with ``armtrack simulate``.
``[metrics]``
    ``primary = "name"`` ranks the runs (lower is better; default ``steady_state``, the
    steady-state error, max over joints). The scenario's window keys
    (``steady_state_window_s``, ``band_window_s``, ``jump_span_s``,
    ``convergence_threshold_rad``, ``approximation_band_nm``) override the base's.
    Named metrics, ``[metrics.e1_3s] kind = "mean_abs_error", window_s = [3.0, 3.3],
    joints = [1]``, replace the default set; kinds and keys are listed in
    :mod:`armtrack.scenario.metrics`. Each is recorded as the max over its joints
    (``e1_3s``) and per joint (``e1_3s.j1``).
``series = true``
    Also keep each run's time series in ``DIR/series/<run_id>.npz``.

Run store
---------
``DIR/runs.sqlite``: table ``runs`` (``run_id`` = hash of the run's resolved scenario,
controller and (grid, draw) index; ``controller``; ``params`` and ``metrics`` as JSON;
``status`` ok / limits_exceeded / diverged / failed; ``error``; ``wall_s``;
``finished_at``; ``reference_outside_limits``, 1 when the run's reference left the robot's
position limits, as a base with ``allow_limit_violation = true`` lets it) and table
``meta`` (schema version, sweep hash, the sweep, its number of runs, the sha256 of every
robot file its runs read). One transaction per finished run: re-running resumes, a killed
sweep loses at most the runs in flight, a store of another sweep, or whose robot file
changed, is refused. One sweep writes into a folder at a time (``flock`` on
``DIR/.lock``; a second one raises :class:`StoreBusyError`, or waits with ``wait=True``).
A run lost with its worker, the pool or the scheduler is never stored as the controller's
failure (see :mod:`armtrack.studies.coordinator`, the one loop of sweeps, tunes and ``reproduce``).
"""

from armtrack._lazy import attach

# Each name is imported from its module on first use: a sweep or tune file's first check
# (armtrack.studies.filecheck) runs before numba, scipy or Pinocchio is imported.
__getattr__, __dir__ = attach(__name__, {
    "SweepSummary": "execute", "dask_executor": "execute", "run": "execute", "warm_worker": "execute",
    "Results": "results", "load_results": "results",
    "RunRecord": "store", "RunStore": "store", "StoreBusyError": "store", "StoreError": "store",
    "RunSpec": "sweep", "Sweep": "sweep", "SweepError": "filecheck", "TuneError": "filecheck",
    "TuneSpec": "tunefile", "tune": "tuning", "study_storage": "tuning",
})

__all__ = [
    "Results", "RunRecord", "RunSpec", "RunStore", "StoreBusyError", "StoreError", "Sweep", "SweepError", "SweepSummary",
    "TuneError", "TuneSpec", "dask_executor", "load_results", "run", "study_storage", "tune", "warm_worker",
]
