"""The KKT Functions of one NLP at a point, each built on first use
(``Transcription.kkt_functions``, for ``analysis.sensitivity``)."""
from __future__ import annotations

import casadi as ca


class KktFunctions:
    """The KKT Functions of one NLP (:meth:`Transcription.kkt_functions`), each built on its
    first ``[name]``: building all of them costs about as much as the solver's own
    derivatives (0.6 s on the NVF U-turn, 1.7 s on the hairpin)."""

    NAMES = ("g", "grad_f", "hess_L", "jac_g", "grad_L_P", "cross")

    def __init__(self, nlp: dict):
        self.nlp, self.built = nlp, {}
        self.lam = ca.SX.sym("lam_g", nlp["g"].numel())
        self._grad_L_P = None

    def __getitem__(self, name: str) -> ca.Function:
        if name not in self.built:
            if name not in self.NAMES:
                raise KeyError(name)
            self.built[name] = self._build(name)
        return self.built[name]

    def _build(self, name: str) -> ca.Function:
        w, P, f, g, lam = self.nlp["x"], self.nlp["p"], self.nlp["f"], self.nlp["g"], self.lam
        L = f + ca.dot(lam, g)
        if name == "g":
            return ca.Function("g", [w, P], [g])
        if name == "grad_f":
            return ca.Function("grad_f", [w, P], [ca.gradient(f, w), ca.gradient(f, P)])
        if name == "hess_L":
            return ca.Function("hess_L", [w, P, lam], [ca.hessian(L, w)[0]])
        if name == "jac_g":
            return ca.Function("jac_g", [w, P], [ca.jacobian(g, w)])
        if self._grad_L_P is None:
            self._grad_L_P = ca.gradient(L, P)
        if name == "grad_L_P":
            return ca.Function("grad_L_P", [w, P, lam], [self._grad_L_P])
        # d/dP (dw' dL/dw + dlam' g) = the directional derivative of dL/dP along (dw, dlam):
        # one forward sweep over dL/dP, cheaper to build than a second reverse one
        dw, dlam = ca.SX.sym("dw", w.numel()), ca.SX.sym("dlam", g.numel())
        return ca.Function("cross", [w, P, lam, dw, dlam],
                           [ca.jtimes(self._grad_L_P, ca.vertcat(w, lam), ca.vertcat(dw, dlam))])
