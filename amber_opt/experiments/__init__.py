"""The experiments layer: many runs of the NLP and what is made of them.

* :mod:`.records`: a run's record and seed;
* :mod:`.store`: the run store and its identity;
* :mod:`.executor`: running many runs on a process pool or any executor;
* :mod:`.sweep`: ``sweep``, the multi-start study of one terrain;
* :mod:`.study`: the paper's Table II from seven sweeps.

Public through :mod:`amber_opt.sweep` and :mod:`amber_opt.study`.
"""
