"""The 2-D spatial backend: Pioneer 2DX robots with laser, odometry and the paper's
behaviours in a walled arena (``docs/spatial.md``).

Entry points: :func:`tavc_sched.simulation.backends.spatial.backend.run_seeds` (the backend
protocol, also reached as ``backends.get_backend("spatial")``), ``calibrate`` (layout
tuning and queueing-model fit) and ``render`` (Fig. 3-style pictures).
"""
