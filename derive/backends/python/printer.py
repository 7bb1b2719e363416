"""NumPy printer: every function broadcasts over arrays of evaluation points."""

from sympy.printing.numpy import NumPyPrinter

from ..printing import PowerMixin


class ModelNumPyPrinter(PowerMixin, NumPyPrinter):
    _sqrt = "numpy.sqrt"

    def _print_sgn(self, expr):
        return f"numpy.sign({self._print(expr.args[0])})"
