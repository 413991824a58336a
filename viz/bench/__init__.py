"""``rayviz bench``: the batch traversal against reference and real ray engines.

- :mod:`~viz.bench.report`: the command and its report; :mod:`~viz.bench.options`: its options
- :mod:`~viz.bench.raybench`: the measurements; :mod:`~viz.bench.engines`: the other engines
"""
