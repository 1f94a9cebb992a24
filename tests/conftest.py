import os

# tests run at the fast fidelity unless the caller chose otherwise (make test sets it too)
os.environ.setdefault("STLREACH_FIDELITY", "fast")
os.environ.setdefault("MPLBACKEND", "Agg")
