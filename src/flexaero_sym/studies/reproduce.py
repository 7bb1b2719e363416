"""The paper's studies (docs/theory/model.md §6): figures 6–11, their data, a report and a summary.

Every summary value is located by a batched scan that brackets it, then refined by
``scipy.optimize.brentq`` (a sign change) or ``minimize_scalar`` (a minimum of the
controllability measure); nothing is read off a plotting grid.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis import controllability
from ..config.configuration import Config
from ..model.models import model_for
from .common import base_config
from ..sweeps.store import save_dataset

ROOT_TOL = 1e-10


@dataclass(frozen=True)
class Resolution:
    """Grid sizes of the figures (``flexaero reproduce --resolution``)."""

    angles: int = 179  # Figs 6–8: neutral angle from 1° to 179° (0° and 180° are edge-on)
    areas: int = 150  # Figs 6–8: hub area, geometric from 0.1 to 300 m²
    stiffness: int = 801  # Fig 9
    hinge: int = 201  # Figs 10–11: hinge x
    aero_center: int = 201  # Figs 10–11: aero-centre x

    def scaled(self, factor: float) -> "Resolution":
        """Every grid size multiplied by ``factor`` (at least 5 points per grid).

        Parameters
        ----------
        factor : float
            Multiplier of every grid size (> 0).
        """
        return Resolution(*(max(5, int(round(v * factor))) for v in
                            (self.angles, self.areas, self.stiffness, self.hinge, self.aero_center)))


def _linearize(cfg: Config, backend: str):
    return model_for(cfg, backend).linearize(cfg)


def _scalar(fun):
    return lambda x: float(fun(np.float64(x)))


def _first_sign_change(fun, scan: np.ndarray, want: str) -> float:
    """Refine the first sign change of ``fun`` (batched over ``scan``) with brentq.

    ``want`` is ``"up"`` (− to +) or ``"down"`` (+ to −).
    """
    from scipy.optimize import brentq
    values = fun(scan)
    s = np.sign(values)
    steps = np.flatnonzero((s[:-1] < 0) & (s[1:] > 0)) if want == "up" else \
        np.flatnonzero((s[:-1] > 0) & (s[1:] < 0))
    if steps.size == 0:
        raise RuntimeError(f"no sign change ({want}) in [{scan[0]}, {scan[-1]}]")
    i = steps[0]
    return brentq(_scalar(fun), scan[i], scan[i + 1], xtol=ROOT_TOL, rtol=4 * np.finfo(float).eps)


def _log10_doc(cfg: Config, backend: str) -> np.ndarray:
    lin = _linearize(cfg, backend)
    return controllability.log10_degree_of_controllability(lin.A, lin.B)


def k2_uncontrollable(base: Config, area_2: float, bracket=(3.0, 4.5), backend=None) -> float:
    """Spring constant k_2 of boom 2 where the paper's DoC measure vanishes (its minimum).

    Parameters
    ----------
    base : Config
        The two-boom study configuration.
    area_2 : float
        Area of boom 2, m².
    bracket : tuple of float
        Stiffness interval known to contain the minimum, N m/rad.
    backend : {'c', 'numpy'} or None
        Kernel backend (None: the default backend).
    """
    from scipy.optimize import minimize_scalar
    cfg = base.with_values({"booms[1].area": area_2})

    def measure(k):
        return _log10_doc(cfg.with_values({"booms[1].stiffness": k}), backend)

    scan = np.linspace(*bracket, 151)
    i = int(np.argmin(measure(scan)))
    lo, hi = scan[max(i - 1, 0)], scan[min(i + 1, scan.size - 1)]
    result = minimize_scalar(_scalar(measure), bounds=(lo, hi), method="bounded", options={"xatol": ROOT_TOL})
    return float(result.x)


def summary(backend: str | None = None, gas_surface: str = "paper") -> dict:
    """The six summary values of the paper's studies (see the README for definitions).

    Parameters
    ----------
    backend : {'c', 'numpy'} or None
        Kernel backend (None: the default backend).
    gas_surface : str
        Gas-surface model of the booms (``flexaero_sym.gas_surface.GAS_SURFACE_MODELS``).
    """
    two = base_config("paper_2boom", gas_surface)
    four = base_config("paper_4boom", gas_surface)
    areas = np.geomspace(0.1, 300.0, 400)

    def deflection_boom_1(area):
        lin = _linearize(two.with_values({"body.area": area}), backend)
        return lin.static_deflection(degrees=True)[..., 1]

    centred = four.with_values({"body.aero_center[0]": 0.0, "body.aero_center[1]": 0.0,
                                "boom_defaults.hinge[1]": 0.0})

    def max_real_hinge(x):
        return _linearize(centred.with_values({"boom_defaults.hinge[0]": x}), backend).max_real_eigenvalue()

    def max_real_aero_center(x):
        return _linearize(four.with_values({"body.aero_center[0]": x}), backend).max_real_eigenvalue()

    # Stable for hinges far enough back: max Re λ goes from − (x very negative) to + (x → 0).
    hinge_x = _first_sign_change(max_real_hinge, np.linspace(-6.0, 0.0, 241), "up")
    return {
        "k2_uncontrollable_S2_0p3": k2_uncontrollable(two, 0.3, backend=backend),
        "k2_uncontrollable_S2_0p2": k2_uncontrollable(two, 0.2, backend=backend),
        "deflection_sign_change_hub_area_at_135deg": _first_sign_change(deflection_boom_1, areas, "down"),
        "min_hinge_offset_behind_cm_for_xac_0": -hinge_x,
        "max_aero_center_ahead_with_hinge_at_nominal":
            _first_sign_change(max_real_aero_center, np.linspace(-1.0, 1.0, 201), "up"),
        "buckling_onset_hub_area_at_165deg": buckling_onset(gas_surface, backend),
    }


def buckling_onset(gas_surface: str = "paper", backend: str | None = None) -> float:
    """Smallest hub area S_b with max Re λ > 0 for booms at ±165° (root finding).

    Parameters
    ----------
    gas_surface : str
        Gas-surface model of the booms (``flexaero_sym.gas_surface.GAS_SURFACE_MODELS``).
    backend : {'c', 'numpy'} or None
        Kernel backend (None: the default backend).
    """
    steep = base_config("paper_2boom", gas_surface).with_values({"pair.neutral_angle": 165.0})

    def max_real(area):
        return _linearize(steep.with_values({"body.area": area}), backend).max_real_eigenvalue()

    return _first_sign_change(max_real, np.geomspace(0.1, 300.0, 400), "up")


def reproduce(out_dir="results", backend: str | None = None, resolution: Resolution | None = None,
              progress: bool = True, gas_surface: str = "paper", control: bool = False) -> dict:
    """Run the paper's studies and write figures, data, ``report.md`` and ``summary.json``.

    Parameters
    ----------
    out_dir : path
        Output folder (created).
    backend : {"c", "numpy"}, optional
        Kernel backend (default: C where a compiler exists, else NumPy; see
        :func:`flexaero_sym.model.kernels.default_backend`).
    resolution : Resolution, optional
        Grid sizes; the default is the documented default resolution.
    progress : bool
        Print one line per study.
    gas_surface : {"paper", "sentman", "schaaf_chambre"}
        Gas-surface model of the studies (inputs: ``studies.GAS_SURFACE_INPUTS``); the
        comparison figure always shows all three.
    control : bool
        Also the closed-loop section (:func:`flexaero_sym.studies.control.closed_loop_section`):
        the Fig 7 map with one nominal LQR, the Fig 9 uncontrollable mode under feedback and
        the pass with and without control; ``summary.json`` gains ``closed_loop``.

    Returns
    -------
    dict
        The summary values.

    Examples
    --------
    >>> from flexaero_sym.studies.reproduce import reproduce
    >>> values = reproduce("results")  # doctest: +SKIP
    """
    from .. import plots
    from . import paper as studies  # plots imports matplotlib: only when figures are made

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    resolution = resolution or Resolution()
    t0 = time.perf_counter()
    timings = {}

    def log(message):
        if progress:
            print(f"[{time.perf_counter() - t0:6.1f} s] {message}", flush=True)

    datasets = {}
    for name, study in studies.STUDIES.items():
        t = time.perf_counter()
        datasets[name] = study(resolution, backend, gas_surface)
        save_dataset(datasets[name], out / f"{name}.nc")
        timings[name] = time.perf_counter() - t
        log(f"{name}: {datasets[name].attrs.get('title', '')} ({timings[name]:.1f} s)")
    t = time.perf_counter()
    values = summary(backend, gas_surface)
    timings["summary"] = time.perf_counter() - t
    (out / "summary.json").write_text(json.dumps(values, indent=2) + "\n")
    log("summary.json: " + ", ".join(f"{k}={v:.6g}" for k, v in values.items()))
    t = time.perf_counter()
    boundaries = studies.exact_boundaries(backend, gas_surface)
    for name, boundary in boundaries.items():
        boundary.save(out / f"{name}_boundary.csv")
    timings["boundaries"] = time.perf_counter() - t
    log(f"exact boundaries of Figs 7, 8, 10, 11: {sum(b.evaluations for b in boundaries.values())} evaluations "
        f"({timings['boundaries']:.1f} s)")
    figures = plots.paper_figures(datasets, out, values, boundaries)
    log(f"figures: {', '.join(p.name for p in figures)}")
    findings = studies.findings(datasets, values)
    onsets = {name: buckling_onset(name, backend) for name in studies.GAS_SURFACE_INPUTS}
    sections = [("Gas-surface models", studies.gas_surface_paragraph(datasets["gas_surface_comparison"], onsets)),
                ("Exact stability boundaries", studies.boundary_paragraph(boundaries, datasets))]
    if control:
        from .control import closed_loop_section

        t = time.perf_counter()
        closed, text, control_figures = closed_loop_section(datasets, values, out, backend, gas_surface)
        timings["closed_loop"] = time.perf_counter() - t
        sections.append(("Closed loop (reproduce --control)", text))
        figures = figures + control_figures
        (out / "summary.json").write_text(json.dumps({**values, "closed_loop": closed}, indent=2) + "\n")
        log(f"closed loop: {', '.join(p.name for p in control_figures)} ({timings['closed_loop']:.1f} s)")
    (out / "report.md").write_text(studies.report(datasets, values, findings, resolution, timings, figures,
                                                  sections, gas_surface))
    log(f"report.md ({sum(f['agrees'] for f in findings)}/{len(findings)} findings agree with the paper); "
        f"total {time.perf_counter() - t0:.1f} s")
    return values
