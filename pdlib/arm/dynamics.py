"""Equations of motion of a planar two-link arm, derived once with ``sympy.physics.mechanics``.

The arm hangs from a fixed shoulder at the origin and moves in the vertical ``(x, y)`` plane,
gravity pointing along ``-y``. Joint angles, in radians, counter-clockwise:

- ``q1``: the upper link from the horizontal ``+x`` axis (``q1 = -pi/2`` hangs straight down);
- ``q2``: the lower link relative to the upper one (``q2 = 0`` is a straight arm).

Link ``i`` has mass ``m_i``, length ``l_i``, its mass centre at distance ``c_i`` from its
proximal joint and moment of inertia ``I_i`` about that centre. One symbolic derivation covers
both link models of :class:`TwoLinkArm`: point masses at the link ends (``c_i = l_i``,
``I_i = 0``) and uniform rods (``c_i = l_i / 2``, ``I_i = m_i l_i^2 / 12``). A shoulder motor
applies ``tau1`` between the ground and the upper link, an elbow motor ``tau2`` between the
links, and Lagrange's method gives

.. math:: M(q)\\,\\ddot q + C(q, \\dot q)\\,\\dot q + G(q) = \\tau .

:func:`equations` does this once per process (cached) and :func:`_numeric` turns the result into
numpy functions with ``lambdify``, also once.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .. import _validate

#: The symbolic parameters, in the order the numeric functions take them.
PARAMETERS = ("m1", "m2", "l1", "l2", "c1", "c2", "I1", "I2", "g")

#: The two link models of :class:`TwoLinkArm`.
LINKS = ("rod", "point")


class ArmEquations(NamedTuple):
    """The symbolic two-link arm (plain sympy symbols; no functions of time).

    ``q`` and ``qd`` are the joint angles and rates, ``tau`` the joint torques and ``params``
    maps the names of :data:`PARAMETERS` to their symbols. ``bias`` is
    :math:`C(q,\\dot q)\\dot q + G(q)` as Lagrange's method produced it; ``coriolis_matrix`` is
    the Christoffel-symbol factorisation of its velocity part. ``points`` holds the ``(x, y)``
    coordinates of the elbow, the hand and the two mass centres.
    """

    q: tuple
    qd: tuple
    tau: tuple
    params: dict
    mass_matrix: object
    coriolis_matrix: object
    gravity: object
    bias: object
    kinetic_energy: object
    potential_energy: object
    points: dict


@functools.lru_cache(maxsize=None)
def equations() -> ArmEquations:
    """Derive the arm's equations of motion with ``sympy.physics.mechanics`` (cached).

    Returns
    -------
    ArmEquations
        Mass matrix, Coriolis matrix, gravity torque, bias vector, energies and point
        coordinates as sympy expressions in the joint symbols and :data:`PARAMETERS`.

    Examples
    --------
    >>> eq = equations()
    >>> eq.mass_matrix.shape
    (2, 2)
    >>> equations() is eq  # derived once per process
    True
    """
    import sympy as sp
    import sympy.physics.mechanics as me

    q1, q2 = me.dynamicsymbols("q1 q2")
    q1d, q2d = me.dynamicsymbols("q1 q2", 1)
    m1, m2, l1, l2, c1, c2 = sp.symbols("m1 m2 l1 l2 c1 c2", positive=True)
    I1, I2 = sp.symbols("I1 I2", nonnegative=True)
    g = sp.symbols("g", nonnegative=True)
    tau1, tau2 = sp.symbols("tau1 tau2", real=True)

    ground = me.ReferenceFrame("N")
    upper = ground.orientnew("A", "Axis", (q1, ground.z))
    lower = upper.orientnew("B", "Axis", (q2, upper.z))
    shoulder = me.Point("O")
    shoulder.set_vel(ground, 0)
    elbow = shoulder.locatenew("E", l1 * upper.x)
    hand = elbow.locatenew("H", l2 * lower.x)
    com1 = shoulder.locatenew("G1", c1 * upper.x)
    com2 = elbow.locatenew("G2", c2 * lower.x)
    com1.v2pt_theory(shoulder, ground, upper)
    elbow.v2pt_theory(shoulder, ground, upper)
    com2.v2pt_theory(elbow, ground, lower)

    link1 = me.RigidBody("upper", com1, upper, m1, (me.inertia(upper, 0, 0, I1), com1))
    link2 = me.RigidBody("lower", com2, lower, m2, (me.inertia(lower, 0, 0, I2), com2))
    link1.potential_energy = m1 * g * com1.pos_from(shoulder).dot(ground.y)
    link2.potential_energy = m2 * g * com2.pos_from(shoulder).dot(ground.y)
    lagrangian = me.Lagrangian(ground, link1, link2)
    # the elbow motor pushes the lower link forward and the upper link back
    loads = [(upper, (tau1 - tau2) * ground.z), (lower, tau2 * ground.z)]
    lagrange = me.LagrangesMethod(lagrangian, [q1, q2], forcelist=loads, frame=ground)
    lagrange.form_lagranges_equations()

    # plain symbols instead of functions of time, rates first
    s_q1, s_q2 = sp.symbols("q_1 q_2", real=True)
    s_u1, s_u2 = sp.symbols(r"\dot{q}_1 \dot{q}_2", real=True)  # printed as joint rates
    rates, angles = {q1d: s_u1, q2d: s_u2}, {q1: s_q1, q2: s_q2}

    def plain(expr):  # expanded, then trigonometric products folded (cos(q1 + q2), ...)
        return sp.trigsimp(sp.expand(me.msubs(expr, rates, angles)))

    mass = plain(lagrange.mass_matrix)
    torques = {tau1: 0, tau2: 0}
    bias = plain(-lagrange.forcing.subs(torques))
    gravity = bias.subs({s_u1: 0, s_u2: 0})
    q, qd = (s_q1, s_q2), (s_u1, s_u2)
    # Christoffel symbols of the first kind:
    # C_kj = sum_i (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) qd_i / 2
    coriolis = sp.Matrix(
        2,
        2,
        lambda k, j: sp.trigsimp(
            sp.expand(
                sum(
                    (mass[k, j].diff(q[i]) + mass[k, i].diff(q[j]) - mass[i, j].diff(q[k]))
                    * qd[i]
                    / 2
                    for i in range(2)
                )
            )
        ),
    )
    kinetic = plain(link1.kinetic_energy(ground) + link2.kinetic_energy(ground))
    potential = plain(link1.potential_energy + link2.potential_energy)
    points = {
        name: tuple(plain(point.pos_from(shoulder).dot(axis)) for axis in (ground.x, ground.y))
        for name, point in (("elbow", elbow), ("hand", hand), ("com1", com1), ("com2", com2))
    }
    params = dict(zip(PARAMETERS, (m1, m2, l1, l2, c1, c2, I1, I2, g)))
    return ArmEquations(
        q, qd, (tau1, tau2), params, mass, coriolis, gravity, bias, kinetic, potential, points
    )


class _Numeric(NamedTuple):
    mass: object
    coriolis: object
    gravity: object
    bias: object
    kinetic: object
    potential: object
    points: object


@functools.lru_cache(maxsize=None)
def _numeric() -> _Numeric:
    """numpy versions of :func:`equations`, built with ``lambdify`` once per process.

    Each function takes ``(q1, q2, qd1, qd2, *parameters)`` and returns a list of entries, some
    of which may be scalars (constant entries); :func:`_stack` broadcasts them.
    """
    import sympy as sp

    eq = equations()
    args = (*eq.q, *eq.qd, *(eq.params[p] for p in PARAMETERS))

    def fn(exprs):
        return sp.lambdify(args, list(exprs), modules="numpy", cse=True)

    return _Numeric(
        mass=fn(eq.mass_matrix),
        coriolis=fn(eq.coriolis_matrix),
        gravity=fn(eq.gravity),
        bias=fn(eq.bias),
        kinetic=fn([eq.kinetic_energy]),
        potential=fn([eq.potential_energy]),
        points=fn([c for name in ("elbow", "hand") for c in eq.points[name]]),
    )


def _stack(entries, shape, last):
    """Broadcast lambdify's entries to ``shape`` and stack them into trailing axes ``last``."""
    if not shape:  # one state: every entry is a scalar
        return np.array(entries, dtype=float).reshape(last)
    out = np.stack([np.broadcast_to(np.asarray(e, dtype=float), shape) for e in entries], -1)
    return out.reshape(shape + last)


def joints(name, value):
    """Validate a joint vector: a finite real array whose last axis holds one value per joint.

    Examples
    --------
    >>> joints("q", [0.1, 0.2]).shape
    (2,)
    >>> joints("q", [0.1, 0.2, 0.3])
    Traceback (most recent call last):
    ...
    ValueError: q must have a last axis of length 2 (one value per joint), got shape (3,)
    """
    arr = _validate.real_array(name, value)
    if arr.ndim == 0 or arr.shape[-1] != 2:
        raise ValueError(
            f"{name} must have a last axis of length 2 (one value per joint), got shape {arr.shape}"
        )
    return arr


@dataclass(frozen=True)
class TwoLinkArm:
    """A planar two-link arm: upper link on a fixed shoulder, lower link on the elbow.

    Parameters
    ----------
    m1, m2 : float
        Link masses (kg), > 0.
    l1, l2 : float
        Link lengths (m), > 0.
    links : {'rod', 'point'}
        ``'rod'``: uniform rods; ``'point'``: massless links carrying a point mass at their far end.
    g : float
        Gravitational acceleration (m/s^2), >= 0; 0 switches gravity off.

    Notes
    -----
    Angles are in radians, ``q1`` from the horizontal and ``q2`` relative to the upper link (see
    :mod:`pdlib.arm.dynamics`). Every method broadcasts over leading axes: ``q`` of shape
    ``(..., 2)`` gives matrices of shape ``(..., 2, 2)`` and vectors of shape ``(..., 2)``.

    Examples
    --------
    >>> arm = TwoLinkArm(m1=2.0, m2=1.5, l1=0.3, l2=0.35)
    >>> M = arm.mass_matrix([0.0, 0.0])
    >>> bool(M[0, 1] > 0)  # the elbow's inertia loads the shoulder: the joints are coupled
    True
    """

    m1: float = 2.0
    m2: float = 1.5
    l1: float = 0.3
    l2: float = 0.35
    links: str = "rod"
    g: float = 9.81

    def __post_init__(self):
        for name in ("m1", "m2", "l1", "l2"):
            value = _validate.positive(name, getattr(self, name))
            object.__setattr__(self, name, _validate.scalar(name, value))
        object.__setattr__(self, "g", _validate.scalar("g", _validate.nonnegative("g", self.g)))
        _validate.one_of("links", self.links, LINKS)

    @property
    def parameters(self) -> dict:
        """The values of :data:`PARAMETERS` for this arm (mass centres and inertias included)."""
        if self.links == "rod":
            c1, c2 = self.l1 / 2.0, self.l2 / 2.0
            i1, i2 = self.m1 * self.l1**2 / 12.0, self.m2 * self.l2**2 / 12.0
        else:
            c1, c2, i1, i2 = self.l1, self.l2, 0.0, 0.0
        return dict(zip(PARAMETERS, (self.m1, self.m2, self.l1, self.l2, c1, c2, i1, i2, self.g)))

    @functools.cached_property
    def _p(self):
        return tuple(self.parameters[p] for p in PARAMETERS)

    def mass_matrix_unchecked(self, q):
        """:meth:`mass_matrix` of a joint array; arguments trusted (caller-validated)."""
        shape = q.shape[:-1]
        return _stack(_numeric().mass(q[..., 0], q[..., 1], 0.0, 0.0, *self._p), shape, (2, 2))

    def _coriolis(self, q, qd):
        shape = np.broadcast_shapes(q.shape, qd.shape)[:-1]
        return _stack(
            _numeric().coriolis(q[..., 0], q[..., 1], qd[..., 0], qd[..., 1], *self._p),
            shape,
            (2, 2),
        )

    def gravity_torque_unchecked(self, q):
        """:meth:`gravity_torque` of a joint array; arguments trusted (caller-validated)."""
        shape = q.shape[:-1]
        return _stack(_numeric().gravity(q[..., 0], q[..., 1], 0.0, 0.0, *self._p), shape, (2,))

    def _bias(self, q, qd):
        shape = np.broadcast_shapes(q.shape, qd.shape)[:-1]
        return _stack(
            _numeric().bias(q[..., 0], q[..., 1], qd[..., 0], qd[..., 1], *self._p), shape, (2,)
        )

    def forward_dynamics_unchecked(self, q, qd, tau):
        """:meth:`forward_dynamics` of joint arrays; arguments trusted (caller-validated)."""
        mass = self.mass_matrix_unchecked(q)
        rhs = tau - self._bias(q, qd)
        return np.linalg.solve(mass, rhs[..., None])[..., 0]

    def inverse_dynamics_unchecked(self, q, qd, qdd):
        """:meth:`inverse_dynamics` of joint arrays; arguments trusted (caller-validated)."""
        return _matvec(self.mass_matrix_unchecked(q), qdd) + self._bias(q, qd)

    def _energy(self, q, qd):
        n = _numeric()
        shape = np.broadcast_shapes(q.shape, qd.shape)[:-1]
        args = (q[..., 0], q[..., 1], qd[..., 0], qd[..., 1], *self._p)
        return _stack(n.kinetic(*args), shape, ()) + _stack(n.potential(*args), shape, ())

    def mass_matrix(self, q):
        """Mass matrix :math:`M(q)` (kg m^2), shape ``(..., 2, 2)``: symmetric positive definite.

        Examples
        --------
        >>> M = TwoLinkArm(links="point", m1=1.0, m2=1.0, l1=1.0, l2=1.0).mass_matrix([0.0, 0.0])
        >>> M.tolist()  # [[m1 l1^2 + m2 (2 l1)^2, m2 l2 (l2 + l1)], [., m2 l2^2]] when straight
        [[5.0, 2.0], [2.0, 1.0]]
        """
        return self.mass_matrix_unchecked(joints("q", q))

    def coriolis_matrix(self, q, qd):
        """Coriolis and centrifugal matrix :math:`C(q, \\dot q)`, shape ``(..., 2, 2)``.

        With this factorisation :math:`\\dot M - 2C` is skew-symmetric.

        Examples
        --------
        >>> C = TwoLinkArm().coriolis_matrix([0.3, 0.0], [1.0, 0.0])  # straight elbow: sin q2 = 0
        >>> bool(np.all(C == 0))
        True
        """
        return self._coriolis(joints("q", q), joints("qd", qd))

    def gravity_torque(self, q):
        """Gravity term :math:`G(q)` (N m): torques that hold the arm still at ``q``, ``(..., 2)``.

        Examples
        --------
        >>> TwoLinkArm().gravity_torque([-np.pi / 2, 0.0]).round(12).tolist()  # hanging down
        [0.0, 0.0]
        """
        return self.gravity_torque_unchecked(joints("q", q))

    def bias(self, q, qd):
        """:math:`C(q,\\dot q)\\dot q + G(q)` (N m), shape ``(..., 2)``.

        Examples
        --------
        >>> arm = TwoLinkArm()
        >>> bool(np.allclose(arm.bias([0.1, 0.2], [0.0, 0.0]), arm.gravity_torque([0.1, 0.2])))
        True
        """
        q, qd = joints("q", q), joints("qd", qd)
        return self._bias(q, qd)

    def forward_dynamics(self, q, qd, tau):
        """Joint accelerations :math:`\\ddot q = M^{-1}(\\tau - C\\dot q - G)` (rad/s^2).

        Examples
        --------
        >>> arm = TwoLinkArm()
        >>> q = np.array([0.4, 0.7])
        >>> arm.forward_dynamics(q, [0.0, 0.0], arm.gravity_torque(q)).round(12).tolist()
        [0.0, 0.0]
        """
        q, qd, tau = joints("q", q), joints("qd", qd), joints("tau", tau)
        return self.forward_dynamics_unchecked(q, qd, tau)

    def inverse_dynamics(self, q, qd, qdd):
        """Joint torques :math:`\\tau = M\\ddot q + C\\dot q + G` (N m) that produce ``qdd``.

        Examples
        --------
        >>> arm = TwoLinkArm()
        >>> tau = arm.inverse_dynamics([0.4, 0.7], [1.0, -2.0], [3.0, 0.5])
        >>> arm.forward_dynamics([0.4, 0.7], [1.0, -2.0], tau).round(12).tolist()
        [3.0, 0.5]
        """
        q, qd, qdd = joints("q", q), joints("qd", qd), joints("qdd", qdd)
        return self.inverse_dynamics_unchecked(q, qd, qdd)

    def kinetic_energy(self, q, qd):
        """Kinetic energy :math:`\\tfrac12 \\dot q^T M(q) \\dot q` (J), shape ``(...)``.

        Examples
        --------
        >>> float(TwoLinkArm().kinetic_energy([0.0, 0.0], [0.0, 0.0]))
        0.0
        """
        q, qd = joints("q", q), joints("qd", qd)
        shape = np.broadcast_shapes(q.shape, qd.shape)[:-1]
        return _stack(
            _numeric().kinetic(q[..., 0], q[..., 1], qd[..., 0], qd[..., 1], *self._p), shape, ()
        )

    def potential_energy(self, q):
        """Gravitational potential energy (J) relative to the shoulder's height, shape ``(...)``.

        Examples
        --------
        >>> float(TwoLinkArm().potential_energy([0.0, 0.0]))  # horizontal arm: at shoulder height
        0.0
        """
        q = joints("q", q)
        return _stack(
            _numeric().potential(q[..., 0], q[..., 1], 0.0, 0.0, *self._p), q.shape[:-1], ()
        )

    def energy(self, q, qd):
        """Total mechanical energy (J), conserved by the free arm (no torque).

        Examples
        --------
        >>> arm = TwoLinkArm()
        >>> float(arm.energy([0.0, 0.0], [0.0, 0.0]))
        0.0
        """
        return self._energy(joints("q", q), joints("qd", qd))

    def joint_positions(self, q):
        """Shoulder, elbow and hand positions (m), shape ``(..., 3, 2)``, for drawing the arm.

        Examples
        --------
        >>> TwoLinkArm(l1=0.3, l2=0.35).joint_positions([0.0, 0.0]).round(12).tolist()
        [[0.0, 0.0], [0.3, 0.0], [0.65, 0.0]]
        """
        return self._joint_positions(joints("q", q))

    def _joint_positions(self, q):
        shape = q.shape[:-1]
        ex, ey, hx, hy = _numeric().points(q[..., 0], q[..., 1], 0.0, 0.0, *self._p)
        pts = _stack([0.0, 0.0, ex, ey, hx, hy], shape, (3, 2))
        return pts


def _matvec(mat, vec):
    """Stacked ``mat @ vec`` for (..., 2, 2) and (..., 2)."""
    return np.einsum("...ij,...j->...i", mat, vec)
