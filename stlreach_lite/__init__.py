"""stlreach-lite: the runnable companion to DeepSTLReach (STL verification and synthesis with
deep reachability analysis and a layered MILP + MPC control architecture).

Modules: :mod:`~stlreach_lite.stl` (formulas, parser, robustness), :mod:`~stlreach_lite.regions`,
:mod:`~stlreach_lite.scenarios`, :mod:`~stlreach_lite.plotting`, :mod:`~stlreach_lite.widgets`,
:mod:`~stlreach_lite.report` (figures and ``REPORT.md``), :mod:`~stlreach_lite.config` (fidelity).
"""

__version__ = "0.1.0"
