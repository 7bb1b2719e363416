"""C99 printer for the point-loop kernels: every value holds two points, one per lane."""

from sympy.printing.c import C99CodePrinter

from ..printing import PowerMixin


class ModelCPrinter(PowerMixin, C99CodePrinter):
    """Print an expression over ``lanes``, a vector of two doubles (GCC/Clang vector extension).

    Arithmetic on ``lanes`` is element-wise IEEE double arithmetic (SSE2 on x86-64), so each
    lane gets the bits a scalar evaluation would; a scalar constant in an operation applies
    to both lanes. Calls (``sin``, ``sqrt``, ``pow``, ``sgn``, ...) go to lane-wise helpers
    ``v_<name>``, one libm call per lane, except on constants, which stay doubles;
    :meth:`imports` lists the functions the printed code used with their arity, for the
    template to define the helpers.
    """

    _sqrt = "v_sqrt"

    def __init__(self, settings=None):
        # No M_PI-style macros (M_2_SQRTPI, M_1_PI, ...): strict C99 does not define them.
        super().__init__({"math_macros": {}, **(settings or {})})
        self.module_imports = set()

    def imports(self, used=()) -> list:
        """The lane-wise helpers the printed code (and ``used``) calls: ``(name, arity)``, sorted."""
        return sorted(set(self.module_imports) | set(used))

    def _helper(self, name: str, args) -> str:
        if len(args) > 2:
            raise NotImplementedError(f"C lanes: no helper for {name} of {len(args)} arguments")
        self.module_imports.add((name, len(args)))
        if not any(a.free_symbols for a in args):  # a constant stays a double (1/sqrt(pi))
            return f"{name}({', '.join(self._print(a) for a in args)})"
        return f"v_{name}({', '.join(self._lanes(a) for a in args)})"

    def _lanes(self, expr) -> str:
        # A constant argument of a helper is a double: broadcast it to both lanes.
        code = self._print(expr)
        return f"((lanes){{{code}, {code}}})" if not expr.free_symbols else code

    def _print_math_func(self, expr, nest=False, known=None):
        name = known or self.known_functions[expr.__class__.__name__]
        if not isinstance(name, str):  # chosen by the arguments, as C99CodePrinter does (Abs: fabs)
            name = next(n for accepts, n in name if accepts(*expr.args))
        return self._helper(name, expr.args)

    def _print_root(self, base) -> str:
        return self._helper("sqrt", (base,))

    def _print_general_power(self, expr) -> str:
        return self._helper("pow", expr.args)

    def _print_sgn(self, expr):
        # Same values as numpy.sign, including 0 at 0, so both backends agree exactly.
        return self._helper("sgn", expr.args)

    def _print_Pi(self, expr):
        # A literal: M_PI is not part of strict C99 (-std=c99 hides it).
        return "3.14159265358979323846"

    def _print_Exp1(self, expr):
        return "2.71828182845904523536"


# C99CodePrinter binds _print_sin, _print_exp, ... to its own _print_math_func: rebind them.
for _name, _method in vars(C99CodePrinter).items():
    if _method is C99CodePrinter._print_math_func:
        setattr(ModelCPrinter, _name, ModelCPrinter._print_math_func)
