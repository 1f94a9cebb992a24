import os

# tests run at the fast fidelity unless the caller chose otherwise (make test sets it too)
os.environ.setdefault("STLREACH_FIDELITY", "fast")
os.environ.setdefault("MPLBACKEND", "Agg")


#: these solve or read the same scenario tubes at the fast fidelity: one worker runs them in this order,
#: so each tube is solved once (the reference tests store them, the README's code and notebook 05 read
#: them and 05 adds the other horizons, 06, 07 and 08 read them)
SHARED_TUBES = ("test_engine_reference.py", "test_readme.py", "05_hj_solving.ipynb", "06_penalized_network.ipynb",
                "07_milp_planning.ipynb", "08_mpc_runtime_assurance.ipynb")
#: files that solve the same tubes as each other (a module-scoped fixture's, or a notebook's and a
#: test's): each group on one worker, so each tube is solved once
ONE_WORKER = {"test_montecarlo.py": "test_montecarlo", "test_mra.py": "conflict_toy",
              "04_mra_ordering.ipynb": "conflict_toy"}


def pytest_collection_modifyitems(config, items):
    """Under ``pytest -n 2 --dist loadgroup`` (``make test``) the :data:`SHARED_TUBES` items form one
    group, in that order, and the files of each :data:`ONE_WORKER` group one group; every other test or
    notebook goes to whichever worker is free."""
    import pytest

    order = {name: rank for rank, name in enumerate(SHARED_TUBES)}
    shared = [item for item in items if item.path.name in order]
    for item in shared:
        item.add_marker(pytest.mark.xdist_group("shared_tubes"))
    in_order = iter(sorted(shared, key=lambda item: order[item.path.name]))  # stable within a file
    items[:] = [next(in_order) if item.path.name in order else item for item in items]
    for item in items:
        if item.path.name in ONE_WORKER:
            item.add_marker(pytest.mark.xdist_group(ONE_WORKER[item.path.name]))

