"""NumPy printer: every function broadcasts over arrays of evaluation points.

Based on SciPy's printer so that special functions (erf of the exact gas-surface models)
become ``scipy.special`` ufuncs, never scalar-only ``math`` functions; a module imports
scipy only when it uses one.
"""

from sympy.printing.numpy import SciPyPrinter

from ..printing import PowerMixin


class ModelNumPyPrinter(PowerMixin, SciPyPrinter):
    _sqrt = "numpy.sqrt"

    def _print_sgn(self, expr):
        return f"numpy.sign({self._print(expr.args[0])})"

    def imports(self, used=()) -> list[str]:
        """Modules the printed code used (and the modules ``used`` by other printers), ``numpy`` first."""
        used = set(self.module_imports) | set(used) | {"numpy"}
        return sorted(used, key=lambda m: (m != "numpy", m))

    def _print_Pi(self, expr):
        return "numpy.pi"
