"""The checks of a simulation's inputs, shared by the planar, spatial, batched and closed-loop
runs: the initial state ``x0``, the output times ``t_eval`` and the wheel torque.

Each check names the offending argument (an :class:`~flexaero_sym.errors.InvalidInputError`),
so every simulation reports a bad input in the same words.

Examples
--------
>>> check_x0([0.1, 0.0], 2, ("theta_b", "theta_dot_b")).tolist()
[0.1, 0.0]
>>> u = torque_function(0.5)
>>> evaluate_torque(u, 0.0, None)
0.5
"""

from __future__ import annotations

import numbers

import numpy as np

from ..errors import InvalidInputError

__all__ = ["check_times", "check_x0", "evaluate_torque", "member_torques", "torque_function"]


def check_x0(x0, n_states: int, state_names, batch: bool = False) -> np.ndarray:
    """The initial state as ``n_states`` finite floats (zeros when ``None``).

    Parameters
    ----------
    x0 : array_like or None
        The initial state (rad and rad/s).
    n_states : int
        Its length, ``2 n_q``.
    state_names : sequence of str
        The model's state names, for the messages.
    batch : bool, optional
        Also take one initial state per member, shape ``(P, n_states)`` (a batched run).

    Returns
    -------
    numpy.ndarray
        Shape ``(n_states,)``, or ``(P, n_states)`` for a batch given so.

    Raises
    ------
    InvalidInputError
        Naming ``x0`` (and the entry and state that is not finite).

    Examples
    --------
    >>> check_x0(None, 2, ("theta_b", "theta_dot_b")).tolist()
    [0.0, 0.0]
    >>> check_x0([[0.0, 1.0], [0.0, float("nan")]], 2, ("theta_b", "theta_dot_b"), batch=True)
    Traceback (most recent call last):
    ...
    flexaero_sym.errors.InvalidInputError: x0[1, 1] (theta_dot_b) must be finite, got nan
    """
    if x0 is None:
        return np.zeros(n_states)
    names = ", ".join(state_names)
    try:
        x = np.array(x0, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(f"x0 must be {n_states} numbers ({names}), got {x0!r}") from None
    if x.shape[-1:] != (n_states,) or x.ndim not in ((1, 2) if batch else (1,)):
        shapes = f"shape ({n_states},) or (P, {n_states})" if batch else f"{n_states} entries"
        raise InvalidInputError(f"x0 must have {shapes} ({names}; rad and rad/s), got shape {x.shape}")
    if not np.isfinite(x).all():
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(x))[0])
        raise InvalidInputError(f"x0[{', '.join(map(str, bad))}] ({state_names[bad[-1]]}) must be finite, "
                                f"got {float(x[bad])!r}")
    return x


def check_times(t_eval, t_end: float, t_start: float = 0.0) -> np.ndarray | None:
    """The output times: a non-empty, non-decreasing 1-D array within ``[t_start, t_end]``.

    Parameters
    ----------
    t_eval : array_like or None
        The requested times (s); ``None`` is passed through (the caller's default).
    t_end : float
        The end of the run, s.
    t_start : float, optional
        Its start (a pass: the window's start), s.

    Returns
    -------
    numpy.ndarray or None

    Examples
    --------
    >>> check_times([0.0, 1.0], 2.0).tolist()
    [0.0, 1.0]
    """
    if t_eval is None:
        return None
    t = np.array(t_eval, dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise InvalidInputError(f"t_eval must be a non-empty 1-D sequence of times, got shape {t.shape}")
    if not np.isfinite(t).all():
        raise InvalidInputError("t_eval must contain finite times only")
    if t[0] < t_start or t[-1] > t_end or np.any(np.diff(t) < 0):
        raise InvalidInputError(f"t_eval must be non-decreasing times within [{t_start:g}, t_end={t_end:g}]")
    return t


def _describe(size: int) -> str:
    return "one finite number" if size == 1 else "three finite numbers (u_roll, u_pitch, u_yaw, N m)"


def torque_function(torque, size: int = 1):
    """The torque as ``None`` or a callable ``torque(t, x)``: a constant becomes one.

    Parameters
    ----------
    torque : None, number, array_like or callable
        ``None`` (no torque), a constant (a number; ``size`` numbers for the spatial model's
        three wheels) or ``torque(t, x) -> u``.
    size : int, optional
        Entries of ``u``: 1 (planar) or 3 (spatial).

    Returns
    -------
    callable or None

    Examples
    --------
    >>> torque_function([0.0, 1.0, 0.0], size=3)(0.0, None).tolist()
    [0.0, 1.0, 0.0]
    """
    if torque is None or callable(torque):
        return torque
    if size == 1:
        if isinstance(torque, numbers.Real) and not isinstance(torque, bool):
            if not np.isfinite(torque):
                raise InvalidInputError(f"torque must be finite, got {torque!r}")
            value = float(torque)
            return lambda t, x: value
        raise InvalidInputError(f"torque must be None, a number or a callable torque(t, x) -> u, got {torque!r}")
    value = np.asarray(torque, dtype=float) if not isinstance(torque, (str, bytes)) else None
    if value is None or value.shape != (size,) or not np.isfinite(value).all():
        raise InvalidInputError(f"torque must be None, {_describe(size)} or a callable torque(t, x) -> "
                                f"{size} numbers, got {torque!r}")
    return lambda t, x: value


def evaluate_torque(torque, t: float, x, size: int = 1):
    """``torque(t, x)`` checked: a float (``size`` 1) or a ``(size,)`` array; zero when ``None``.

    Parameters
    ----------
    torque : callable or None
        From :func:`torque_function`.
    t : float
        Time, s.
    x : numpy.ndarray
        The state handed to the torque law.
    size : int, optional
        Entries of ``u``: 1 (planar) or 3 (spatial).

    Returns
    -------
    float or numpy.ndarray

    Examples
    --------
    >>> evaluate_torque(None, 0.0, None, size=3).tolist()
    [0.0, 0.0, 0.0]
    """
    if torque is None:
        return 0.0 if size == 1 else np.zeros(size)
    u = np.asarray(torque(t, x), dtype=float)
    if size == 1:
        if u.size != 1 or not np.isfinite(u).all():
            raise InvalidInputError(f"torque(t, x) must return one finite number, got {u!r} at t = {t:g}")
        return float(u.reshape(()))
    if u.shape != (size,) or not np.isfinite(u).all():
        raise InvalidInputError(f"torque(t, x) must return {size} finite numbers (u_roll, u_pitch, u_yaw), "
                                f"got {u!r} at t = {t:g}")
    return u


def member_torques(torque, members: int) -> np.ndarray:
    """The constant wheel torque of each member of a batched run, shape ``(members,)``.

    The batched integrator steps all members together, so it takes constants only.

    Parameters
    ----------
    torque : None, number or array_like
        ``None`` (no torque), one number for every member, or one per member.
    members : int
        Members of the batch, P.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    InvalidInputError
        Naming ``torque``: a callable, a wrong shape or a value that is not finite.

    Examples
    --------
    >>> member_torques(0.5, 3).tolist()
    [0.5, 0.5, 0.5]
    """
    if torque is None:
        return np.zeros(members)
    if callable(torque):
        raise InvalidInputError("torque: a batched simulation takes a constant torque (a number or one per "
                                "member, shape (P,)), not a callable")
    u = np.asarray(torque, dtype=float)
    if u.ndim > 1 or (u.ndim == 1 and u.shape[0] != members) or not np.isfinite(u).all():
        raise InvalidInputError(f"torque must be a finite number or {members} of them, got shape {u.shape}")
    return np.array(np.broadcast_to(u, (members,)), order="C")
