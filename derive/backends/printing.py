"""Printer behaviour shared by every backend: powers as multiplications and roots."""

from __future__ import annotations

import sympy as sp


class PowerMixin:
    """Print small integer and half-integer powers without a general ``pow`` call.

    ``x**2`` as ``x*x`` and ``x**-1`` as ``1/x`` are exact and faster in both NumPy and C;
    only the spelling of the square root (``_sqrt``) differs between targets.
    """

    _sqrt = "sqrt"

    def _print_Pow(self, expr, rational=False):
        base, exp = expr.base, expr.exp
        if exp.is_Integer and 1 <= abs(int(exp)) <= 4:
            b = self.parenthesize(base, sp.printing.precedence.PRECEDENCE["Mul"], strict=True)
            product = "*".join([b] * abs(int(exp)))
            return product if exp > 0 else f"1.0/({product})"
        if exp == sp.S.Half:
            return self._print_root(base)
        if exp == -sp.S.Half:
            return f"1.0/{self._print_root(base)}"
        return self._print_general_power(expr)

    def _print_root(self, base) -> str:
        return f"{self._sqrt}({self._print(base)})"

    def _print_general_power(self, expr) -> str:
        return super()._print_Pow(expr)
