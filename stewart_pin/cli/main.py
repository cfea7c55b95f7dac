"""The ``stewart-pin`` command line: one parser, one subcommand group per module.

Each group lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser(s) and sets ``func`` (a callable
taking the parsed arguments and returning an exit code) on every leaf command. To add a
group, write ``cli/NAME.py`` and add ``"NAME"`` to :data:`COMMAND_MODULES`.

Errors. Bad input (any :class:`~stewart_pin.errors.StewartPinError`, or an ``OSError`` on
a file) is reported as one line ``stewart-pin: error: <message>`` on stderr with exit
code 1 (a law of one's own that fails too, naming its file, class and the sample time);
argparse usage errors exit with code 2; no traceback is shown for bad input. A
study that ran to its end but some of whose cases failed exits with code 3; Ctrl-C, 130.

Subcommand modules import their heavy dependencies (Pinocchio, Matplotlib) inside their
handlers, so ``--help`` and ``--version`` stay fast.

Every command takes ``--no-plugins``: a study file naming a law of one's own
(:mod:`stewart_pin.control.plugin`) runs its code, and whoever runs study files they did not
write refuses that (as does ``STEWART_PIN_NO_PLUGINS=1``).
"""

from __future__ import annotations

import argparse
import gc
import importlib
import os
import sys

PROG = "stewart-pin"

COMMAND_MODULES: tuple[str, ...] = ("model", "simulate", "montecarlo", "stability", "robustness", "tune", "impedance",
                                   "studies")
"""Subcommand groups, each a module of this package with a ``register`` function."""

EXIT_OK = 0
EXIT_ERROR = 1
EXIT_USAGE = 2
EXIT_CASES_FAILED = 3
"""The run finished and wrote its outputs, but a case (not marked ``may_fail``) failed."""
EXIT_INTERRUPTED = 130


def _version() -> str:
    from stewart_pin import __version__

    return __version__


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every subcommand group of :data:`COMMAND_MODULES`."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Gough-Stewart platform simulator on a Pinocchio closed-chain model "
                    "(impedance control with a varying stiffness matrix).",
        epilog=f"Run '{PROG} COMMAND --help' for the options of a command.",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {_version()}")
    sub = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND",
                                required=True)
    package = __package__ or "stewart_pin.cli"
    for name in COMMAND_MODULES:
        importlib.import_module(f"{package}.{name}").register(sub)
    for leaf in _leaf_parsers(sub):
        leaf.add_argument("--no-plugins", action="store_true", help=NO_PLUGINS_HELP)
    return parser


NO_PLUGINS_HELP = ("refuse laws of one's own (a study's law = \"FILE.py:CLASS\", module:CLASS or an "
                   "installed plug-in): a study naming one runs its code, as make runs a Makefile's "
                   "commands; for study files you did not write (also: STEWART_PIN_NO_PLUGINS=1)")
"""The help of ``--no-plugins``, an option of every command."""


def _leaf_parsers(sub) -> list:
    """Every parser under the subparsers action ``sub`` that has no subcommands of its own."""
    out = []
    for p in dict.fromkeys(sub.choices.values()):
        nested = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
        out += _leaf_parsers(nested[0]) if nested else [p]
    return out


def error_message(err: BaseException) -> str:
    """The one-line message of an error (an ``OSError`` names its file)."""
    if isinstance(err, OSError) and err.strerror:
        where = err.filename if err.filename is not None else None
        message = f"{where}: {err.strerror}" if where is not None else err.strerror
    else:
        message = str(err) or type(err).__name__
    return " ".join(line.strip() for line in message.splitlines() if line.strip())


def report_error(err: BaseException) -> int:
    """Print ``stewart-pin: error: <message>`` on stderr; return exit code 1."""
    print(f"{PROG}: error: {error_message(err)}", file=sys.stderr)
    return EXIT_ERROR


SINGLE_THREAD_BLAS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""Set to 1 for the command's process unless the user set them (before numpy loads): the
matrices here are at most 30 x 30, where BLAS threads never help, and OpenBLAS's idle
threads keep spinning after a call and take the other core from the run's second thread
or from a Monte Carlo run in this process (``--workers 1``)."""


GC_THRESHOLDS = (10_000, 100, 10)
"""The garbage collector's thresholds in the command's process (``gc.set_threshold``;
Python's default: 700, 10, 10): allocations between two collections of the youngest
generation, and young collections between two of the middle one. A command imports some
10^5 objects that live as long as it does (numpy, pandas, SciPy, Matplotlib,
python-control), which the default thresholds traverse again and again, in full
collections several times during the imports alone (about 0.2 s of ``stewart-pin paper``);
with these a short command makes neither a full nor a middle collection."""


def main(argv: list[str] | None = None) -> int:
    """Run the command line on ``argv`` (default ``sys.argv[1:]``); return the exit code.

    As a command (numpy not loaded yet: not a test or a notebook calling it), the process is
    set up for it first (:data:`SINGLE_THREAD_BLAS`, :data:`GC_THRESHOLDS`), and at the end
    every object is frozen out of the garbage collector (``gc.freeze``): the process then
    exits without the collections Python's exit makes over them (~0.4 s after ``stewart-pin
    paper``, whose process holds some 10^5 objects).
    """
    command = "numpy" not in sys.modules  # a test calling main has numpy loaded
    if command:
        for name in SINGLE_THREAD_BLAS:
            os.environ.setdefault(name, "1")
        gc.set_threshold(*GC_THRESHOLDS)
    try:
        return _run(argv)
    finally:
        if command:
            gc.freeze()


def _run(argv: list[str] | None) -> int:
    """:func:`main`'s work: parse ``argv``, run the command, turn its errors into exit codes."""
    from stewart_pin.errors import StewartPinError

    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:  # --help, --version (0) or a usage error (2)
        return stop.code if isinstance(stop.code, int) else EXIT_USAGE
    refuse = bool(getattr(args, "no_plugins", False))
    if refuse or "stewart_pin.control.plugin" in sys.modules:  # for this command (main may run again)
        from stewart_pin.control.plugin import refuse_plugins

        refuse_plugins(refuse)
    try:
        code = args.func(args)
        sys.stdout.flush()
    except BrokenPipeError:  # output piped into a program that stopped reading
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_ERROR
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (StewartPinError, OSError) as err:
        return report_error(err)
    return EXIT_OK if code is None else int(code)


if __name__ == "__main__":
    sys.exit(main())
