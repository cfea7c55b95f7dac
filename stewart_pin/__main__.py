"""``python -m stewart_pin``: the command line, the same as ``stewart-pin``."""

from stewart_pin.cli.main import main

if __name__ == "__main__":
    raise SystemExit(main())
