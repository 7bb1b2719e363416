"""Run the generator (``derive/``) from the runtime, on request only.

The runtime never imports SymPy, except here, when a model is asked for that was not
shipped (or a user runs ``flexaero generate``). The generator is part of the distribution
(``flexaero_sym.derive``, mapped from the repository's top-level ``derive/``); in a bare
source checkout on ``PYTHONPATH`` it is the ``derive/`` folder beside ``src/``. It needs the
``generate`` extra: ``pip install 'flexaero-sym[generate]'`` (SymPy and Jinja2).

Generated models that were not shipped go to the user cache,
``$XDG_CACHE_HOME/flexaero-sym/models`` (default ``~/.cache/flexaero-sym/models``).
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
import time
from pathlib import Path

from .cache import cache_dir
from ..errors import GenerationUnavailableError
from ..validation import integer

__all__ = ["NO_GENERATE_VARIABLE", "cache_dir", "generate", "generate_on_first_use", "generator", "validate_boom_count"]

#: Set this environment variable (to anything but "" or "0") to turn off generating a
#: model that was not shipped on its first use.
NO_GENERATE_VARIABLE = "FLEXAERO_NO_GENERATE"
_SOURCE_ROOT = Path(__file__).resolve().parents[3]


def validate_boom_count(n_booms, name: str = "n_booms") -> int:
    """``n_booms`` as an int, or an :class:`InvalidInputError` naming ``name`` (bools are refused).

    Parameters
    ----------
    n_booms : int
        The boom count to check.
    name : str
        How the error names the value (``n_booms``, ``--booms``).

    Examples
    --------
    >>> validate_boom_count(2)
    2
    >>> validate_boom_count(0, "--booms")
    Traceback (most recent call last):
    ...
    flexaero_sym.errors.InvalidInputError: --booms must be an integer >= 1, got 0
    """
    return integer(n_booms, name)


def generator(module: str = "emit"):
    """A module of the generator: ``flexaero_sym.derive.<module>`` as installed, else
    ``derive.<module>`` of a bare source checkout.

    Parameters
    ----------
    module : str
        ``"emit"`` (the models; SymPy and Jinja2) or ``"eigen"`` (the batched eigen-solvers;
        Jinja2 only).
    """
    if importlib.util.find_spec("flexaero_sym.derive") is not None:
        name = f"flexaero_sym.derive.{module}"
    elif (_SOURCE_ROOT / "derive" / f"{module}.py").is_file():
        if str(_SOURCE_ROOT) not in sys.path:
            sys.path.insert(0, str(_SOURCE_ROOT))
        name = f"derive.{module}"
    else:
        raise GenerationUnavailableError(
            f"the generator (flexaero_sym.derive) is missing from this installation ({_SOURCE_ROOT}); "
            "reinstall flexaero-sym")
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        raise GenerationUnavailableError(
            f"generating a model needs SymPy and Jinja2 ({exc}): pip install 'flexaero-sym[generate]'") from exc


def generate(n_booms: int, out_dir: str | Path | None = None, gas_surface: str = "paper",
             sensitivities: bool | None = None, spatial: bool = False) -> dict:
    """Derive and emit the model for ``n_booms`` booms.

    Parameters
    ----------
    n_booms : int
        Number of booms, >= 1.
    out_dir : path, optional
        Folder that receives ``booms_N[_model]/`` (``spatial_booms_N[_model]/``); default: the
        user cache, where :func:`flexaero_sym.load_model` finds it.
    gas_surface : {"paper", "sentman", "schaaf_chambre"}
        Gas-surface model of the boom plates.
    sensitivities : bool, optional
        Emit the ∂/∂p kernels behind :mod:`flexaero_sym.analysis.sensitivity` (default: N <= 4 for the
        planar model, never for the spatial one).
    spatial : bool
        The 3-D model of docs/theory/spatial.md (three wheels, two-axis hinges) instead of the planar one.

    Returns
    -------
    dict
        Seconds to derive and emit, op counts and the folder written.

    Raises
    ------
    GenerationUnavailableError
        Without the ``generate`` extra (SymPy, Jinja2).

    Examples
    --------
    >>> from flexaero_sym.model.generation import generate
    >>> report = generate(1, out_dir="/tmp/flexaero-doctest")  # doctest: +SKIP
    """
    n_booms = validate_boom_count(n_booms, "--booms")
    emit = generator()
    target = Path(out_dir) if out_dir is not None else cache_dir() / "models"
    return emit.generate(n_booms, target, gas_surface, sensitivities, kind="spatial" if spatial else "planar")


def generate_on_first_use(n_booms: int, gas_surface: str, why: str, kind: str = "planar") -> Path | None:
    """Generate a model that was not shipped into the user cache, with a one-line notice.

    Returns the new model folder, or ``None`` when the user turned this off with the
    environment variable :data:`NO_GENERATE_VARIABLE`.

    Parameters
    ----------
    n_booms : int
        Boom count.
    gas_surface : str
        Gas-surface model of the booms (``flexaero_sym.gas_surface.GAS_SURFACE_MODELS``).
    why : str
        What asked for the model (named in the notice).
    kind : {"planar", "spatial"}
        The model's kind.
    """
    if os.environ.get(NO_GENERATE_VARIABLE, "") not in ("", "0"):
        return None
    what = ("" if kind == "planar" else f"the {kind} model, ") + f"{n_booms} boom(s)" \
        + ("" if gas_surface == "paper" else f", gas-surface model {gas_surface!r}")
    target = cache_dir() / "models"
    print(f"flexaero-sym: {why}; generating the model for {what} into {target} "
          f"(once; {NO_GENERATE_VARIABLE}=1 turns this off) ...", end="", file=sys.stderr, flush=True)
    start = time.perf_counter()
    try:
        report = generate(n_booms, target, gas_surface, spatial=kind == "spatial")
    except BaseException:
        print(" failed", file=sys.stderr)
        raise
    print(f" done in {time.perf_counter() - start:.1f} s", file=sys.stderr)
    return Path(report["path"])
