"""The bracketing root finder of the cooling solvers: regula falsi with the Anderson-Bjorck
modification (Anderson & Bjorck 1973, BIT 13, 253).

Each step takes the secant of the bracket ``[a, b]``, ``c = (a f_b - b f_a) / (f_b - f_a)``,
keeps the end whose residual has the other sign, and, when the same end is kept twice, scales
its residual by ``1 - f_c / f_b`` (by 1/2 if that is <= 0; Illinois' rule would always take
1/2), which restores superlinear convergence. :func:`regula_falsi` is inlined into its callers
(``inline="always"``), so it compiles with each caller's numba options, exactly as a loop
written in place would.
"""

import numba


@numba.njit(inline="always", cache=True, nogil=True)
def regula_falsi(g, args, a, fa, b, fb, state, f_tol, x_tol, max_iter):
    """Root of ``g`` in the bracket ``[a, b]`` (``fa``, ``fb`` of opposite signs).

    Parameters
    ----------
    g : numba function
        ``g(x, state, args) -> (f, new_state, n_iter)``: the residual at ``x``, a state carried
        from one evaluation to the next (a guess for an inner iteration) and that inner
        iteration's count (``n_iter < 0``: it failed).
    args : tuple
        Passed to ``g`` unchanged.
    a, fa, b, fb : float
        The bracket and its residuals; ``b`` is taken as the newest iterate.
    state : float
        The state at ``b``.
    f_tol, x_tol : float
        Stop when ``|f| <= f_tol``, when ``|f|`` over the chords' slopes to both ends is
        below ``x_tol / 10`` (the iterate is that close to the root), or when the bracket is
        narrower than ``x_tol``.
    max_iter : int
        Iteration bound.

    Returns
    -------
    (x, state, status) : tuple
        The root and the state ``g`` returned there, status 0; or, with status -1, the point
        where ``g``'s inner iteration failed, or the last iterate when ``max_iter`` was hit.
    """
    for _ in range(max_iter):
        c = (a * fb - b * fa) / (fb - fa)
        fc, state, it = g(c, state, args)
        if it < 0:
            return c, state, -1
        if abs(fc) <= f_tol:
            return c, state, 0
        # |f_c| / g' is the distance to the root: with the chords from c to both ends steeper
        # than 10 |f_c| / x_tol, c is within ~x_tol / 10 of it (a steep g reaches f_tol
        # only below rounding, and regula falsi keeps one end, so the bracket may not shrink)
        if c != a and c != b:
            m = min(abs((fc - fa) / (c - a)), abs((fc - fb) / (c - b)))
            if abs(fc) * 10.0 <= x_tol * m:
                return c, state, 0
        if (fc > 0.0) != (fb > 0.0):
            a, fa = b, fb
        else:  # Anderson-Bjorck: scale the retained end by 1 - f_c / f_b (0.5 if that is <= 0)
            m = 1.0 - fc / fb
            fa *= m if m > 0.0 else 0.5
        b, fb = c, fc
        if abs(b - a) <= x_tol:
            return c, state, 0
    return b, state, -1
