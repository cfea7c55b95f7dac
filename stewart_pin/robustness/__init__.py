"""Where each law holds: the engine of ``stewart-pin robustness``.

:mod:`~stewart_pin.robustness.findings` runs closed-loop studies (the *conditions*), reads the
output folders of Monte Carlo studies, judges every law by stated rules and writes
``findings.md`` with its tables and figures. It sits after :mod:`~stewart_pin.montecarlo`,
whose outputs it reads, and before :mod:`~stewart_pin.cli`.
"""
