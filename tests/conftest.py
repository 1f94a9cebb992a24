import os

# tests run at the fast fidelity unless the caller chose otherwise (make test sets it too)
os.environ.setdefault("STLREACH_FIDELITY", "fast")
os.environ.setdefault("MPLBACKEND", "Agg")


#: these solve or read the same scenario tubes at the fast fidelity: one worker runs them in this order,
#: so each tube is solved once (the reference tests store them, notebook 04 adds the other horizons,
#: 05 and 06 read them)
SHARED_TUBES = ("test_engine_reference.py", "04_hj_solving.ipynb", "05_penalized_network.ipynb",
                "06_milp_planning.ipynb")


def pytest_collection_modifyitems(config, items):
    """Under ``pytest -n 2 --dist loadgroup`` (``make test``) the :data:`SHARED_TUBES` items form one
    group; every other test or notebook goes to whichever worker is free."""
    import pytest

    for item in items:
        if item.path.name in SHARED_TUBES:
            item.add_marker(pytest.mark.xdist_group("shared_tubes"))
