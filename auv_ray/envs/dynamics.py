"""Otter USV 3-DoF dynamics (thesis Table 2.1, eqs. 2.1-2.5), thrust allocation and integration.

State ``[x, y, psi, u, v, r]``: NED position [m], heading [rad] (wrapped to [-pi, pi)), body
surge and sway velocity [m/s] and yaw rate [rad/s].

    M nu_dot = B f - C(nu) nu - D(nu) nu          eta_dot = R(+psi) nu

with M = diag(55, 55, 13.75), C(nu) of eq. 2.3 (x_g = 0.2 m), D = diag(77.554, 82.5, 23.375 +
233.75 |r|) and B of eq. 2.5 (propeller lever arms +-0.395 m). gym-auv used R(-psi), which mirrors
the motion; here the vessel moves in the +psi direction.

The propeller forces are held constant over a step (zero-order hold). :func:`step_state` integrates
one step with a fixed-step classical Runge-Kutta scheme; with :data:`DEFAULT_SUBSTEPS` substeps per
1 s step it matches ``scipy.integrate.solve_ivp(method="LSODA", rtol=1e-10)`` within 1e-6 relative
(tests/envs/test_dynamics.py) at a small fraction of the cost.
"""

from __future__ import annotations

import math

import numpy as np

MASS_KG = 55.0  # hull mass m [kg]
LENGTH_M = 2.0  # hull length L [m]
BEAM_M = 1.08  # hull beam B [m]
INERTIA_Z_KGM2 = MASS_KG * (0.25 * LENGTH_M) ** 2  # I_z = 13.75 [kg m^2]
X_G_M = 0.2  # longitudinal centre of gravity x_g [m]
SURGE_DAMPING = 77.554  # -X_u = 24.4 g / U_max [kg/s]
SWAY_DAMPING = 82.5  # -Y_v [kg/s]
YAW_DAMPING = 23.375  # -N_r [kg m^2/s]
YAW_DAMPING_QUADRATIC = 233.75  # -10 N_r, multiplies |r| [kg m^2]
LEVER_ARM_M = 0.395  # propeller lever arm |l1| = |l2| [m]
PROPELLER_FORCE_MAX_N = 100.0  # per-propeller force limit [N]; no reverse thrust
SURGE_FORCE_MAX_N = 100.0  # agent's surge command a0 = 1 -> X = 100 N
YAW_MOMENT_MAX_NM = 5.0  # agent's yaw command |a1| = 1 -> |N| = 5 N m
STEP_S = 1.0  # environment time step [s]
DEFAULT_SUBSTEPS = 40  # Runge-Kutta substeps per environment step
WIDTH_M = 1.255  # own vessel width used for collision distance and spawn clearance [m]

# Own hull polygon in the body frame (x forward, y starboard) [m], a pentagon with the bow at +x.
HULL_BODY_M = np.array(
    [
        [-0.5 * LENGTH_M, -0.5 * BEAM_M],
        [-0.5 * LENGTH_M, 0.5 * BEAM_M],
        [0.25 * LENGTH_M, 0.5 * BEAM_M],
        [0.5 * LENGTH_M, 0.0],
        [0.25 * LENGTH_M, -0.5 * BEAM_M],
    ]
)

_ALLOCATION_GAIN = 1.0 / (
    2.0 * LEVER_ARM_M
)  # pseudo-inverse of B: F1,2 = X/2 +- N/(2 l) = 1.2658 N


def wrap_angle(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    wrapped = (angle_rad + math.pi) % (2.0 * math.pi) - math.pi
    return wrapped - 2.0 * math.pi if wrapped >= math.pi else wrapped  # float rounding at -pi


def action_to_command(action: np.ndarray) -> tuple[float, float]:
    """Map the agent's action in [-1, 1]^2 to commanded surge force X [N] and yaw moment N [N m].

    a0 -> X = (a0 + 1)/2 * 100 N, a1 -> N = a1 * 5 N m. Finite values outside [-1, 1] are clipped.

    Raises:
        ValueError: if the action does not have two entries or any entry is NaN or infinite.
    """
    action = np.asarray(action, dtype=np.float64)
    if action.shape != (2,):
        raise ValueError(f"action must have shape (2,), got shape {action.shape}")
    if not np.all(np.isfinite(action)):
        raise ValueError(f"action must be finite, got {action.tolist()}")
    a0 = min(1.0, max(-1.0, float(action[0])))
    a1 = min(1.0, max(-1.0, float(action[1])))
    return (a0 + 1.0) * 0.5 * SURGE_FORCE_MAX_N, a1 * YAW_MOMENT_MAX_NM


def allocate_thrust(surge_force_n: float, yaw_moment_nm: float) -> tuple[float, float]:
    """Propeller forces (port F1, starboard F2) [N] for a commanded surge force and yaw moment.

    Moore-Penrose pseudo-inverse of B (F1,2 = X/2 +- 1.2658 N), each force clipped to [0, 100] N.
    """
    half = 0.5 * surge_force_n
    turn = _ALLOCATION_GAIN * yaw_moment_nm
    f1 = min(PROPELLER_FORCE_MAX_N, max(0.0, half + turn))
    f2 = min(PROPELLER_FORCE_MAX_N, max(0.0, half - turn))
    return f1, f2


def generalized_force(f1_n: float, f2_n: float) -> tuple[float, float, float]:
    """tau = B f = [F1 + F2, 0, l (F1 - F2)]: surge [N], sway [N], yaw [N m]."""
    return f1_n + f2_n, 0.0, LEVER_ARM_M * (f1_n - f2_n)


def state_derivative(state: np.ndarray, tau: tuple[float, float, float]) -> np.ndarray:
    """d/dt [x, y, psi, u, v, r] for a generalized force tau = (X [N], Y [N], N [N m])."""
    psi, u, v, r = (float(s) for s in state[2:])
    return np.array(_derivative(psi, u, v, r, *tau))


def _derivative(
    psi: float, u: float, v: float, r: float, tau_x: float, tau_y: float, tau_n: float
) -> tuple[float, float, float, float, float, float]:
    cos_psi = math.cos(psi)
    sin_psi = math.sin(psi)
    mr = MASS_KG * r
    u_dot = (tau_x + mr * v + mr * X_G_M * r - SURGE_DAMPING * u) / MASS_KG
    v_dot = (tau_y - mr * u - SWAY_DAMPING * v) / MASS_KG
    r_dot = (
        tau_n - mr * X_G_M * u - (YAW_DAMPING + YAW_DAMPING_QUADRATIC * abs(r)) * r
    ) / INERTIA_Z_KGM2
    return (
        u * cos_psi - v * sin_psi,
        u * sin_psi + v * cos_psi,
        r,
        u_dot,
        v_dot,
        r_dot,
    )


def step_state(
    state: np.ndarray,
    tau: tuple[float, float, float],
    step_s: float = STEP_S,
    substeps: int = DEFAULT_SUBSTEPS,
) -> np.ndarray:
    """Advance the state by ``step_s`` with tau held constant (classical RK4, fixed substeps).

    The heading of the returned state is wrapped to [-pi, pi).
    """
    x, y, psi, u, v, r = (float(s) for s in state)
    tx, ty, tn = tau
    h = step_s / substeps
    hh = 0.5 * h
    w = h / 6.0
    inv_m = 1.0 / MASS_KG
    inv_i = 1.0 / INERTIA_Z_KGM2
    mxg = MASS_KG * X_G_M
    du, dv, dr, drq = SURGE_DAMPING, SWAY_DAMPING, YAW_DAMPING, YAW_DAMPING_QUADRATIC
    cos, sin = math.cos, math.sin
    # The four stages spell out _derivative inline: this loop is the hot path of every env step,
    # and the LSODA reference in the tests integrates _derivative itself.
    for _ in range(substeps):
        # Stage 1 at (psi, u, v, r); the kinetics do not depend on the position or heading.
        c, s = cos(psi), sin(psi)
        x1, y1 = u * c - v * s, u * s + v * c
        u1 = (tx + MASS_KG * r * v + mxg * r * r - du * u) * inv_m
        v1 = (ty - MASS_KG * r * u - dv * v) * inv_m
        r1 = (tn - mxg * r * u - (dr + drq * abs(r)) * r) * inv_i
        p2, u2s, v2s, r2s = psi + hh * r, u + hh * u1, v + hh * v1, r + hh * r1
        c, s = cos(p2), sin(p2)
        x2, y2 = u2s * c - v2s * s, u2s * s + v2s * c
        u2 = (tx + MASS_KG * r2s * v2s + mxg * r2s * r2s - du * u2s) * inv_m
        v2 = (ty - MASS_KG * r2s * u2s - dv * v2s) * inv_m
        r2 = (tn - mxg * r2s * u2s - (dr + drq * abs(r2s)) * r2s) * inv_i
        p3, u3s, v3s, r3s = psi + hh * r2s, u + hh * u2, v + hh * v2, r + hh * r2
        c, s = cos(p3), sin(p3)
        x3, y3 = u3s * c - v3s * s, u3s * s + v3s * c
        u3 = (tx + MASS_KG * r3s * v3s + mxg * r3s * r3s - du * u3s) * inv_m
        v3 = (ty - MASS_KG * r3s * u3s - dv * v3s) * inv_m
        r3 = (tn - mxg * r3s * u3s - (dr + drq * abs(r3s)) * r3s) * inv_i
        p4, u4s, v4s, r4s = psi + h * r3s, u + h * u3, v + h * v3, r + h * r3
        c, s = cos(p4), sin(p4)
        x4, y4 = u4s * c - v4s * s, u4s * s + v4s * c
        u4 = (tx + MASS_KG * r4s * v4s + mxg * r4s * r4s - du * u4s) * inv_m
        v4 = (ty - MASS_KG * r4s * u4s - dv * v4s) * inv_m
        r4 = (tn - mxg * r4s * u4s - (dr + drq * abs(r4s)) * r4s) * inv_i
        x += w * (x1 + 2.0 * x2 + 2.0 * x3 + x4)
        y += w * (y1 + 2.0 * y2 + 2.0 * y3 + y4)
        psi += w * (r + 2.0 * r2s + 2.0 * r3s + r4s)
        u += w * (u1 + 2.0 * u2 + 2.0 * u3 + u4)
        v += w * (v1 + 2.0 * v2 + 2.0 * v3 + v4)
        r += w * (r1 + 2.0 * r2 + 2.0 * r3 + r4)
    return np.array([x, y, wrap_angle(psi), u, v, r])


def step_with_action(
    state: np.ndarray, action: np.ndarray, substeps: int = DEFAULT_SUBSTEPS
) -> np.ndarray:
    """One 1 s environment step of the Otter under an agent action in [-1, 1]^2."""
    f1, f2 = allocate_thrust(*action_to_command(action))
    return step_state(state, generalized_force(f1, f2), STEP_S, substeps)


def velocity_ned(state: np.ndarray) -> np.ndarray:
    """Velocity over ground in NED, R(psi) [u, v] [m/s]."""
    psi, u, v = float(state[2]), float(state[3]), float(state[4])
    c, s = math.cos(psi), math.sin(psi)
    return np.array([u * c - v * s, u * s + v * c])
