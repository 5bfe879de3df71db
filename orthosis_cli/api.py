"""Load and save artefacts as typed objects: the Python API behind ``orthosis_cli.load``."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from orthosis_cli import artefacts, config
from orthosis_cli.errors import ArtefactError
from orthosis_cli.model import Model, ModelParams

MODEL_KIND = "orthosis/model"


def read_model_params(path: str | Path, overrides: Sequence[str] = ()) -> ModelParams:
    """Model parameters from a model YAML (hand-written or written by ``assemble``) or HDF5."""
    p = Path(path)
    data = artefacts.read_body(p, MODEL_KIND, "model_yaml")
    config.check_override_keys(ModelParams, overrides, "--model-set")
    data = config.apply_overrides(data, overrides, str(p))
    return config.from_mapping(ModelParams, data, str(p))


def load_model(path: str | Path, overrides: Sequence[str] = ()) -> Model:
    """A :class:`~orthosis_cli.model.Model` from a model artefact."""
    from orthosis_cli.errors import ModelError

    params = read_model_params(path, overrides)
    try:
        return Model(params)
    except ModelError as exc:
        raise ModelError(f"{path}: {exc}") from None


def save_model(model: Model, path: str | Path, prov: artefacts.Provenance, overwrite: bool = False) -> Path:
    """Write a model as YAML (hand-editable) or HDF5, by the suffix of ``path``."""
    p = Path(path)
    body = config.to_mapping(model.params)
    if artefacts.has_hdf5_suffix(p):
        import numpy as np

        with artefacts.write_h5(p, prov, overwrite) as fh:
            fh["model_yaml"] = model.to_yaml()
            fh["phi"] = model.phi_full
            fh["phi"].attrs["names"] = ",".join(PHI_NAMES)
            se = model.params.standard_errors
            if se is not None and se.phi is not None:
                fh["phi_std"] = np.asarray(se.phi)
        return p
    return artefacts.write_yaml_artefact(p, prov, body, overwrite)


PHI_NAMES = tuple(f"phi{i}" for i in range(1, 15))

_LOADERS: dict[str, Callable[[Path], Any]] = {}


def register(kind: str) -> Callable[[Callable[[Path], Any]], Callable[[Path], Any]]:
    """Register the loader that :func:`load` uses for one artefact kind."""

    def deco(fn: Callable[[Path], Any]) -> Callable[[Path], Any]:
        _LOADERS[kind] = fn
        return fn

    return deco


register(MODEL_KIND)(load_model)


def _import_loaders() -> None:
    # modules that register loaders for their own kinds
    import importlib

    for mod in ("orthosis_cli.control.controllers", "orthosis_cli.sim.simulate", "orthosis_cli.sim.viability"):
        importlib.import_module(mod)


def load(path: str | Path) -> Any:
    """The typed object for any artefact, chosen by its ``kind``."""
    p = Path(path)
    _import_loaders()
    kind = artefacts.artefact_kind(p)
    if kind is None:
        raise ArtefactError(f"{p}: has no 'kind'; load it with a specific loader (e.g. load_model)")
    loader = _LOADERS.get(kind)
    if loader is None:
        return artefacts.describe(p)
    return loader(p)
