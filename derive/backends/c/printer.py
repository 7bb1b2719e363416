"""C99 printer for the point-loop kernels."""

from sympy.printing.c import C99CodePrinter

from ..printing import PowerMixin


class ModelCPrinter(PowerMixin, C99CodePrinter):
    def _print_sgn(self, expr):
        # Same values as numpy.sign, including 0 at 0, so both backends agree exactly.
        a = self._print(expr.args[0])
        return f"((double)(({a} > 0) - ({a} < 0)))"
