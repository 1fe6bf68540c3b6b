r"""The whole-series Kalman loop, unrolled for one state dimension and run on Python floats.

With a scalar measurement and a state of a few elements, numpy's per-call overhead (about a
microsecond) dominates a filter step, and a generic Python loop over lists spends its time in
indexing. This module writes, once per state dimension ``n``, a straight-line Python function
that keeps every element of :math:`x` and of the upper triangle of :math:`P` in a local
variable and works in observer form (:func:`estimator.statespace.observer_form`), where

.. math::

    (A P A^\top)_{ij} = a_j w_i + a_i P_{0,j+1} + P_{i+1,j+1}, \qquad
    w_i = a_i P_{00} + P_{0,i+1}, \qquad (A x)_i = a_i x_0 + x_{i+1}

(terms with an index :math:`\geq n` vanish) and :math:`C = e_1`, so :math:`CP^-C^\top = P^-_{00}`,
:math:`K = P^-_{:,0}/S` and :math:`P = P^- - K P^-_{0,:}`: :math:`O(n^2)` float operations per
sample instead of :math:`O(n^3)`. The measurement-noise update is the same Python callable the
step-by-step filter uses, so the adaptive logic exists once. It receives
:math:`CAPA^\top C^\top = (APA^\top)_{00}` and :math:`CQC^\top = Q_{00}` separately and returns,
with :math:`\hat R_k` and :math:`b_k`, a fading factor :math:`\lambda_k \ge 1` (1 for the
standard and Sage–Husa filters), and the loop forms :math:`P_k^- = \lambda_k APA^\top + Q`
(the strong-tracking prediction, :mod:`estimator.adaptive`).

The generated source is kept on the function as ``__source__`` for inspection; tests check it
against the numpy ``predict``/``update`` path to rounding error.
"""

from __future__ import annotations

from functools import cache

__all__ = ["kernel"]


def _p(i: int, j: int) -> str:
    return f"p{min(i, j)}_{max(i, j)}"


def _source(n: int) -> str:
    upper = [(i, j) for i in range(n) for j in range(i, n)]
    xs = ", ".join(f"x{i}" for i in range(n)) + ","
    ps = ", ".join(_p(i, j) for i, j in upper) + ","
    lines = [
        "def kernel(zs, a, q, x, P, adapt, est, var, innov, rhat, bk, lam, states):",
        "    " + ", ".join(f"a{i}" for i in range(n)) + ", = a",
        "    " + ", ".join(f"q{i}_{j}" for i, j in upper) + ", = q",
        f"    {xs} = x",
        f"    {ps} = P",
        "    " + ", ".join(f"s{i}" for i in range(n)) + ", = states",
        "    for k, z in enumerate(zs):",
    ]
    body = []
    for i in range(n):
        body.append(f"w{i} = a{i} * p0_0" + (f" + {_p(0, i + 1)}" if i + 1 < n else ""))
    for i, j in upper:
        terms = [f"a{j} * w{i}"]
        if j + 1 < n:
            terms.append(f"a{i} * {_p(0, j + 1)}")
            if i + 1 < n:
                terms.append(_p(i + 1, j + 1))
        body.append(f"t{i}_{j} = " + " + ".join(terms))
    for i in range(n):
        body.append(f"y{i} = a{i} * x0" + (f" + x{i + 1}" if i + 1 < n else ""))
    body += ["e = z - y0", "r, b, f = adapt(e, t0_0, q0_0)"]
    body += [f"m{i}_{j} = f * t{i}_{j} + q{i}_{j}" for i, j in upper]
    body += ["g = 1.0 / (m0_0 + r)"]
    body += [f"k{i} = m0_{i} * g" for i in range(n)]
    body += [f"x{i} = y{i} + k{i} * e" for i in range(n)]
    body += [f"{_p(i, j)} = m{i}_{j} - k{i} * m0_{j}" for i, j in upper]
    body += ["est[k] = x0", "var[k] = p0_0", "innov[k] = e", "rhat[k] = r", "bk[k] = b", "lam[k] = f"]
    body += [f"s{i}[k] = x{i}" for i in range(n)]
    lines += ["        " + line for line in body]
    lines.append(f"    return ({xs}), ({ps})")
    return "\n".join(lines) + "\n"


@cache
def kernel(n: int):
    r"""The loop for state dimension ``n``.

    ``kernel(n)(zs, a, q, x, P, adapt, est, var, innov, rhat, bk, lam, states)`` runs
    predict/update over the floats ``zs`` in observer form with first column ``a``, process noise
    upper triangle ``q`` (row-major), initial state ``x`` and covariance upper triangle ``P``;
    ``adapt(innovation, CAPAᵀCᵀ, CQCᵀ) -> (R, b, λ)`` gives the measurement noise variance, the
    forgetting factor and the fading factor to use, :math:`P^- = \lambda APA^\top + Q`. It fills
    the preallocated lists ``est`` (:math:`x_0`), ``var`` (:math:`P_{00}`), ``innov``, ``rhat``,
    ``bk``, ``lam`` and the ``n`` lists in ``states``, and returns the final state and upper triangle.
    """
    src = _source(n)
    namespace: dict = {}
    exec(compile(src, f"<estimator.fastloop.kernel n={n}>", "exec"), namespace)  # noqa: S102 - generated above
    fn = namespace["kernel"]
    fn.__source__ = src
    return fn
