"""Performance: :mod:`quadsmc.perf.bench` (``quadsmc bench``, the env layers),
:mod:`quadsmc.perf.peers` (against RotorPy and PyFlyt, whose drivers in ``peer_drivers/`` run in
the peers' own venvs) and :mod:`quadsmc.perf.scaling` (the vector env's scaling plot)."""
