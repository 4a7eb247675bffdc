"""The channel laws in numpy (the elementwise expressions the compiled kernels replaced)."""

from __future__ import annotations

import numpy as np

from aero_pin.control import NFTSMC, SMC


class NFTSMCOracle(NFTSMC):
    """:class:`NFTSMC` whose ``compute`` is numpy on the state's tiled fields."""

    def compute(self, state, e, e_dot, xdd_ref, f, g, gamma_hat):
        st = state
        pe = np.power(np.abs(e), st.a1m1)
        ped = np.power(np.maximum(np.abs(e_dot), st.floor), st.a2m1)
        s = e + st.k1 * pe * e + st.k2 * ped * e_dot
        abs_s = np.abs(s)
        pa = np.power(abs_s, st.alpha)
        q = abs_s / np.maximum(pa, st.floor)
        phi_over_k = st.eta_over_k + st.zeta_nu_over_k / (st.nu + q)
        reach = np.copysign(pa, s) / phi_over_k
        if self.form == "printed":
            ped = np.maximum(ped, st.d_floor)
            reach = reach * st.c_eq0 / ped
        equivalent = e_dot / ped * (st.c_eq0 + st.c_eq1 * pe)
        return (xdd_ref - f - gamma_hat + equivalent + reach) / g, s


class SMCOracle(SMC):
    """:class:`SMC` whose ``compute`` is numpy."""

    def compute(self, state, e, e_dot, xdd_ref, f, g, gamma_hat):
        st = state
        s = st.c * e + e_dot
        u = (xdd_ref - f - gamma_hat + st.c * e_dot + st.eps_sw * np.sign(s) + st.k_p * s) / g
        return u, s
