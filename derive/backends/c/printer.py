"""C99 printer for the point-loop kernels."""

from sympy.printing.c import C99CodePrinter

from ..printing import PowerMixin


class ModelCPrinter(PowerMixin, C99CodePrinter):
    def __init__(self, settings=None):
        # No M_PI-style macros (M_2_SQRTPI, M_1_PI, ...): strict C99 does not define them.
        super().__init__({"math_macros": {}, **(settings or {})})

    def _print_sgn(self, expr):
        # Same values as numpy.sign, including 0 at 0, so both backends agree exactly.
        a = self._print(expr.args[0])
        return f"((double)(({a} > 0) - ({a} < 0)))"

    def _print_Pi(self, expr):
        # A literal: M_PI is not part of strict C99 (-std=c99 hides it).
        return "3.14159265358979323846"

    def _print_Exp1(self, expr):
        return "2.71828182845904523536"
