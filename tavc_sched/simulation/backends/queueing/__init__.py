"""The queueing backend: the exact interference network as a discrete-event simulation.

* :mod:`.engine` -- ``simulate`` and ``run_seeds`` (the backend protocol);
* :mod:`.kernel` -- the compiled event loop and :class:`~.kernel.QueueingStepper`.
"""
