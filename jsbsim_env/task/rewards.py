"""The paper's reward terms as small pure functions of arrays (eqs. 10-16).

Positions are (..., n, 3) arrays of [pn, pe, h]; speeds (..., n); obstacle distances (..., n, m)
to the obstacles' surfaces (centre distance minus radius, so 0 is contact). The leading axes are
episodes (the task core's E) or none (one episode).
"""

from __future__ import annotations

import numpy as np


def r_navig(pos: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Eq. (10)/(12): |pn - pn_t| + |pe - pe_t| (target (3,) or, per UAV, (..., n, 3))."""
    target = np.asarray(target)
    return np.abs(pos[..., 0] - target[..., 0]) + np.abs(pos[..., 1] - target[..., 1])


def single_attitude(pos, V, target, V_target, eta_h, eta_v, navigation_from=None) -> np.ndarray:
    """Eq. (13), method 2 (attitude loop): -r_navig - eta_h |h - h_t| - eta_v |V - V_t|; the
    navigation term may measure from its own point (`navigation_from`, (..., n, 3))."""
    return (
        -r_navig(pos, target if navigation_from is None else navigation_from)
        - eta_h * np.abs(pos[..., 2] - target[2])
        - eta_v * np.abs(V - V_target)
    )


def single_surface(x: np.ndarray, target, V_target, eta_v) -> np.ndarray:
    """Eq. (11), method 1 (direct control), from 12-states x (n, 12)."""
    V = np.linalg.norm(x[:, 3:6], axis=1)
    return (
        -r_navig(x[:, 0:3], target)
        - np.abs(x[:, 2] - target[2])
        - eta_v * np.abs(V - V_target)
        - np.abs(x[:, 6:12]).sum(axis=1)
    )


def pair_distances(pos: np.ndarray) -> np.ndarray:
    """(..., n, n) distances between UAVs."""
    d = pos[..., :, None, :] - pos[..., None, :, :]
    return np.sqrt((d**2).sum(axis=-1))


def formation(pair_dist: np.ndarray, d_form: float) -> np.ndarray:
    """Eq. (14), read as -sum over ordered pairs i != j of |d_ij - d_form| (the same for every UAV):
    (...,) of pair distances (..., n, n)."""
    n = pair_dist.shape[-1]
    off = ~np.eye(n, dtype=bool)
    return -np.abs(pair_dist[..., off] - d_form).sum(axis=-1)


def obstacle_distances(pos: np.ndarray, centres: np.ndarray, radius: float) -> np.ndarray:
    """(..., n, m) distances from UAVs (..., n, 3) to the surfaces of obstacles (..., m, 3)."""
    d = pos[..., :, None, :] - centres[..., None, :, :]
    return np.sqrt((d**2).sum(axis=-1)) - radius


def obstacle(dist: np.ndarray, d_form: float, d_detection: float, contact_penalty: float) -> np.ndarray:
    """Eq. (15) per UAV and obstacle: 0 beyond d_detection, -d_form / dist inside it, the contact
    penalty at contact (dist <= 0)."""
    with np.errstate(divide="ignore"):
        inside = -d_form / np.where(dist > 0, dist, 1.0)
    return np.where(dist <= 0, contact_penalty, np.where(dist > d_detection, 0.0, inside))


def schedule_point(start: np.ndarray, target: np.ndarray, V_target: float, t: float) -> np.ndarray:
    """The reference point of the tracking variant: it leaves `start` (..., n, 3) at t = 0 (t a
    number or (...,)) towards the target at V_target along pn and stops on the target line
    pn = pn_target."""
    ref = np.array(start, dtype=float, copy=True)
    ref[..., 0] = np.minimum(start[..., 0] + V_target * np.asarray(t)[..., None], target[0])
    ref[..., 1] = target[1]
    ref[..., 2] = target[2]
    return ref


def slot_centre(t, pn0, target: np.ndarray, V_target: float) -> np.ndarray:
    """Centre (..., 3) of the mission variant's reference formation at time t: on the target line,
    at pn0 at t = 0, flying north at V_target; it never waits for a UAV (t, pn0 numbers or (...,))."""
    t, pn0 = np.asarray(t, dtype=float), np.asarray(pn0, dtype=float)
    c = np.broadcast_to(np.asarray(target, dtype=float), np.broadcast_shapes(t.shape, pn0.shape) + (3,)).copy()
    c[..., 0] = pn0 + V_target * t
    return c


def proximity(ahead_centre: np.ndarray, radius: float, m) -> np.ndarray:
    """(..., n) the mission's obstacle proximity: the sum over obstacles of (1 - c / (radius + safe))^2
    of the centre distances c (..., n, m) the UAV will come within on its present course, capped at
    m.cap."""
    near = np.clip(1.0 - ahead_centre / (radius + m.safe_distance), 0.0, 1.0) ** 2
    return np.minimum(near.sum(axis=-1), m.cap)


def mission(
    pos, V, slots, pair_dist, obs_dist, near, target, V_target, d_form, m, near_before=None
) -> dict[str, np.ndarray]:
    """The mission variant per UAV (all (..., n)), each term a cost <= 0 bounded by m.cap (the slot and
    altitude terms by m.slot_cap and m.altitude_cap) times its weight (``scenario.MissionReward`` m);
    the obstacle term adds m.contact on a step in contact.

    slot: horizontal distance to the own slot; formation: mean |d_ij - d_form| over the other UAVs
    (eq. 17 seen from UAV i); altitude and speed: eqs. 18-19 per UAV (with m.altitude_clearance,
    the altitude error fades within that distance of an obstacle surface, to nothing at contact, so
    that taking back part of a vertical dodge saves nothing); obstacle: the ``proximity`` `near`
    (n,) of the course the UAV is on (``geometry.closest_approach`` over m.lookahead s): a
    warning early enough to turn, where the distance now (`obs_dist`) would come a second before
    contact, and one that keeps growing towards the centre, so that a course through an obstacle
    still learns which way is out. With m.w_shaping, the term ``shaping`` pays the fall of the
    proximity since the step before (`near_before`): a potential-based shaping (Ng et al. 1999) that
    credits the turn that opened the miss distance to the step that made it, and sums over an
    episode to its first proximity less its last, so it cannot be collected by flying about."""
    lead, n = pos.shape[:-2], pos.shape[-2]
    cap = m.cap
    e_slot = np.linalg.norm(pos[..., :2] - slots[..., :2], axis=-1) / m.slot_scale
    if n > 1:
        off = ~np.eye(n, dtype=bool)
        e_form = np.abs(pair_dist[..., off].reshape(*lead, n, n - 1) - d_form).mean(axis=-1) / max(d_form, 1.0)
    else:
        e_form = np.zeros(lead + (n,))
    e_h = np.abs(pos[..., 2] - target[2]) / m.altitude_scale
    has_obstacles = obs_dist.shape[-1] > 0
    if m.altitude_clearance and has_obstacles:  # a climb or dive past an obstacle is not charged as altitude error
        e_h = e_h * np.clip(obs_dist.min(axis=-1) / m.altitude_clearance, 0.0, 1.0)
    e_v = np.abs(V - V_target) / m.speed_scale
    contact = (obs_dist <= 0).any(axis=-1)
    parts = {
        "slot": -m.w_slot * np.minimum(e_slot, m.slot_cap),
        "formation": -m.w_formation * np.minimum(e_form, cap),
        "altitude": -m.w_altitude * np.minimum(e_h, m.altitude_cap),
        "speed": -m.w_speed * np.minimum(e_v, cap),
        "obstacle": -m.w_proximity * near - m.contact * contact,
    }
    if m.w_shaping:  # no step before (None): nothing to pay yet
        parts["shaping"] = m.w_shaping * ((near if near_before is None else near_before) - near)
    return parts


def paper(pos, V, pair_dist, obs_dist, reference, target, V_target, d_form, d_detection, rc) -> dict[str, np.ndarray]:
    """Eq. (16) split into its weighted terms per UAV (..., n): single (eq. 13, the navigation term
    measured from `reference` (..., n, 3): the target, or the tracking variant's schedule point),
    formation (eq. 14) and obstacle (eq. 15 summed over the obstacles); rc: a resolved RewardConfig."""
    R_single = single_attitude(pos, V, target, V_target, rc.eta_h, rc.eta_v, navigation_from=reference)
    R_obs = obstacle(obs_dist, d_form, d_detection, rc.contact_penalty).sum(axis=-1)
    R_form = np.broadcast_to(formation(pair_dist, d_form)[..., None], R_single.shape)
    return {
        "single": rc.alpha_s * R_single / rc.K,
        "formation": rc.alpha_f * R_form / rc.K,
        "obstacle": rc.alpha_o * R_obs / rc.K,
    }
