"""Closed forms of the interference model, with no simulation in them.

* :mod:`.mva` -- exact mean value analysis of closed product-form networks;
* :mod:`.queueing_model` -- the queueing interference model: its network, parameters
  and the distributions a trial draws from.
"""
