"""The one base of simulation results: a time history that writes itself as CSV, as JSON
(``flexaero simulate --json``) and as a figure.

A result says what its columns, JSON fields and panels are (:meth:`~TimeHistoryResult.csv_columns`,
:meth:`~TimeHistoryResult.json_fields`, :meth:`~TimeHistoryResult.draw`); the base turns them into
a file, so the planar (:class:`flexaero_sym.SimulationResult`) and the spatial
(:class:`flexaero_sym.SpatialSimulationResult`) results write CSV, JSON and figures the same way.
"""

from __future__ import annotations

import numpy as np

__all__ = ["TimeHistoryResult"]


class TimeHistoryResult:
    """Base of the simulation results: CSV, JSON and figure from the subclass's columns and panels.

    Subclasses are frozen dataclasses with a time axis ``t`` and define :meth:`csv_columns`,
    :meth:`json_fields` and :meth:`draw` (and may set :attr:`figure_size`).

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> isinstance(fx.simulate(fx.default_config(), 1.0, t_eval=[0.0, 1.0]), TimeHistoryResult)
    True
    """

    #: Width and height of :meth:`plot`'s figure, inches.
    figure_size = (9, 7)

    def csv_columns(self) -> tuple[list[str], np.ndarray]:
        """Header and (T, columns) table of :meth:`write_csv` (defined by each result).

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> header, table = fx.simulate(fx.default_config(), 1.0, t_eval=[0.0, 1.0]).csv_columns()
        >>> header[0], table.shape[0]
        ('t_s', 2)
        """
        raise NotImplementedError

    def json_fields(self) -> dict:
        """The fields of :meth:`to_json` as arrays or numbers, by key (defined by each result).

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> "t" in fx.simulate(fx.default_config(), 1.0, t_eval=[0.0, 1.0]).json_fields()
        True
        """
        raise NotImplementedError

    def draw(self, fig) -> None:
        """Draw the result's panels on a matplotlib figure (defined by each result).

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            An empty figure of :attr:`figure_size`.
        """
        raise NotImplementedError

    def to_json(self) -> dict:
        """The ``flexaero simulate --json`` object: :meth:`json_fields` as plain lists and numbers.

        Returns
        -------
        dict

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> fx.simulate(fx.default_config(), 1.0, t_eval=[0.0, 1.0]).to_json()["t"]
        [0.0, 1.0]
        """
        return {key: np.asarray(value).tolist() for key, value in self.json_fields().items()}

    def write_csv(self, path) -> None:
        """Write one row per time sample with a header line (see :meth:`csv_columns`).

        Parameters
        ----------
        path : str or pathlib.Path
            Output CSV file, one row per time sample.
        """
        header, table = self.csv_columns()
        np.savetxt(path, table, delimiter=",", header=",".join(header), comments="", fmt="%.17g")

    def plot(self, path) -> None:
        """Save the figure of :meth:`draw`.

        Uses matplotlib's Agg canvas directly (imported here, not at package import; the
        pyplot state and the user's backend are left alone).

        Parameters
        ----------
        path : str or pathlib.Path
            Output file; the format follows the suffix (``.png``, ``.pdf``, ``.svg``).
        """
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        fig = Figure(figsize=self.figure_size, layout="constrained")
        FigureCanvasAgg(fig)
        self.draw(fig)
        fig.savefig(path, dpi=120)
