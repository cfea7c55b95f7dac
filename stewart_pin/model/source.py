"""Where a study's manipulator comes from: the paper's, a URDF, or a set of parameters.

A :class:`PlantSource` is what a study file's ``[plant]`` section says (``docs/study-files.md``):

* nothing (:data:`PAPER`): the committed ``urdf/stewart.urdf``, the paper's manipulator;
* ``urdf`` (and ``sidecar``, default ``NAME.closures.yaml`` beside the URDF): a URDF in the
  project's own convention (what :func:`stewart_pin.model.geometry.write_description`
  writes: the zero configuration is the assembled pose);
* :class:`~stewart_pin.model.parameters.StewartParameters` keys: the URDF and sidecar are
  written from them (:func:`parameter_files`) to the temporary folder
  ``<tempdir>/stewart-pin-plants/<sha256 of the parameters>/`` and loaded from there, so
  that every process of a run (the Monte Carlo workers) loads the same files.

``home`` (either route) is the tip pose the study's defaults follow: the desired pose
``x0`` of Eq. 4, the environment's ``location`` and the task's ``start``; by default the
tip pose at the zero configuration (:func:`home_pose`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from stewart_pin.errors import ModelError, StewartPinError
from stewart_pin.model import loading
from stewart_pin.model.geometry import parameters_json, sidecar_path_for, write_description
from stewart_pin.model.kinematics import Kinematics
from stewart_pin.model.loading import CLOSURE_TOLERANCE, StewartModel, closure_residuals
from stewart_pin.model.parameters import ACTUAL, StewartParameters

PLANT_FOLDER = "stewart-pin-plants"
"""The folder under :func:`tempfile.gettempdir` where parameter plants are written."""


def sha256_of(path: Path) -> str:
    """The sha256 of a file's bytes (hex)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def parameter_files(p: StewartParameters) -> tuple[Path, Path]:
    """The URDF and sidecar written from ``p``: ``<tempdir>/stewart-pin-plants/<sha>/plant.urdf``.

    ``<sha>`` is the sha256 of ``p`` as JSON (its first 16 hex digits); the files are written
    once (into a fresh folder renamed into place, so that concurrent writers do not see a
    half-written file) and reused afterwards.
    """
    digest = hashlib.sha256(parameters_json(p).encode()).hexdigest()[:16]
    root = Path(tempfile.gettempdir()) / PLANT_FOLDER
    folder = root / digest
    urdf = folder / "plant.urdf"
    if not urdf.is_file():
        root.mkdir(parents=True, exist_ok=True)
        fresh = Path(tempfile.mkdtemp(dir=root, prefix=f".{digest}-"))
        write_description(p, fresh / "plant.urdf")
        try:
            os.rename(fresh, folder)
        except OSError:  # another process wrote it first: theirs are the same bytes
            for f in fresh.iterdir():
                f.unlink()
            fresh.rmdir()
    return urdf, sidecar_path_for(urdf)


def home_pose(sm: StewartModel) -> np.ndarray:
    """The model's home ``[x, y, z, rx, ry, rz]``: ``sm.home``, else the tip frame's position
    at the zero configuration with zero rotation (rotations are relative to that orientation)."""
    if sm.home is not None:
        return np.array(sm.home, float)
    data = sm.model.createData()
    pin.framesForwardKinematics(sm.model, data, pin.neutral(sm.model))
    return np.r_[data.oMf[sm.tip_frame].translation, 0.0, 0.0, 0.0]


def check_home(sm: StewartModel) -> None:
    """Raise :class:`ModelError` unless the model's home is within reach (every leg within its
    stroke and universal-joint limits) and the closures close there."""
    try:
        q = Kinematics(sm).inverse(home_pose(sm), check=True).q
    except StewartPinError as err:
        raise ModelError(f"{sm.urdf_path}: the home pose is out of reach ({err})") from None
    gaps = closure_residuals(sm, q)
    worst = int(np.argmax(gaps))
    if gaps[worst] > CLOSURE_TOLERANCE:
        raise ModelError(f"{sm.urdf_path}: closure {sm.closure_names[worst]} does not close at "
                         f"the home pose (gap {gaps[worst]:.3e} m)")


def load_model(urdf_path: str | Path | None = None, sidecar_path: str | Path | None = None,
               parameters: StewartParameters | None = None, home=None) -> StewartModel:
    """:func:`stewart_pin.model.loading.load_model` (a URDF of any 6-UPS convention), then
    :func:`check_home`: the model a study runs on (``stewart_pin.load_model``).

    Parameters
    ----------
    urdf_path, sidecar_path : path, optional
        The URDF (default: the shipped ``urdf/stewart.urdf``) and its closure sidecar
        (default: ``NAME.closures.yaml`` beside it).
    parameters : StewartParameters, optional
        Applied to the loaded model (:func:`stewart_pin.model.loading.apply_parameters`).
    home : six numbers, optional
        The tip pose ``[x, y, z, rx, ry, rz]`` (m, rad) the defaults follow; required when
        the closures do not close at the zero configuration.
    """
    sm = loading.load_model(urdf_path, sidecar_path, parameters, home=home)
    check_home(sm)
    return sm


@dataclass(frozen=True)
class PlantSource:
    """A study's manipulator: a URDF (and sidecar), or parameters, or neither (the paper's).

    ``changes``: the parameter keys the study gives (every other key is the paper's
    default), for the record; ``parameters`` is ``ACTUAL`` with them.
    """

    urdf: Path | None = None
    sidecar: Path | None = None
    parameters: StewartParameters | None = None
    changes: dict = dataclasses.field(default_factory=dict, compare=False)
    home: tuple | None = None

    @property
    def is_paper(self) -> bool:
        """True for the paper's manipulator (no URDF, no parameters other than ``ACTUAL``'s, no home)."""
        return self.urdf is None and self.home is None and self.parameters in (None, ACTUAL)

    def files(self) -> tuple[Path | None, Path | None]:
        """The URDF and sidecar to load (None, None: the committed ones)."""
        if self.parameters is not None:
            return parameter_files(self.parameters)
        if self.urdf is None:
            return None, None
        return self.urdf, self.sidecar if self.sidecar is not None else sidecar_path_for(self.urdf)

    def load(self) -> StewartModel:
        """The loaded model, with ``home`` when given, checked at its home (:func:`load_model`)."""
        urdf, sidecar = self.files()
        return load_model(urdf, sidecar, home=self.home)

    def record(self) -> dict:
        """As ``study.json`` and a Monte Carlo manifest record it: the files and their
        sha256, the parameters the study gives, and the home (None: the zero configuration's)."""
        urdf, sidecar = self.files()
        out: dict = {}
        if self.parameters is not None:
            out["parameters"] = {k: (_lists(v) if isinstance(v, tuple) else v)
                                 for k, v in self.changes.items()}
        if urdf is not None and sidecar is not None:
            out.update(urdf=str(urdf), urdf_sha256=sha256_of(urdf),
                       sidecar=str(sidecar), sidecar_sha256=sha256_of(sidecar))
        out["home"] = None if self.home is None else [float(v) for v in self.home]
        return out


def _lists(value):
    return [_lists(v) for v in value] if isinstance(value, tuple) else value


PAPER = PlantSource()
"""The paper's manipulator (no ``[plant]`` section)."""


def is_paper_model(sm: StewartModel) -> bool:
    """Whether ``sm`` is the paper's manipulator: made of ``ACTUAL``, at its own home."""
    return sm.parameters == ACTUAL and sm.home is None


def load_plant(what=None) -> StewartModel:
    """The model of a study's plant, of a :class:`PlantSource`, or of parameters.

    Parameters
    ----------
    what : Study, MonteCarloStudy, PlantSource, StewartParameters or None
        A loaded study (its ``plant``, the ``[plant]`` section), a plant source, or a
        parameter set (written to a URDF and sidecar by :func:`parameter_files` and loaded);
        None: the paper's manipulator. The model carries the parameters it is made of
        (``sm.parameters``) and its home (``sm.home``).
    """
    if what is None:
        return PAPER.load()
    if isinstance(what, StewartParameters):
        return PlantSource(parameters=what).load()
    if isinstance(what, PlantSource):
        return what.load()
    plant = getattr(what, "plant", None)
    if not isinstance(plant, PlantSource):
        raise ModelError(f"load_plant: expected a study, a PlantSource or StewartParameters, "
                         f"got {type(what).__name__}")
    return plant.load()
