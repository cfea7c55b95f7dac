r"""Monte Carlo parameter-error studies: many trials of wrong estimates, every law, stored safely.

The paper shows one set of wrong estimates (Table 1); a Monte Carlo study draws thousands
of plausible ones and runs every law of the study with each, so that one sees how each law
behaves over the distribution of modelling errors. :func:`load_montecarlo` reads a study
file, :func:`run_montecarlo` runs it (local worker processes or a Dask cluster) into an
output folder, chunk by chunk, and (re)builds the tables and figures from the chunks.

Study file
----------
A TOML file with the closed-loop sections of a normal study (read, validated and
defaulted by :mod:`stewart_pin.studies.reader` exactly as there, with the few differences
the reference lists), no ``[estimates]`` nor ``[[case]]`` (the estimates are drawn, the
cases are the laws), plus ``[montecarlo]`` (``trials``, ``seed``, ``laws``, ``chunk_size``,
``check_every``) and one ``[montecarlo.errors.NAME]`` table per uncertain parameter. Every
key, its type, unit, default and range, every error parameter and distribution, is in the
format's one reference, ``docs/study-files.md`` ("Monte Carlo studies"), which
``tests/test_docs.py`` holds to this parser (keys and defaults).

Any mistake -- an unknown key, a wrong type, a distribution that can make a mass or an
inertia non-positive or a noise level negative, a study above a size limit of
:mod:`stewart_pin.studies.limits` (``docs/limits.md``) -- is one
:class:`~stewart_pin.errors.StudyError` line naming the file and the key, before any trial
runs, e.g. ``studies/x.toml: [montecarlo.errors.platform_mass] low must be > -1 (a mass
cannot be non-positive), got -1.5``.

Trials and their streams
------------------------
Trial ``i`` (``0 <= i < trials``) draws everything from its own stream
``numpy.random.SeedSequence(seed, spawn_key=(i,))`` -- identical to the ``i``-th child of
``SeedSequence(seed).spawn(trials)`` -- so a trial's draws depend only on the master seed
and ``i``: not on the number of workers, the order of completion, nor on how many trials
the study has. That stream is split again (``spawn``) into one child per entry of
:data:`ERROR_NAMES` (in that order, whether the parameter is drawn or not: adding an
error to a file leaves the draws of the others unchanged) and one child whose first
32-bit word is the trial's noise seed (column ``seed``, the ``[sensing]`` seed of every
law of the trial): child 14, after the first 14 parameters; the parameters added to the
registry later (``leg_length_offsets``) take children 15 on, so that existing studies
draw exactly what they drew before (:func:`~stewart_pin.montecarlo.streams.stream_index`).
The estimates are :data:`~stewart_pin.model.parameters.ACTUAL` with the drawn errors applied;
the plant always has the actual parameters.

Every law of ``laws`` then runs with those estimates (a :class:`~stewart_pin.simulation.case.Case`
per law, ``params_name = f"trial{i}"``), is reduced to the metrics of
:func:`~stewart_pin.analysis.metrics.case_metrics` and gets the linear stability verdict of
``stewart_pin.analysis.linear_fast.fast_linear_verdict`` (``stewart_pin.analysis.stability.linear_verdict``
assembled with numpy alone: the same verdicts and poles to rounding). Every
``check_every``-th trial (``i % check_every == 0``, by trial number: the same trials
whatever the workers and chunks; ``0``: none) also gets python-control's verdict, and
column ``verdict_check`` says how the two compare
(:func:`stewart_pin.analysis.linear_fast.check_verdict`): ``agree``, ``disagree`` (one says
stable, the other not) or ``failed`` (python-control's raised); it is empty in the rows not
checked. A run whose table holds a ``disagree`` or ``failed`` prints one warning line on
stderr with their count. The RMS force difference is taken against the
*reference*: Eq. 9 with the exact parameters and no noise, under the study's settings,
simulated once per run by the main process. A law that diverges, raises, or whose verdict
fails is a row with its status and reason; the study goes on. ``status`` is that of
:func:`~stewart_pin.simulation.case.run_case` (``ok``, ``diverged``, ``out_of_reach``, ...),
``error`` when the run raised (the reason names the exception), or ``verdict_failed``
when the run ended ok but the linear verdict raised (the metrics are kept, the verdict
columns are empty); the runs that *ended ok* are those with ``ok`` or
``verdict_failed`` (:data:`RUN_OK`).

Output folder
-------------
``manifest.json``
    what made the folder (format :data:`FORMAT`): the sha256 of the study file's bytes,
    the trial count asked for (``trials``; ``trials_override`` is the ``--trials`` value,
    if any), the master seed, the laws, the resolved settings, and ``model``: the URDF and
    closure sidecar the trials ran on, with their sha256; for a study naming a law of one's
    own (:mod:`stewart_pin.control.plugin`), ``plugins``: each such law's file, class and
    sha256 (``--resume`` refuses a changed file).
``chunks/chunk-NNNNN.parquet``
    finished trials, every row of a trial in one chunk, written atomically (temporary
    file + ``os.replace``) when ``chunk_size`` trials are done or :data:`FLUSH_SECONDS`
    after the last chunk, so a killed run loses only the trials in flight. Each row also
    holds ``Fe_z_series``: the contact force ``Fe_z`` every :data:`SERIES_STEP_S` (at least
    every control sample) from ``t = 0``, for the force envelope.
``chunks/chunk-NNNNN.parquet.sha256``
    the sha256 of the chunk's bytes (``sha256sum -c`` reads it), written with the chunk.
    On ``--resume``, at the end of a run and whenever the tables are built, every chunk
    is checked: one that does not match (or has no checksum) is reported on one line of
    stderr, moved into ``chunks/set-aside/`` (renamed, never deleted) and its trials run
    again.
``.lock``
    a run holds an exclusive ``fcntl.flock`` lock on it: a second run on the same folder
    (two ``--resume`` at once) fails at once with a one-line error.
``trials.parquet``, ``trials.csv``
    one row per trial and law, sorted by trial then law (in the order eq9, eq10, eq13):
    :data:`TRIAL_COLUMNS` then the sampled values :func:`error_columns` (the relative
    errors ``err_platform_mass`` .. ``err_lower_leg_inertia``; the offsets in m,
    ``err_platform_com_x_m`` .. , ``err_upper_leg_com_m``, ``err_lower_leg_com_m``, the
    anchors flattened as ``err_base_anchor<k>_x_m`` .. and ``err_platform_anchor<k>_x_m``
    .., leg ``k = 1..6``; zero when exact), the noise levels used ``noise_l_m``,
    ``noise_ld_m_per_s``, ``noise_Fe_N`` (standard deviations; N m on the torques) and
    the leg-length offsets ``err_leg_offset<k>_m``.
``summary.csv``
    per law and metric of :data:`SUMMARY_METRICS`: ``n`` (finite values), ``mean``,
    ``std``, ``p5``, ``p50``, ``p95`` over the trials whose run ended ok
    (``max_real_pole_per_s``: over every trial with a verdict), with per law ``trials``,
    ``share_ok`` (status ``ok``), ``share_settled`` (both over all trials) and
    ``share_linear_stable`` (over the trials with a verdict).
``envelope.csv``
    per law and time ``t_s`` of the force series: ``n`` (trials whose run ended ok and
    reached ``t_s``), ``Fe_z_p5_N``, ``Fe_z_p50_N``, ``Fe_z_p95_N``: percentiles of ``Fe_z``
    over them.
``boxplots.png``, ``force_envelope.png``
    the main metrics per law as box plots; the contact-force envelope (p5-p95 band and
    median over time) per law, with the reference.

A trial has *settled* (column ``settled``) by the one rule of
:func:`stewart_pin.analysis.metrics.settling` (the contact force held within its 2 % band over the
last 20 % of the run and at least 0.1 s), and its linear loop is not unstable.
``wall_time_s`` is the only column that differs between two runs of the same study.

``run_montecarlo(..., resume=True)`` reads the chunks, skips the finished trials and runs
the others; it refuses a folder whose manifest has another study hash (the hash is of the
file's bytes; a ``--trials`` override is recorded apart, so it can change on resume: without
one, a resumed study keeps the trial count it was started with) or another model (sha256 of
its files). ``--resume --trials N`` with fewer trials than the folder already stores (a
stored trial numbered ``N`` or more) is refused with a one-line error: the tables would
silently leave stored trials out. Without ``resume``, a folder that already holds trials
is an error that suggests ``--resume``; a start that fails (a bad model, an unreachable
scheduler, Ctrl-C before the first chunk) removes the folder it created, and a folder
with a manifest but no chunk (a start killed early) does not block a new run.

Execution
---------
The trials are generated lazily and mapped over an executor that knows nothing of what a
trial is (:mod:`stewart_pin.montecarlo.executors`: ``executor.map(fn, items)`` yields
the results as they complete; at most two items per worker are in flight), so the memory
of a run does not grow with the number of trials. Local workers are ``spawn``-ed
processes (``concurrent.futures.ProcessPoolExecutor``) started with one BLAS thread each,
so a script that calls :func:`run_montecarlo` with more than one worker needs the usual
``if __name__ == "__main__":`` guard; the model is the caller's (``model=``, default the
shipped model, loaded once in the main process): each worker loads the same files, once,
after checking their sha256. Workers ignore Ctrl-C (the main process stops them and saves
what finished) and exit when the main process is killed. With ``scheduler``, the trial
function is scattered once to a Dask cluster and the trials are submitted as tasks
(``stewart_pin`` and the model files must be reachable on its workers; the trials are
CPU-bound Python, so give the Dask workers one thread each, e.g.
``OPENBLAS_NUM_THREADS=1 dask worker ADDRESS --nworkers N --nthreads 1``); a malformed
scheduler address is a one-line error before anything starts. After the first trials
the command prints its cost estimate (time per trial, estimated total).

Modules: :mod:`.registry` (the error parameters, the distributions), :mod:`.parsing`
(the study file), :mod:`.streams` (seed streams, the draws), :mod:`.trial` (one trial,
the row schema), :mod:`.store` (the folder: manifest, chunks, checksums, lock),
:mod:`.executors` (local processes, Dask), :mod:`.runner` (a run, the outputs),
:mod:`.summaries` (summary and envelope tables).
"""


from .error_parameters import (
                        COORDS,
                        DISTRIBUTIONS,
                        ERROR_NAMES,
                        ERROR_PARAMETERS,
                        Distribution,
                        ErrorParameter,
                        error_columns,
)
from .executors import (
                        DaskExecutor,
                        ProcessExecutor,
                        SerialExecutor,
                        check_scheduler_address,
                        dask_client,
                        default_workers,
)
from .parsing import (
                        DEFAULT_CHECK_EVERY,
                        DEFAULT_CHUNK_SIZE,
                        MC_STUDY_KEYS,
                        MONTECARLO_KEYS,
                        SECTIONS,
                        SERIES_STEP_S,
                        MonteCarloStudy,
                        load_montecarlo,
                        parse_montecarlo,
)
from .runner import FLUSH_SECONDS, MonteCarloRun, build_outputs, execute_trials, manifest, run_montecarlo
from .store import CHUNK_RE, FORMAT, Store
from .streams import TrialDraw, sample_trial, trial_seed_sequence
from .summaries import SUMMARY_METRICS, envelope_table, summary_table, summary_text
from .trial import (
                        RUN_OK,
                        SERIES_COLUMN,
                        TRIAL_COLUMNS,
                        VERDICT_CHECK,
                        ModelFiles,
                        TrialRunner,
                        compute_reference,
                        reference_case,
                        rows_frame,
                        run_trial,
                        trial_columns,
)

__all__ = [
    "CHUNK_RE", "COORDS", "DEFAULT_CHECK_EVERY", "DEFAULT_CHUNK_SIZE", "DISTRIBUTIONS", "ERROR_NAMES",
    "ERROR_PARAMETERS", "FLUSH_SECONDS", "FORMAT", "MC_STUDY_KEYS", "MONTECARLO_KEYS",
    "RUN_OK", "SECTIONS", "SERIES_COLUMN", "SERIES_STEP_S",
    "SUMMARY_METRICS", "TRIAL_COLUMNS", "VERDICT_CHECK", "DaskExecutor", "Distribution", "ErrorParameter",
    "ModelFiles", "MonteCarloRun", "MonteCarloStudy", "ProcessExecutor", "SerialExecutor",
    "Store", "TrialDraw", "TrialRunner", "build_outputs", "check_scheduler_address",
    "compute_reference", "dask_client", "default_workers", "envelope_table", "error_columns",
    "execute_trials",
    "load_montecarlo", "manifest", "parse_montecarlo", "reference_case", "rows_frame",
    "run_montecarlo", "run_trial", "sample_trial", "summary_table", "summary_text",
    "trial_columns", "trial_seed_sequence",
]
