"""The exceptions of flexaero-sym, all under one base, :class:`FlexaeroError`.

Every domain error also subclasses the builtin it always was (``ValueError`` for bad
input, ``LookupError`` for a missing model, ``RuntimeError`` for a failed computation), so
``except ValueError`` keeps working. The command line turns exactly these (and file
errors) into one-line messages; anything else is a bug and shows its traceback.

Examples
--------
>>> import flexaero_sym as fx
>>> try:
...     fx.default_config().with_values({"body.mass": -1.0})
... except fx.FlexaeroError as err:
...     print(type(err).__name__, isinstance(err, ValueError))
ConfigError True
"""

from __future__ import annotations

__all__ = [
    "BackendUnavailableError",
    "CommandError",
    "ConfigError",
    "ConfigFileNotFoundError",
    "ControllerError",
    "EdgeOnError",
    "ExecutorError",
    "FlexaeroError",
    "GenerationUnavailableError",
    "InvalidInputError",
    "ModelNotFoundError",
    "OptionalDependencyError",
    "SimulationError",
    "SweepError",
    "SweepStoreError",
    "TrimError",
]


class FlexaeroError(Exception):
    """Base of every error flexaero-sym raises on purpose."""


class ConfigError(FlexaeroError, ValueError):
    """An invalid configuration (or configuration path).

    Parameters
    ----------
    message : str
        Human-readable description; starts with the offending key (and, for boom keys,
        the 1-based boom number), e.g. ``"booms[1].stiffness (boom 2): must be >= 0,
        got -1.0"``.
    key : str or None, optional
        The offending dotted key, e.g. ``"booms[1].stiffness"``, ``"atmosphere.density"``,
        ``"body.aero_center"``, ``"gas_surface.model"``.  ``None`` for problems with the
        file as a whole (missing file, TOML syntax error).

    Attributes
    ----------
    key : str or None
        See above.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> try:
    ...     fx.default_config().with_values({"booms[1].stiffness": -1.0})
    ... except fx.ConfigError as err:
    ...     print(err.key)
    ...     print(err)
    booms[1].stiffness
    booms[1].stiffness (boom 2): must be >= 0, got -1.0
    """

    def __init__(self, message: str, key: str | None = None):
        super().__init__(message)
        self.key = key

    def __reduce__(self):  # keep ``key`` through pickling (process-pool sweeps)
        return (type(self), (str(self), self.key))


class ConfigFileNotFoundError(ConfigError, FileNotFoundError):
    """A configuration file that neither exists nor names a shipped configuration.

    Both a :class:`ConfigError` and a :class:`FileNotFoundError`; its message lists the
    shipped configuration names.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> try:
    ...     fx.load_config("no_such_config.toml")
    ... except FileNotFoundError as err:
    ...     print(isinstance(err, fx.ConfigError), "paper_2boom" in str(err))
    True True
    """


class InvalidInputError(FlexaeroError, ValueError):
    """A function argument outside its domain (a configuration key raises :class:`ConfigError`)."""


class CommandError(InvalidInputError):
    """A bad command-line argument (``flexaero``): the message names the flag first."""


class ModelNotFoundError(FlexaeroError, LookupError):
    """No generated model for the requested boom count (and gas-surface model)."""


class BackendUnavailableError(FlexaeroError, RuntimeError):
    """The requested backend cannot be used here (unknown name, no C compiler, ...)."""


class OptionalDependencyError(FlexaeroError, ImportError):
    """A feature needs an optional extra that is not installed (the message says which)."""


class GenerationUnavailableError(OptionalDependencyError):
    """Generating a model needs the ``generate`` extra (SymPy and Jinja2)."""


class EdgeOnError(FlexaeroError, ValueError):
    """A boom is edge-on to the flow, where the aerodynamics is not differentiable."""


class SimulationError(FlexaeroError, RuntimeError):
    """The integrator failed (step size underflow, non-finite state, ...)."""


class SweepError(FlexaeroError, ValueError):
    """An invalid sweep request: a grid specification, measure, chunk size, horizon,
    executor argument or file type (the message names which)."""


class ExecutorError(FlexaeroError, RuntimeError):
    """A sweep's chunks could not be evaluated where asked (an unreachable dask scheduler,
    a worker with another generated model, a chunk never evaluated)."""


class SweepStoreError(FlexaeroError, ValueError):
    """An ``out=`` store that cannot be used for this sweep (another sweep's, unfinished, ...)."""


class TrimError(FlexaeroError, RuntimeError):
    """Newton's iteration for the trim did not converge (or met a singular Jacobian).

    Attributes
    ----------
    iterations : int or ndarray
        Newton steps taken (per point for a batch).
    residual : float or ndarray
        ``‖M⁻¹ f‖∞`` (rad/s²) at the last iterate (per point for a batch).
    index : tuple or None
        Batch index of the first point that failed (``None`` for one configuration).
    """

    def __init__(self, message, iterations=None, residual=None, index=None):
        super().__init__(message)
        self.iterations = iterations
        self.residual = residual
        self.index = index

    def __reduce__(self):
        return (type(self), (str(self), self.iterations, self.residual, self.index))


class ControllerError(InvalidInputError):
    """A bad design input or a controller that does not fit the model.

    Attributes
    ----------
    argument : str or None
        The offending argument (``"method"``, ``"q_diag"``, ``"r"``, ...).
    reason : str
        What is wrong with it: the message without its ``"<argument>: "`` prefix.
    not_input_of : str or None
        The design method the argument is not an input of (``"pd"`` for ``q_diag``), or
        ``None`` when the argument belongs to the method but its value is wrong.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> try:
    ...     fx.design_controller(fx.default_config(), method="hinf")
    ... except fx.ControllerError as err:
    ...     print(err.argument)
    method
    >>> try:
    ...     fx.design_controller(fx.default_config(), method="pd", r=1.0)
    ... except fx.ControllerError as err:
    ...     print(err.argument, err.not_input_of)
    r pd
    """

    def __init__(self, message: str, argument: str | None = None, *, not_input_of: str | None = None):
        super().__init__(message)
        self.argument = argument
        self.not_input_of = not_input_of
        prefix = f"{argument}: "
        self.reason = message[len(prefix):] if argument and message.startswith(prefix) else message

    def __reduce__(self):
        return (_rebuild_controller_error, (str(self), self.argument, self.not_input_of))


def _rebuild_controller_error(message, argument, not_input_of):
    return ControllerError(message, argument, not_input_of=not_input_of)
