"""Hand-written policies for FormationEnv: a classical scripted baseline and a zero policy.

Both take the SAME inputs and give the SAME outputs as the learners: ``policy(obs_dict) ->
action_dict`` with one float32 [theta_cmd, phi_cmd, delta_t] per agent, and ``reset()`` at the start of
every episode (``majppo.evaluate.evaluate`` calls it). They read from the env only what a designer
knows: the scenario constants (number of UAVs and obstacles, target, V_target, d_form, d_detection,
obstacle radius, agent step, which optional observation fields are on), the action space and the
agent names. They never read the env's internal state (obstacle centres, attitudes, ...).

ScriptedPolicy: the "rule-based / field method" baseline
----------------------------------------------------------
Decentralised: UAV i computes its command from its own observation only (own [pn, pe, h, u, v, w],
the other UAVs' [pn, pe, h], its ranges to the obstacle surfaces clipped at d_detection) and its memory
of earlier observations of the same episode.

* State estimation. The paper's observation has no heading or attitude. The ground course chi and
  the flight-path angle come from successive own positions (0.5 s apart; no wind, so ground and air
  course agree up to sideslip), extrapolated half a step with the measured turn rate. The airspeed is
  ||(u, v, w)||. If the scenario switches the heading field on, chi = psi is read from it instead.
* Formation (consensus on relative positions, virtual structure). The slots are the N points of a
  triangular lattice of spacing d_form nearest its centre (N = 3: an equilateral triangle, every pair
  at d_form), in the horizontal plane. Every step each UAV fits the slot pattern to the observed
  positions of all UAVs by a 2-D Procrustes rotation about their centroid (the reflection is chosen
  once, at the first step); all UAVs see the same positions, so they agree on the fit without
  talking. The consensus error of UAV i is e_i = (1/N) sum_j [(p_j - p_i) - (s_j - s_i)] = its slot
  minus its position. The desired ground velocity is v_i = v_c + K e_i (K anisotropic: along-track
  through speed, cross-track through course), with v_c the common reference: V_target towards the
  target line, turned to bring the formation centroid onto pe_target. With every UAV on this law the
  slot errors decay as exp(-K t).
* Low-level loops. Course -> bank: phi_cmd = k_chi (chi_des - chi) + the bank of the desired turn
  rate; altitude -> pitch: a climb-rate command k_h (h_target - h) (saturated) turned into a
  flight-path angle plus trim pitch, with an integrator; speed -> throttle: the trim throttle of the
  commanded speed (a line through the trims at V_target +- 10 m/s) plus PI on the airspeed error.
* Obstacles: range-only localisation, then a potential field.
  Localisation. For every obstacle the UAV keeps the pairs (own position p_t, centre distance
  rho_t = range + radius) measured while the range was inside (0, d_detection). Each pair says
  ||p_t - c||^2 = rho_t^2; subtracting the mean equation gives a LINEAR least-squares problem in the
  centre c: -2 (p_t - pbar) . (c - pbar) = rho_t^2 - ||p_t - pbar||^2 - mean(...), whose matrix is
  the centred track. Its SVD splits the directions into those the track spans (solved, exactly: the
  data are noise-free apart from float32 rounding) and those it does not (a straight track leaves a
  circle around it, a planar track leaves a mirror pair about the plane); the remaining component
  is fixed in size by ||c - pbar||^2 = mean(rho^2 - ||p - pbar||^2) and its sign is left open: the
  UAV keeps every candidate centre. Robust because nothing is iterated or initialised, a degenerate
  track yields an honest candidate set instead of a wrong point, and the 3-D miss distance of the
  straight-ahead path (what decides whether to avoid) is the same for every candidate.
  Field. It acts in the cross-section plane of the mission axis (cross-track, up). Obstacles
  behind are ignored; for one ahead, each candidate centre is seen from where the current
  cross-section velocity takes the UAV on arrival (straight-line prediction, at most t_predict s).
  If that point is inside a disc of radius R_c = radius + margin around any candidate, the UAV
  takes the exit direction u (one of 24 in the plane) with the smallest worst-case exit distance
  T(u) over the candidates (a tie, i.e. a side that is not yet observable, is broken away from the
  formation centroid, else towards pe_target) and follows the gradient of the potential
  U = 1/2 k_o T^2 / t_go (t_go = along-track distance / speed): a cross-track speed and a climb rate
  k_o T u / t_go, added over obstacles and saturated. While it acts, the formation's cross-track
  pull and the altitude hold may not push the UAV back towards the obstacle (the other UAVs follow
  it through the consensus). Moving makes the side observable within a step or two, and the field
  then acts on the true centre. A short-range field between UAVs keeps them apart. Its remaining
  failures are late detections (an obstacle first seen while the UAV is still turning into
  formation); docs/environments.md reports its rates.

ZeroPolicy commands zero pitch and bank at the trim throttle of V_target (the random policy, for any
env, is ``majppo.episode.RandomPolicy``).
"""

from __future__ import annotations

import math

import numpy as np

from ..geometry import lattice_slots

G = 9.81


def _clamp(x, lo, hi) -> float:
    """np.clip of one number, without numpy's per-call cost (the baseline runs inside rollouts)."""
    return min(max(float(x), lo), hi)


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


_CIRCLE = np.array([(math.cos(a), math.sin(a)) for a in np.linspace(0, 2 * math.pi, 8, endpoint=False)])  # 8 candidates
_add = np.add.reduce


def localise(P: np.ndarray, rho: np.ndarray, spread_tol: float = 0.5) -> np.ndarray:
    """Candidate centres (k, 3) of a sphere from positions P (n, 3) and centre distances rho (n,).

    Linear least squares on the centred track (see the module docstring). Directions along which the
    track's spread (sqrt of the summed squared deviations) is below `spread_tol` metres are not
    observable: their component is fixed in size by the range and returned with both signs (one
    unobservable direction: 2 candidates; two: 8 points on the circle; n = 1: none returned).
    It runs for every obstacle in range at every step: the sums are ``mean``'s, called without its
    per-call cost, and the candidates come in one array.
    """
    n = len(rho)
    if n < 2:
        return np.empty((0, 3))
    pbar = _add(P, axis=0) / n
    Q = P - pbar
    y = rho**2 - _add(Q**2, axis=1)
    s = _add(y) / n  # = ||c - pbar||^2, since the columns of Q have zero mean
    U, S, Vt = np.linalg.svd(-2.0 * Q, full_matrices=True)  # Vt: a full 3x3 basis
    b = y - s
    known = [k < len(S) and S[k] > 2.0 * spread_tol for k in range(3)]
    c = np.zeros(3)
    for k in range(3):
        if known[k]:
            c += (U[:, k] @ b) / S[k] * Vt[k]
    base = pbar + c
    free = [Vt[k] for k in range(3) if not known[k]]
    if not free:
        return base[None]
    rem = math.sqrt(max(s - c @ c, 0.0))
    if len(free) == 1:
        return np.stack([base + rem * free[0], base - rem * free[0]])
    u1, u2 = free  # (three free directions would need a track of one point: n >= 2 moves)
    return base + rem * (_CIRCLE[:, :1] * u1 + _CIRCLE[:, 1:] * u2)


class _Track:
    """One UAV's range measurements of one obstacle: positions (n, 3) and centre distances (n,),
    kept in arrays that grow by doubling (the localisation reads them every step)."""

    def __init__(self):
        self.P, self.rho, self.n = np.empty((64, 3)), np.empty(64), 0

    def append(self, p: np.ndarray, rho: float) -> None:
        if self.n == len(self.rho):
            self.P = np.concatenate([self.P, np.empty_like(self.P)])
            self.rho = np.concatenate([self.rho, np.empty_like(self.rho)])
        self.P[self.n], self.rho[self.n] = p, rho
        self.n += 1

    def __len__(self) -> int:
        return self.n


class _Base:
    commands = False  # gives attitude commands, not actions in any action space

    def __init__(self, env):
        s = env.scenario
        if self.commands and s.action.prior != "none":
            raise ValueError(
                f"{type(self).__name__} gives attitude commands, and this env's actions are corrections to the "
                f"{s.action.prior} prior's: set action.prior to none"
            )
        self.scenario = s
        self.agents = list(env.possible_agents)
        self.low = np.asarray(env.action_space(self.agents[0]).low, dtype=np.float32)
        self.high = np.asarray(env.action_space(self.agents[0]).high, dtype=np.float32)

    def reset(self) -> None:
        pass


class ZeroPolicy(_Base):
    """Zero pitch and bank commands at the trim throttle of V_target: flies straight on."""

    commands = True
    ENV_OVERRIDES = {"action__prior": "none"}  # the scenario keys it flies under (see ScriptedPolicy)

    def __init__(self, env):
        super().__init__(env)
        from ..simulation.trim import trim

        s = env.scenario
        self.throttle = float(
            trim(s.V_target, backend=s.backend, aircraft=s.aircraft, altitude=s.target["h"])["throttle"]
        )

    def __call__(self, obs: dict) -> dict:
        a = np.array([0.0, 0.0, self.throttle], dtype=np.float32)
        return {k: a.copy() for k in obs}


class ScriptedPolicy(_Base):
    """The classical guidance law of the module docstring. Keyword arguments override the gains."""

    # The scenario keys it reads and flies under, set on a learner's scenario to fly the baseline
    # beside it (majppo study, majppo replay --run RUN --policy scripted): nothing else changes.
    ENV_OVERRIDES = {
        "observation__obstacle_sensor": "range",
        "observation__obstacle_order": "range",
        "observation__nearest_uavs": 0,
        "observation__nearest_obstacles": 0,
        "action__prior": "none",
    }

    GAINS = dict(
        k_along=0.8,
        k_cross=0.4,  # 1/s: formation consensus gains along and across the track
        dV_max=12.0,  # m/s: speed authority of the formation loop around V_target
        cross_angle_max=0.7,  # rad: largest course offset from the reference the formation may ask for
        k_y=0.08,
        beta_max=0.3,  # 1/s, rad: formation centroid onto pe_target
        k_chi=3.0,
        k_chi_ff=0.0,  # course -> bank (rad/rad) and turn-rate feed-forward weight
        k_h=0.8,
        hdot_max=12.0,
        k_hi=0.002,
        k_gamma=0.5,  # altitude loop
        k_v=0.03,
        k_vi=0.01,  # speed loop (throttle per m/s, per m)
        margin=14.0,  # m: clearance beyond the obstacle radius the field aims for
        w_vertical=1.0,  # cost of a metre of vertical avoidance relative to a lateral one (E_h)
        k_o=2.0,  # gain of the obstacle field
        v_avoid_max=30.0,  # m/s: largest lateral speed the obstacle field may ask for
        t_go_min=1.0,  # s
        t_predict=2.0,  # s: longest horizon of the straight-line prediction of the obstacle field
        form_weaken=0.2,  # cross-track formation gain factor while an obstacle field is active
        sep_safe=20.0,
        k_sep=1.0,  # m, 1/s: repulsion between UAVs closer than sep_safe
    )

    def __init__(self, env, layout=None, **gains):
        """layout: the ObservationLayout the observations come in (default the env's); the task core
        passes its own when it runs this policy as the prior of its actions."""
        self.commands = layout is None
        super().__init__(env)
        unknown = set(gains) - set(self.GAINS)
        if unknown:
            raise ValueError(f"unknown gain(s) {sorted(unknown)}; known: {sorted(self.GAINS)}")
        self.g = {**self.GAINS, **gains}
        s = env.scenario
        from ..simulation.trim import trim

        self.N, self.M = s.num_uavs, s.num_obstacles
        self.dt = s.agent_step
        self.V_t = s.V_target
        self.target = s.target_position.astype(float)
        self.d_det = s.d_detection
        self.R = s.obstacle_radius
        tr = {
            v: trim(v, backend=s.backend, aircraft=s.aircraft, altitude=s.target["h"])
            for v in (s.V_target - 10, s.V_target, s.V_target + 10)
        }
        self.theta_trim = tr[s.V_target]["theta"]
        self.thr_trim = tr[s.V_target]["throttle"]
        self.thr_slope = (tr[s.V_target + 10]["throttle"] - tr[s.V_target - 10]["throttle"]) / 20.0
        self.slots = lattice_slots(self.N, s.d_form)
        a = np.linspace(0.0, 2 * math.pi, 24, endpoint=False)
        self.dirs = np.column_stack([np.cos(a), np.sin(a)])  # exit directions (cross-track, up)
        sl = (layout or env.observation_layout).slices
        if self.M and "obstacle_range" not in sl:
            raise ValueError(
                "ScriptedPolicy reads the paper's range-only obstacle sensor: set observation.obstacle_sensor to range"
            )
        o = (layout or env.observation_layout).options
        if o.nearest_uavs or o.nearest_obstacles:
            raise ValueError(
                "ScriptedPolicy reads every UAV and obstacle in their own order: set observation.nearest_uavs "
                "and observation.nearest_obstacles to 0"
            )
        self.sl_others, self.sl_range = sl["others"], sl.get("obstacle_range", slice(0, 0))
        self.i_heading = sl["heading"].start if "heading" in sl else None
        self.reset()

    def reset(self) -> None:
        N = self.N
        self.t = 0
        self.prev_pos = [None] * N
        self.prev_course = [None] * N
        self.prev_chi_des = [None] * N
        self.int_h = np.zeros(N)
        self.int_v = np.zeros(N)
        self.reflect = [None] * N  # each UAV's own choice (all make the same one: they see the same positions)
        self.meas = [[_Track() for _ in range(self.M)] for _ in range(N)]

    # -- formation -------------------------------------------------------------------------------
    def _fit(self, i: int, P: np.ndarray) -> np.ndarray:
        """Slots rotated (and, chosen once, reflected) to fit the horizontal positions P (N, 2)."""
        mean = _add(P, axis=0) / len(P)
        Q = P - mean
        best = None
        for refl in [False, True] if self.reflect[i] is None else [self.reflect[i]]:
            S = self.slots * np.array([1.0, -1.0]) if refl else self.slots
            a = math.atan2((S[:, 0] * Q[:, 1] - S[:, 1] * Q[:, 0]).sum(), (S * Q).sum())
            Rm = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
            fit = S @ Rm.T
            err = ((fit - Q) ** 2).sum()
            if best is None or err < best[0]:
                best = (err, refl, fit)
        if self.reflect[i] is None:
            self.reflect[i] = best[1]
        return best[2] + mean

    # -- one agent -------------------------------------------------------------------------------
    def _agent(self, i: int, o: np.ndarray, P_all: np.ndarray) -> np.ndarray:
        g = self.g
        N, dt = self.N, self.dt
        p = P_all[i]
        V = math.sqrt(o[3:6].dot(o[3:6]))  # what np.linalg.norm computes, without its per-call cost
        dist = o[self.sl_range].tolist()  # floats: compared and summed per obstacle below

        # state estimation: course and flight-path angle from successive positions
        chi = gamma = vg = None
        if self.prev_pos[i] is not None:
            d = p - self.prev_pos[i]
            vg = d[:2] / dt
            dh = math.hypot(d[0], d[1])
            chi_m = math.atan2(d[1], d[0])
            gamma = math.atan2(d[2], max(dh, 1e-6))
            omega = 0.0 if self.prev_course[i] is None else _wrap(chi_m - self.prev_course[i]) / dt
            self.prev_course[i] = chi_m
            chi = _wrap(chi_m + 0.5 * omega * dt)
        if self.i_heading is not None:
            chi = math.atan2(float(o[self.i_heading]), float(o[self.i_heading + 1]))
        self.prev_pos[i] = p.copy()

        # obstacle measurements
        for k in range(self.M):
            if 0.0 < dist[k] < self.d_det - 1e-3:
                self.meas[i][k].append(p, dist[k] + self.R)

        # formation: reference velocity of the centroid and consensus error of this UAV
        cen = _add(P_all, axis=0) / N
        fwd = 1.0 if self.target[0] >= cen[0] else -1.0
        beta = _clamp(-g["k_y"] * (cen[1] - self.target[1]) / self.V_t * fwd, -g["beta_max"], g["beta_max"])
        ref_dir = np.array([fwd * math.cos(beta), math.sin(beta)])
        ref_n = np.array([-ref_dir[1], ref_dir[0]])
        slots = self._fit(i, P_all[:, :2]) if N > 1 else P_all[:, :2]
        e = slots[i] - p[:2]
        e_al, e_cr = float(e @ ref_dir), float(e @ ref_n)

        # obstacle field, in the cross-section plane of the mission axis: (cross-track, up)
        v_avoid, hdot_avoid = 0.0, 0.0
        guard_lat = guard_up = 0  # sign of the avoidance: the formation / altitude loops may not undo it
        active = False
        Vg = max(V, 15.0)
        Rc = self.R + g["margin"]
        v_lat = 0.0 if vg is None else float(vg @ ref_n)  # measured cross-section velocity
        v_up = 0.0 if vg is None else float(d[2] / dt)
        lat_pref = float((p[:2] - cen[:2]) @ ref_n)  # tie-break: dodge away from the formation centroid,
        if abs(lat_pref) < 2.0:  # else towards pe_target
            lat_pref = float((self.target[:2] - p[:2]) @ ref_n)
        for k in range(self.M):
            if not (0.0 < dist[k] < self.d_det - 1e-3) or len(self.meas[i][k]) < 2:
                continue
            track = self.meas[i][k]
            c = localise(track.P[: track.n], track.rho[: track.n])
            d = c - p
            x = d[:, 0] * ref_dir[0] + d[:, 1] * ref_dir[1]  # distance to go along the mission axis
            ahead = x >= -self.R  # the others are passed
            if not ahead.any():
                continue
            d, x = d[ahead], x[ahead]
            # the centre seen from where the current cross-section velocity takes us on arrival
            tau = np.minimum(np.maximum(x, 0.0) / Vg, g["t_predict"])
            q = np.column_stack([d[:, 0] * ref_n[0] + d[:, 1] * ref_n[1] - v_lat * tau, d[:, 2] - v_up * tau])
            q2 = (q**2).sum(axis=1)
            if (q2 >= Rc**2).all():
                continue  # every candidate centre leaves our straight-ahead corridor clear
            # exit distance along u from each candidate disc of radius Rc; worst case over candidates
            qu = q @ self.dirs.T  # (candidates, directions)
            t_exit = np.where(q2[:, None] < Rc**2, qu + np.sqrt(np.maximum(Rc**2 - q2[:, None] + qu**2, 0.0)), 0.0)
            T = t_exit.max(axis=0)
            cost = T * (1.0 + (g["w_vertical"] - 1.0) * np.abs(self.dirs[:, 1]))
            cost += 1.0 * (self.dirs[:, 0] * (1.0 if lat_pref >= 0 else -1.0) < 0)  # tie-break
            j = int(np.argmin(cost))
            t_go = max(float(x.min()) / Vg, g["t_go_min"])
            # -grad of U = 1/2 k_o T^2 / t_go along the chosen exit direction
            push = g["k_o"] * T[j] / t_go
            v_avoid += push * self.dirs[j, 0]
            hdot_avoid += push * self.dirs[j, 1]
            if abs(self.dirs[j, 0]) > 0.2:
                guard_lat = 1 if self.dirs[j, 0] > 0 else -1
            if abs(self.dirs[j, 1]) > 0.2:
                guard_up = 1 if self.dirs[j, 1] > 0 else -1
            active = True
        v_avoid = _clamp(v_avoid, -g["v_avoid_max"], g["v_avoid_max"])
        hdot_avoid = _clamp(hdot_avoid, -g["hdot_max"], g["hdot_max"])

        # separation between UAVs
        v_sep = np.zeros(2)
        for j in range(N):
            if j == i:
                continue
            dv = p[:2] - P_all[j, :2]
            dp = P_all[j] - p
            dj = math.sqrt(dp.dot(dp))  # np.linalg.norm's own sum, without its per-call cost
            if dj < g["sep_safe"]:
                v_sep += g["k_sep"] * (g["sep_safe"] - dj) * dv / max(math.sqrt(dv.dot(dv)), 1e-3)

        # desired ground velocity
        k_cr = g["k_cross"] * (g["form_weaken"] if active else 1.0)
        v_al = self.V_t + _clamp(g["k_along"] * e_al, -g["dV_max"], g["dV_max"])
        v_cr = k_cr * e_cr
        if guard_lat and v_cr * guard_lat < 0:
            v_cr = 0.0  # the formation may not pull a UAV back towards an obstacle it is passing
        v_des = v_al * ref_dir + (v_cr + v_avoid) * ref_n + v_sep
        chi_des = math.atan2(v_des[1], v_des[0])
        off = _wrap(chi_des - math.atan2(ref_dir[1], ref_dir[0]))
        lim = g["cross_angle_max"] + (0.5 if active else 0.0)
        chi_des = math.atan2(ref_dir[1], ref_dir[0]) + _clamp(off, -lim, lim)
        V_des = math.sqrt(v_des.dot(v_des))
        V_cmd = _clamp(V_des / max(math.cos(gamma or 0.0), 0.5), self.V_t - g["dV_max"], self.V_t + g["dV_max"])

        # course -> bank
        if chi is None:
            phi = 0.0
        else:
            chi_dot = 0.0 if self.prev_chi_des[i] is None else _wrap(chi_des - self.prev_chi_des[i]) / dt
            phi = g["k_chi"] * _wrap(chi_des - chi) + g["k_chi_ff"] * math.atan(Vg * chi_dot / G)
        self.prev_chi_des[i] = chi_des
        phi = _clamp(phi, -0.5, 0.5)

        # altitude -> pitch
        eh = self.target[2] - p[2]
        hdot_hold = g["k_h"] * eh
        if guard_up and hdot_hold * guard_up < 0:
            hdot_hold = 0.0  # do not return towards an obstacle's centre while passing it
        hdot_des = _clamp(hdot_hold + hdot_avoid, -g["hdot_max"], g["hdot_max"])
        gamma_des = math.asin(_clamp(hdot_des / Vg, -0.6, 0.6))
        if not guard_up:
            self.int_h[i] = _clamp(self.int_h[i] + eh * dt, -50.0, 50.0)
        theta = self.theta_trim + gamma_des + g["k_hi"] * self.int_h[i]
        if gamma is not None:
            theta += g["k_gamma"] * (gamma_des - gamma)

        # speed -> throttle
        ev = V_cmd - V
        self.int_v[i] = _clamp(self.int_v[i] + ev * dt, -20.0, 20.0)
        thr = self.thr_trim + self.thr_slope * (V_cmd - self.V_t) + g["k_v"] * ev + g["k_vi"] * self.int_v[i]

        return np.array([_clamp(theta, -0.5, 0.5), phi, _clamp(thr, 0.0, 1.0)], dtype=np.float32)

    def __call__(self, obs: dict) -> dict:
        out = {}
        for i, a in enumerate(self.agents):
            if a not in obs:
                continue
            o = np.asarray(obs[a], dtype=float)
            others = o[self.sl_others].reshape(self.N - 1, 3)
            P_all = np.concatenate([others[:i], o[None, 0:3], others[i:]])
            out[a] = self._agent(i, o, P_all)
        self.t += 1
        return out
