"""The tensile law of a thread in Taichi: tension per unit width T(ε) [N/m] and dT/dε.

Same formulas as :class:`physics.tensile.TensileLaw` (numpy): for 0 ≤ ε ≤ EMT
T = F_m[(1 − α)(ε/EMT)^n + α ε/EMT]; beyond EMT (past the measured range) the tangent at EMT
continues linearly, T = F_m + K_m (ε − EMT) with K_m = F_m[(1 − α)n + α]/EMT; for ε < 0
(compression, the cloth buckles) T = α F_m ε/EMT. ``law`` = (F_m [N/m], EMT [-], n [-], α [-]).
"""

import taichi as ti


@ti.func
def tension_and_tangent(strain, law):
    """Return (T [N/m], dT/dε [N/m]) for an engineering strain."""
    fm = law[0]
    emt = law[1]
    n = law[2]
    alpha = law[3]
    t = alpha * fm * strain / emt
    k = alpha * fm / emt
    if strain > emt:
        k = fm * ((1.0 - alpha) * n + alpha) / emt
        t = fm + k * (strain - emt)
    elif strain > 0.0:
        r = strain / emt
        p = ti.pow(r, n - 1.0)
        t += fm * (1.0 - alpha) * p * r
        k += fm * (1.0 - alpha) * n * p / emt
    return t, k


@ti.func
def blended_tension(strain, law_a, law_b, wa, wb):
    """(wa·T_a + wb·T_b, wa·T'_a + wb·T'_b) for two laws at one strain, each law evaluated
    only where its weight is not zero (a thread along the warp or the weft needs one law;
    each costs a pow). Units: those of T times those of the weights."""
    t = 0.0
    k = 0.0
    if wa != 0.0:
        ta, ka = tension_and_tangent(strain, law_a)
        t += wa * ta
        k += wa * ka
    if wb != 0.0:
        tb, kb = tension_and_tangent(strain, law_b)
        t += wb * tb
        k += wb * kb
    return t, k
