"""Fuzzy gain scheduler of the fuzzy PID (paper section 4.2.2).

Inputs: the quantised heading error e on [-6, 6] (Ke = 0.2 per degree, +-30 deg) and the
quantised error rate ec on [-1, 1] (deg/s, Kec = 1). Outputs: dKp on [-30, 30],
dKi on [-0.9, 0.9], dKd on [-30, 30].

Membership functions: seven triangular sets NB NM NS ZE PS PM PB with their vertices
evenly spaced over each universe (centres at lo, lo + d, ..., hi with d = (hi - lo)/6),
each triangle reaching zero at the neighbouring centres. This is MATLAB's default
'trimf' layout for 7 sets; the end sets NB and PB have their peak on the universe end,
so inside the universe they are half-triangles (shoulders) [lo, lo, lo + d] and
[hi - d, hi, hi]. Inference is Mamdani (eq. 47-49): AND = min, implication = min
(clipping), aggregation = max; defuzzification by centroid ("debarycenter").

Two implementations:

* :func:`build_control_system` builds the reference on ``skfuzzy.control``
  (Antecedent/Consequent/Rule/ControlSystem). Slow: about 1 s to build and about
  40 ms per ``compute()``; every ControlSystem ever built stays referenced by
  scikit-fuzzy, so build it once.
* :class:`FuzzyGainScheduler` is the fast path used by the autopilot: the membership
  functions are sampled once at construction with ``skfuzzy.trimf`` on grids that
  contain every vertex exactly; an evaluation interpolates the input memberships (as
  ``skfuzzy.interp_membership``), fires the 49 rules with numpy min/max, clips and
  aggregates the output sets over the output grids and integrates the centroid with
  the same piecewise-linear formula as ``skfuzzy.defuzzify.centroid``.

Inputs outside a universe are clipped to it, as ``ControlSystemSimulation`` does with
its default ``clip_to_bounds=True`` (the low-level ``interp_membership`` would instead
return zero membership outside the universe and no rule would fire).

The only difference from ControlSystem: it adds the points where each clipped set
crosses its cut level to the output universe before integrating; the fast path
integrates on the fixed grid, so a cut that falls between two grid points is
smoothed over one grid interval. The error shrinks with the resolution (see tests).
"""
import numpy as np
import skfuzzy

from .fuzzy_tables import LABELS, TABLES, table_indices

E_RANGE = (-6.0, 6.0)  # quantised error e, Ke = 6/30 = 0.2 per degree (section 4.2.2)
EC_RANGE = (-1.0, 1.0)  # error rate ec, deg/s (section 4.2.2)
OUTPUT_RANGES = {  # section 4.2.2
    "dKp": (-30.0, 30.0),
    "dKi": (-0.9, 0.9),
    "dKd": (-30.0, 30.0),
}
OUTPUT_NAMES = ("dKp", "dKi", "dKd")
N_SETS = len(LABELS)
_EPS = float(np.finfo(float).eps)
DEFAULT_RESOLUTION = 50  # grid intervals between two adjacent set vertices


def set_vertices(lo, hi):
    """The 7 set centres (triangle peaks), evenly spaced, exactly lo, 0 and hi."""
    # lo*(6-i)/6 + hi*i/6 puts the middle vertex at exactly 0 on symmetric universes
    return [lo * (N_SETS - 1 - i) / (N_SETS - 1) + hi * i / (N_SETS - 1) for i in range(N_SETS)]


def triangle_params(lo, hi):
    """(a, b, c) of each set for ``skfuzzy.trimf``; end sets are half-triangles."""
    v = set_vertices(lo, hi)
    out = []
    for i in range(N_SETS):
        a = v[i - 1] if i > 0 else v[0]
        c = v[i + 1] if i < N_SETS - 1 else v[-1]
        out.append((a, v[i], c))
    return out


def universe(lo, hi, resolution=DEFAULT_RESOLUTION):
    """Grid on [lo, hi] with ``resolution`` intervals between adjacent vertices;
    every vertex is a grid point exactly (so trimf peaks at 1 and cuts are exact)."""
    resolution = int(resolution)
    if resolution < 1:
        raise ValueError(f"resolution must be >= 1, got {resolution}")
    v = set_vertices(lo, hi)
    pieces = []
    for i in range(N_SETS - 1):
        j = np.arange(resolution, dtype=float) / resolution
        seg = v[i] + (v[i + 1] - v[i]) * j
        seg[0] = v[i]
        pieces.append(seg)
    pieces.append(np.array([v[-1]]))
    return np.concatenate(pieces)


def memberships(x, lo, hi):
    """(7, len(x)) membership matrix of the 7 sets, by ``skfuzzy.trimf``."""
    return np.vstack([skfuzzy.trimf(x, list(p)) for p in triangle_params(lo, hi)])


def set_centroid(lo, hi, index):
    """Centroid of unclipped output set ``index`` (a triangle's is (a + b + c)/3)."""
    a, b, c = triangle_params(lo, hi)[index]
    return (a + b + c) / 3.0


def build_control_system(resolution=DEFAULT_RESOLUTION):
    """Reference implementation on skfuzzy.control (slow; build once).

    Returns a ``skfuzzy.control.ControlSystem`` with antecedents ``e``, ``ec`` and
    consequents ``dKp``, ``dKi``, ``dKd`` (centroid defuzzification) and the 49 rules
    of tables 4.1-4.3, each rule carrying the three consequents.
    """
    from skfuzzy import control as ctrl

    e = ctrl.Antecedent(universe(*E_RANGE, resolution), "e")
    ec = ctrl.Antecedent(universe(*EC_RANGE, resolution), "ec")
    outs = {}
    for name in OUTPUT_NAMES:
        outs[name] = ctrl.Consequent(universe(*OUTPUT_RANGES[name], resolution), name,
                                     defuzzify_method="centroid")
    for var, rng in [(e, E_RANGE), (ec, EC_RANGE)] + [(outs[n], OUTPUT_RANGES[n]) for n in OUTPUT_NAMES]:
        for label, p in zip(LABELS, triangle_params(*rng)):
            var[label] = skfuzzy.trimf(var.universe, list(p))
    rules = []
    for i, le in enumerate(LABELS):
        for j, lec in enumerate(LABELS):
            # eq. 47: R = [(e)_i x (ec)_j]^T x (dK)_table[i][j], one rule, three outputs
            consequents = tuple(outs[n][TABLES[n][i][j]] for n in OUTPUT_NAMES)
            rules.append(ctrl.Rule(e[le] & ec[lec], consequents, label=f"{le}_{lec}"))
    return ctrl.ControlSystem(rules)  # eq. 48: union of the 49 relations


def control_system_evaluate(simulation, e_q, ec_q):
    """Evaluate a ``ControlSystemSimulation`` and return (dKp, dKi, dKd)."""
    simulation.input["e"] = float(e_q)
    simulation.input["ec"] = float(ec_q)
    simulation.compute()
    return tuple(float(simulation.output[n]) for n in OUTPUT_NAMES)


class FuzzyGainScheduler:
    """Fast vectorised Mamdani evaluation of tables 4.1-4.3.

    ``resolution`` is the number of grid intervals between two adjacent set vertices
    on every universe (so each universe has 6*resolution + 1 points).

    Implementation: the membership functions are sampled once by ``skfuzzy.trimf`` on
    the vertex-aligned grids. Between two adjacent vertices only two sets are non-zero
    (checked at construction), so the aggregated output max_s min(a_s, mu_s(x)) is
    computed per vertex interval from those two sampled sets: the same numbers as the
    max over all seven sets on the full grid, with 7/2 times less work.
    """

    def __init__(self, resolution=DEFAULT_RESOLUTION):
        self.resolution = m = int(resolution)
        self.e_universe = universe(*E_RANGE, m)
        self.ec_universe = universe(*EC_RANGE, m)
        # input memberships, transposed (N, 7): one contiguous row per grid point
        self._e_mf_t = np.ascontiguousarray(memberships(self.e_universe, *E_RANGE).T)
        self._ec_mf_t = np.ascontiguousarray(memberships(self.ec_universe, *EC_RANGE).T)
        self.output_universes = np.vstack(
            [universe(*OUTPUT_RANGES[n], m) for n in OUTPUT_NAMES])  # (3, N)
        out_mf = np.stack(
            [memberships(self.output_universes[k], *OUTPUT_RANGES[n])
             for k, n in enumerate(OUTPUT_NAMES)])  # (3, 7, N)
        self.output_memberships = out_mf
        # per vertex interval s (points s*m .. (s+1)*m): falling set s, rising set s+1
        nseg = N_SETS - 1
        idx = np.arange(nseg)[:, None] * m + np.arange(m + 1)[None, :]  # (6, m+1)
        self._fall = np.stack([out_mf[k, np.arange(nseg)[:, None], idx] for k in range(3)])
        self._rise = np.stack([out_mf[k, np.arange(1, N_SETS)[:, None], idx] for k in range(3)])
        for k in range(3):  # every other set is zero on the interval (trimf layout)
            for s in range(nseg):
                others = [q for q in range(N_SETS) if q not in (s, s + 1)]
                if np.any(out_mf[k][others][:, idx[s]] != 0.0):
                    raise AssertionError("membership layout is not a 2-overlap partition")
        # centroid integration constants (skfuzzy.defuzzify.centroid, exact for
        # piecewise-linear membership): per interval [x1, x2] with y1, y2:
        #   area        = dx/2 (y1 + y2)
        #   moment*area = dx/2 (y1 + y2) x1 + dx^2 (y1 + 2 y2)/6
        # both are linear in the y's: folded into per-point weights (3, 6*(m+1), 2)
        x = np.stack([self.output_universes[k][idx] for k in range(3)])  # (3, 6, m+1)
        dx = np.diff(x, axis=2)
        w_area = np.zeros_like(x)
        w_mom = np.zeros_like(x)
        w_area[:, :, :-1] += 0.5 * dx
        w_area[:, :, 1:] += 0.5 * dx
        w_mom[:, :, :-1] += 0.5 * dx * x[:, :, :-1] + dx * dx / 6.0  # weight of y1
        w_mom[:, :, 1:] += 0.5 * dx * x[:, :, :-1] + dx * dx / 3.0  # weight of y2
        self._w_centroid = np.stack([w_area.reshape(3, -1), w_mom.reshape(3, -1)], axis=2)
        self._fall_rise = np.stack([self._fall, self._rise])  # (2, 3, 6, m+1)
        self._buf = np.empty_like(self._fall_rise)
        self._agg = np.empty((3, nseg, m + 1))
        self._e_lo, self._e_hi = E_RANGE
        self._ec_lo, self._ec_hi = EC_RANGE
        self._e_inv_step = (self.e_universe.size - 1) / (E_RANGE[1] - E_RANGE[0])
        self._ec_inv_step = (self.ec_universe.size - 1) / (EC_RANGE[1] - EC_RANGE[0])
        self._e_list = self.e_universe.tolist()
        self._ec_list = self.ec_universe.tolist()
        self._e_rows = self._e_mf_t.tolist()
        self._ec_rows = self._ec_mf_t.tolist()
        self._tabs = tuple(table_indices(TABLES[n]) for n in OUTPUT_NAMES)

    @staticmethod
    def _interp(xgrid, mf_rows, value, lo, inv_step):
        """interp_membership (np.interp) of the 7 sets at ``value`` (already clipped):
        a list of 7 floats. Plain Python on lists: for 7 numbers that is faster than
        numpy's per-call overhead."""
        n = len(xgrid)
        i = int((value - lo) * inv_step)
        i = min(max(i, 0), n - 2)
        if value < xgrid[i]:  # guard the rounding of the arithmetic index
            i = max(i - 1, 0)
        elif value > xgrid[i + 1]:
            i = min(i + 1, n - 2)
        x0 = xgrid[i]
        f = (value - x0) / (xgrid[i + 1] - x0)
        a = mf_rows[i]
        if f == 0.0:
            return a
        b = mf_rows[i + 1]
        return [p + f * (q - p) for p, q in zip(a, b)]

    def input_memberships(self, e_q, ec_q):
        """Membership of the (clipped) inputs in the 7 sets: two lists of 7."""
        e_q = min(max(float(e_q), self._e_lo), self._e_hi)  # clipped like ControlSystem
        ec_q = min(max(float(ec_q), self._ec_lo), self._ec_hi)
        return (self._interp(self._e_list, self._e_rows, e_q, self._e_lo, self._e_inv_step),
                self._interp(self._ec_list, self._ec_rows, ec_q, self._ec_lo, self._ec_inv_step))

    def _activation_lists(self, e_q, ec_q):
        mu_e, mu_ec = self.input_memberships(e_q, ec_q)
        act = [[0.0] * N_SETS for _ in range(3)]
        tabs = self._tabs
        for i, me in enumerate(mu_e):
            if me > 0.0:
                for j, mec in enumerate(mu_ec):
                    if mec > 0.0:
                        w = me if me < mec else mec  # eq. 49: AND = min
                        for k in range(3):
                            s = tabs[k][i][j]
                            if w > act[k][s]:  # eq. 48: union = max
                                act[k][s] = w
        return act

    def activations(self, e_q, ec_q):
        """(3, 7) activation of each output set: max over its rules of min(mu_e, mu_ec).

        Only rules whose two antecedents are non-zero can fire (at most 2 x 2 of the
        49 here), so the firing is done sparsely; sets that no fired rule names keep 0
        (ControlSystem leaves them out, which gives the same aggregate)."""
        return np.array(self._activation_lists(e_q, ec_q))

    def aggregate(self, e_q, ec_q):
        """(3, 6, m+1) aggregated output membership on each vertex interval
        (implication = min clipping, aggregation = max). Returns an internal buffer."""
        act = self._activation_lists(e_q, ec_q)
        # cut levels: [falling set s | rising set s+1] of each interval, (2, 3, 6, 1)
        flat = [a for row in act for a in row[:-1]] + [a for row in act for a in row[1:]]
        cuts = np.array(flat).reshape(2, 3, N_SETS - 1, 1)
        buf = self._buf
        np.minimum(cuts, self._fall_rise, out=buf)  # implication: clip (min)
        np.maximum(buf[0], buf[1], out=self._agg)  # aggregation: max
        return self._agg

    def aggregate_full(self, e_q, ec_q):
        """(3, N) aggregated output membership over the full output universes
        (the plain max over the 7 clipped sets; for tests and plots)."""
        act = self.activations(e_q, ec_q)
        return np.minimum(act[:, :, None], self.output_memberships).max(axis=1)

    def evaluate(self, e_q, ec_q):
        """(dKp, dKi, dKd) for quantised error e_q and rate ec_q (clipped to universes)."""
        agg = self.aggregate(e_q, ec_q).reshape(3, 1, -1)
        (ap, mp), (ai, mi), (ad, md) = np.matmul(agg, self._w_centroid).reshape(3, 2).tolist()
        eps = _EPS  # as skfuzzy centroid: moment / fmax(area, eps)
        return mp / (ap if ap > eps else eps), mi / (ai if ai > eps else eps), md / (ad if ad > eps else eps)
