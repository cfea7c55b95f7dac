"""The ``stewart-pin`` command line (installed as :mod:`stewart_pin.cli`)."""
