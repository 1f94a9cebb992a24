"""stlreach-lite: the runnable companion to DeepSTLReach (STL verification and synthesis with
deep reachability analysis and a layered MILP + MPC control architecture).

The modules, by the paper's sections:

- **2.1 STL**: :mod:`~stlreach_lite.stl` (formulas, their text syntax, robustness), :mod:`~stlreach_lite.regions`
  (boxes and their signed distances), :mod:`~stlreach_lite.signals` (example signals).
- **2.2 BRTs**: :mod:`~stlreach_lite.dynamics` (the double integrator), :mod:`~stlreach_lite.values`
  (atoms as values on the grid), :mod:`~stlreach_lite.grid`, :mod:`~stlreach_lite.hjsolve` (one stage
  solve on hj-reachability), :mod:`~stlreach_lite.schemes` (what a scheme does to a boundary),
  :mod:`~stlreach_lite.tube` (a value tube and its slices), :mod:`~stlreach_lite.resolution` (what a
  grid resolves of a map, before solving), :mod:`~stlreach_lite.value_iteration` (the Bellman
  recursion on a grid, before the HJ equation).
- **3.2.1 MRA**: :mod:`~stlreach_lite.mra` (which stages a conjunction needs),
  :mod:`~stlreach_lite.programme` (STL to a programme of stages), :mod:`~stlreach_lite.executor` (runs
  it), :mod:`~stlreach_lite.tube_store` (stored tubes and the reuse of longer horizons),
  :mod:`~stlreach_lite.reach` (the engine's public face: ``feasible_set``), :mod:`~stlreach_lite.workers`
  (independent solves here or on a Dask cluster), :mod:`~stlreach_lite.mra_pieces` (two obligations'
  stage pieces, for composing their orderings by hand).
- **3.2.2 Deep reachability**: :mod:`~stlreach_lite.neural` (the penalised network),
  :mod:`~stlreach_lite.set_metrics` (a learned set against its truth, and its margin),
  :mod:`~stlreach_lite.query_cost` (Table 1), :mod:`~stlreach_lite.families` (beyond the paper: a
  network conditioned on where the obstacle is).
- **3.3.1 MILP planning**: :mod:`~stlreach_lite.milp` (the planner and its plans),
  :mod:`~stlreach_lite.milp_encoding` (STL to big-M rows), :mod:`~stlreach_lite.lp` (a solver-neutral
  programme; HiGHS and Gurobi), :mod:`~stlreach_lite.branch_and_bound` (the search a MILP solver runs,
  small enough to draw).
- **3.3.2 MPC**: :mod:`~stlreach_lite.mpc` (tracking with barriers, on CasADi),
  :mod:`~stlreach_lite.barriers` (the discrete-time barrier and what it does on one step),
  :mod:`~stlreach_lite.monitor` (beyond the paper: online feasibility of what remains of a spec),
  :mod:`~stlreach_lite.engine_error` (how far a grid's value lies above the truth: what the alarm allows for).
- **4 Simulations**: :mod:`~stlreach_lite.scenarios` (the three scenarios, the conflict toy, a map of your
  own), :mod:`~stlreach_lite.stlpy_scenarios` (stlpy's benchmarks as scenarios),
  :mod:`~stlreach_lite.montecarlo` (Fig. 1 centre), :mod:`~stlreach_lite.clairvoyant` (could any control
  have avoided the obstacle?).
- **Ground truth**: :mod:`~stlreach_lite.closed_form` (closed forms the engine is held against),
  :mod:`~stlreach_lite.comparison` (a computed set against a truth), :mod:`~stlreach_lite.convergence`
  (grid refinement against a closed form, and its observed order).
- **Around them**: :mod:`~stlreach_lite.cache` (results keyed by their inputs; the one lookup of the
  cache, then what ships), :mod:`~stlreach_lite.config` (fidelity), :mod:`~stlreach_lite.report`
  (figures and ``REPORT.md``), :mod:`~stlreach_lite.plotting`, :mod:`~stlreach_lite.widgets`,
  :mod:`~stlreach_lite.exercises`, :mod:`~stlreach_lite.cli` (``python -m stlreach_lite``),
  :mod:`~stlreach_lite.meta`, :mod:`~stlreach_lite.site` (the course as a website: ``make site``).
"""

__version__ = "0.1.0"
