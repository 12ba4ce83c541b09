"""The benchmark: every finished run of a sweep and the baselines scored on the same test
episodes, one CSV row per episode, and the report's numbers.

- :mod:`.config`: the protocol's constants and :class:`~.config.BenchmarkConfig`;
- :mod:`.store`: the CSV (columns, append under a lock, remove);
- :mod:`.episodes`: a policy's rows on test episodes, validation costs, the optimum's rows;
- :mod:`.tuning`: SDRE's alpha, the PD law's gains and MPC's horizon chosen on validation episodes;
- :mod:`.runs`: the sweep's runs (a run's acting policy), the validation picks, shipping them;
- :mod:`.evaluate`: the driver (:func:`~.evaluate.evaluate`);
- :mod:`.report`: the report's data (tables as rows and numbers) and the README's headline;
- :mod:`.cli`, ``__main__``: ``python -m agents.benchmark ...``.
"""
