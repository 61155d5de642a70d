"""Finger forces: the contact forces a closed hand must apply to hold an object, and the joint and
actuator efforts they take.

The grasp-force problem (:func:`graspplan.grasp.grasp_forces`) gives contact forces inside the
friction cones that balance a load (the object's weight times a safety factor) with every normal
force at least a chosen squeeze, the smallest largest normal force among them. Contact c pushes on
the object with the world force f_c (and, for a soft finger, the moment m_c about its normal) at
the point p_c of finger link l_c. By virtual work the hand joints must exert

    tau_q = sum_c J_c^T [f_c; m_c]        (J_c: :meth:`graspplan.robot.hand.Hand.point_jacobian`)

and, since q_hand = coupling @ u, the actuators the generalised forces tau_u = coupling^T tau_q.

Actuator efforts are stated as the simulated hardware takes them (:mod:`graspplan.sim.world`):
actuator k's motor, at effort e_k, drives each joint j it moves with r_jk e_k, and the rigid
coupling adds these up to the generalised force (sum_j r_jk^2) e_k along u_k. The effort that
holds the grasp is therefore e_k = |tau_u_k| / sum_j r_jk^2 (|tau_u_k| itself for an actuator
driving one joint with ratio 1, as on a fully actuated hand), and a grasp that needs more than
the hand can give (some e_k above :func:`graspplan.sim.world.actuator_effort_limits`) does not
hold; the margin 1 - max_k e_k / limit_k says by how much it does.

Minimising the largest normal force drives the least loaded contacts to the edge of their friction
cones (every tangential force at mu times its normal force), where any difference between the plan
and the hand that runs it (a contact a millimetre off, a little less friction) starts a slip; the
forces are therefore solved with the contacts' friction scaled by ``friction_scale`` (< 1), so that
each stays that far inside its true cone. The fingers' own weight is not
counted. :func:`squeeze_effort` turns a plan's efforts into the physics verdict's per-actuator
squeeze (:func:`graspplan.sim.validate_grasp`'s ``squeeze_effort``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from graspplan.errors import InputError
from graspplan.ranges import FRICTION_SCALE, check_value
from graspplan.sim.schedule import closing_directions


@dataclass(frozen=True, eq=False)
class FingerForces:
    """What holding a load takes of a closed hand (world frame).

    Attributes:
        feasible: whether forces inside the (linearised) friction cones, each normal force at least
            the squeeze, balance the load; when False the arrays below are zeros.
        positions: (k, 3) contact points [m]; normals: (k, 3) unit inward normals; links: (k,)
            the finger link touching at each.
        contact_forces: (k, 3) the force each finger applies to the object [N].
        contact_moments: (k, 3) the moment each applies about its contact normal [N m] (soft
            fingers; zeros for point contacts).
        joint_torques: (len(hand.joint_names),) tau_q [N m, or N for prismatic joints].
        generalised_efforts: (n_actuated,) tau_u = coupling^T tau_q, signed along +u [N m or N].
        actuator_efforts: (n_actuated,) e_k = |tau_u_k| / sum_j r_jk^2 >= 0, the effort each
            actuator's motor must exert (the sim's convention, see the module docstring).
        effort_limits: (n_actuated,) each actuator's effort limit [N m or N], same convention.
    """

    feasible: bool
    positions: np.ndarray
    normals: np.ndarray
    links: tuple[str, ...]
    contact_forces: np.ndarray
    contact_moments: np.ndarray
    joint_torques: np.ndarray
    generalised_efforts: np.ndarray
    actuator_efforts: np.ndarray
    effort_limits: np.ndarray

    @property
    def effort_margin(self) -> float:
        """1 - max_k e_k / limit_k (1: no effort needed, < 0: beyond the hand); -inf when
        infeasible."""
        if not self.feasible:
            return -np.inf
        return float(1.0 - np.max(self.actuator_efforts / self.effort_limits, initial=0.0))

    @property
    def within_limits(self) -> bool:
        """Whether the hand can apply these forces (feasible and every actuator within its limit)."""
        return self.feasible and self.effort_margin >= 0.0


def finger_forces(hand, u: np.ndarray, T_world_palm: np.ndarray, hand_contacts: Sequence, grasp_contacts: Sequence,
                  load_wrench: np.ndarray, *, center_of_mass: np.ndarray, torque_scale: float | None = None,
                  squeeze: float = 0.0, effort_limits: np.ndarray, friction_scale: float = 1.0,
                  squeezing: np.ndarray | None = None) -> FingerForces:
    """The forces and efforts with which a closed hand holds ``load_wrench``.

    Args:
        hand: the :class:`graspplan.robot.hand.Hand`.
        u: (n_actuated,) closed hand coordinates; T_world_palm: (4, 4).
        hand_contacts: the closing's :class:`~graspplan.robot.hand.HandContact` list (links).
        grasp_contacts: the same contacts as :class:`graspplan.grasp.Contact` (model, friction).
        load_wrench: (6,) external wrench on the object [N, N m about ``center_of_mass``], e.g.
            the weight times a safety factor; or (L, 6) load cases, all of which the grasp must
            hold: the contact forces and joint torques are those of the first case, the actuator
            efforts the largest over all cases (what holds against every one).
        center_of_mass: (3,) world [m]; torque_scale: [m] (see :func:`graspplan.grasp.grasp_forces`).
        squeeze: least normal force of every contact [N] (the internal squeeze).
        effort_limits: (n_actuated,) > 0, the actuators' limits [N m or N]
            (:func:`graspplan.sim.world.actuator_effort_limits`).
        friction_scale: in (0, 1]: the forces are solved with every contact's friction (and
            torsional friction) times this, so each tangential force is at most ``friction_scale``
            times the most its cone allows (a margin against slip; 1: none).
        squeezing: None: each load case is solved on its own (every joint takes whatever torque
            its case needs, as under position control). Else (n_actuated,) bool, the actuators
            that squeeze at one constant effort, as the physics verdict's fingers do
            (:func:`graspplan.sim.schedule.squeezing_actuators`; the others hold their positions):
            the cases are solved together (:func:`_shared_squeeze`) so that one effort e_k >= 0
            along each squeezing actuator's closing direction balances the first case exactly and
            is at least what each other case needs there, with the smallest largest normal force
            over the cases.

    Raises:
        InputError: contact lists of different lengths, a limit that is not positive or a friction
            scale outside (0, 1].
    """
    if len(hand_contacts) != len(grasp_contacts):
        raise InputError(f"{len(hand_contacts)} hand contacts but {len(grasp_contacts)} grasp contacts",
                         field="grasp_contacts")
    limits = np.array(effort_limits, dtype=float)
    if limits.shape != (hand.n_actuated,) or not np.all(limits > 0):
        raise InputError(f"expected {hand.n_actuated} limits > 0, got {limits}", field="effort_limits")
    friction_scale = check_value(friction_scale, FRICTION_SCALE, field="friction_scale")
    grasp_contacts = [dataclasses.replace(c, friction=c.friction * friction_scale,
                                          torsional_friction=c.torsional_friction * friction_scale)
                      for c in grasp_contacts]
    loads = np.atleast_2d(np.asarray(load_wrench, dtype=float))
    k = len(grasp_contacts)
    positions = np.array([c.position for c in grasp_contacts], dtype=float).reshape(k, 3)
    normals = np.array([c.normal for c in grasp_contacts], dtype=float).reshape(k, 3)
    links = tuple(c.link for c in hand_contacts)
    jacobians = [hand.point_jacobian(u, T_world_palm, link, p) for link, p in zip(links, positions)]
    coupling = np.asarray(hand.coupling, dtype=float)
    if squeezing is None or k == 0:
        cases = [_one_load(grasp_contacts, normals, jacobians, coupling, load, center_of_mass, torque_scale, squeeze)
                 for load in loads]
    else:
        squeezing = np.asarray(squeezing, dtype=bool)
        if squeezing.shape != (hand.n_actuated,):
            raise InputError(f"expected {hand.n_actuated} flags, got shape {squeezing.shape}", field="squeezing")
        cases = _shared_squeeze(grasp_contacts, normals, jacobians, coupling, loads, center_of_mass, torque_scale,
                                squeeze, squeezing, closing_directions(hand))
    feasible = all(case[0] for case in cases)
    _, forces, moments, tau_q, tau_u = cases[0]
    efforts = np.max([np.abs(case[4]) for case in cases], axis=0) / np.sum(coupling**2, axis=0)
    for array in (positions, normals, forces, moments, tau_q, tau_u, efforts, limits):
        array.setflags(write=False)
    return FingerForces(feasible, positions, normals, links, forces, moments, tau_q, tau_u, efforts, limits)


def _local_to_efforts(grasp_contacts, normals, jacobians):
    """(n_joints, m) matrix B_q with tau_q = B_q f for the contacts' stacked local force components f
    (m,) in the grasp matrix's axes (n, t1, t2[, torsion about n]) (``jacobians``: each contact's
    (6, n_joints) point Jacobian), and the world (force, moment) maps per contact: a list of
    (F (3, c), M (3, c)) with f_world = F f_c, m_world = M f_c."""
    from graspplan.grasp import tangent_bases

    tangents = tangent_bases(normals)
    blocks, maps = [], []
    for c, (contact, J) in enumerate(zip(grasp_contacts, jacobians)):
        F, M = np.zeros((3, contact.components)), np.zeros((3, contact.components))
        F[:, 0] = normals[c]
        if contact.model != "frictionless":
            F[:, 1], F[:, 2] = tangents[c, 0], tangents[c, 1]
        if contact.model == "soft_finger":
            M[:, 3] = normals[c]
        blocks.append(J[:3].T @ F + J[3:].T @ M)
        maps.append((F, M))
    return np.hstack(blocks), maps


def _shared_squeeze(grasp_contacts, normals, jacobians, coupling, loads, center_of_mass, torque_scale, squeeze,
                    squeezing, directions):
    """Per load case (feasible, world forces (k, 3), moments (k, 3), tau_q, tau_u), solved together
    so that one effort per squeezing actuator balances the first case exactly and suffices for the
    others.

    A squeezing actuator's motor closes towards its limit at a constant effort bound (the physics
    verdict's squeeze), so it applies d_k e_k sum_j r_jk^2 along u_k whatever the load; the other
    actuators hold their positions and take what the forces need. Independently solved cases
    disagree on e_k, and the largest of them per actuator is a squeeze that balances none of the
    cases: measured on shelf / panda_salisbury, seed 4, the second finger pushed twice what the
    weight straight down needs and the duck turned 14.8 deg in the hand during the lift. With the
    efforts equal in every case, a three-fingertip grasp has one set of forces per case and e, and
    no e kept the forces of all six gravity directions inside the cones on any tested grasp; so the
    first case (the weight straight down, the lift) is balanced by exactly the squeeze, and each
    other case needs at most that effort at the squeezing actuators (as the largest-over-cases rule
    asked). The linear programme, over the local forces f_i of every case i, the efforts e (>= 0)
    and s, as :func:`graspplan.grasp.grasp_forces` for one case:

        minimise s  subject to  G f_i = -w_i,  f_i in the (linearised) cones,
                                squeeze <= every normal force <= s,
                                d_k (B f_0)_k = r2_k e_k,  |(B f_i)_k| <= r2_k e_k (i > 0)
                                                                  for each squeezing actuator k,

    with B = coupling^T B_q (tau_u = B f), d_k the actuator's closing direction and r2_k =
    sum_j r_jk^2 (the module docstring's effort convention). Infeasible: every case False.
    """
    from scipy.optimize import linprog

    from graspplan.errors import SolverError
    from graspplan.grasp import WrenchFrame, check_contacts, component_slices
    from graspplan.grasp.grasp_forces import cone_rows
    from graspplan.grasp.grasp_matrix import grasp_matrix_in_frame

    contacts = check_contacts(grasp_contacts)
    frame = WrenchFrame.for_contacts(contacts, center_of_mass, torque_scale)
    G = grasp_matrix_in_frame(contacts, frame)
    slices = component_slices(contacts)
    B_q, maps = _local_to_efforts(contacts, normals, jacobians)
    B = coupling.T @ B_q
    r2 = np.sum(coupling**2, axis=0)
    m, n_cases = G.shape[1], len(loads)
    squeezers = np.flatnonzero(squeezing & (directions != 0.0))
    n_vars = n_cases * m + len(squeezers) + 1
    e_col, s_col = n_cases * m + np.arange(len(squeezers)), n_vars - 1
    cones = np.vstack([np.pad(cone_rows(c, 8), ((0, 0), (s.start, m - s.stop))) for c, s in zip(contacts, slices)])
    eq_rows, eq_rhs, ub_rows = [], [], []
    for i, load in enumerate(loads):
        f = slice(i * m, (i + 1) * m)
        rows = np.zeros((G.shape[0], n_vars))
        rows[:, f] = G
        eq_rows.append(rows)
        eq_rhs.append(-frame.scale_wrench(load))
        rows = np.zeros((len(squeezers), n_vars))
        rows[:, f] = directions[squeezers, None] * B[squeezers]
        rows[np.arange(len(squeezers)), e_col] = -r2[squeezers]
        if i == 0:
            eq_rows.append(rows)
            eq_rhs.append(np.zeros(len(squeezers)))
        else:
            ub_rows.append(rows)
            mirrored = rows.copy()
            mirrored[:, f] *= -1.0
            ub_rows.append(mirrored)
        rows = np.zeros((cones.shape[0], n_vars))
        rows[:, f] = cones
        ub_rows.append(rows)
        rows = np.zeros((len(slices), n_vars))
        rows[np.arange(len(slices)), [i * m + s.start for s in slices]] = 1.0
        rows[:, s_col] = -1.0
        ub_rows.append(rows)
    bounds = [(None, None)] * n_vars
    for i in range(n_cases):
        for s in slices:
            bounds[i * m + s.start] = (squeeze, None)
    for column in e_col:
        bounds[column] = (0.0, None)
    cost = np.zeros(n_vars)
    cost[s_col] = 1.0
    A_ub, A_eq, b_eq = np.vstack(ub_rows), np.vstack(eq_rows), np.concatenate(eq_rhs)
    result = linprog(cost, A_ub=A_ub, b_ub=np.zeros(A_ub.shape[0]), A_eq=A_eq, b_eq=b_eq, bounds=bounds,
                     method="highs")
    if result.status == 4:  # numerical difficulties at the border of feasibility: the interior-point method decides
        result = linprog(cost, A_ub=A_ub, b_ub=np.zeros(A_ub.shape[0]), A_eq=A_eq, b_eq=b_eq, bounds=bounds,
                         method="highs-ipm")
    k = len(contacts)
    if result.status == 2:
        zeros = np.zeros(B_q.shape[0])
        return [(False, np.zeros((k, 3)), np.zeros((k, 3)), zeros, coupling.T @ zeros)] * n_cases
    if result.status != 0:
        raise SolverError(f"shared-squeeze LP failed: {result.message}")
    cases = []
    for i in range(n_cases):
        f = result.x[i * m:(i + 1) * m]
        forces = np.array([F @ f[s] for (F, _), s in zip(maps, slices)])
        moments = np.array([M @ f[s] for (_, M), s in zip(maps, slices)])
        tau_q = B_q @ f
        cases.append((True, forces, moments, tau_q, coupling.T @ tau_q))
    return cases


def _one_load(grasp_contacts, normals, jacobians, coupling, load, center_of_mass, torque_scale, squeeze):
    """(feasible, world forces (k, 3), moments (k, 3), tau_q, tau_u) for one load wrench."""
    from graspplan.grasp import grasp_forces

    k = len(grasp_contacts)
    solution = grasp_forces(grasp_contacts, load, min_normal_force=squeeze, center_of_mass=center_of_mass,
                            torque_scale=torque_scale)
    B_q, maps = _local_to_efforts(grasp_contacts, normals, jacobians)
    if not solution.feasible:
        tau_q = np.zeros(B_q.shape[0])
        return False, np.zeros((k, 3)), np.zeros((k, 3)), tau_q, coupling.T @ tau_q
    forces = np.array([F @ local for (F, _), local in zip(maps, solution.forces)])
    moments = np.array([M @ local for (_, M), local in zip(maps, solution.forces)])
    tau_q = B_q @ np.concatenate(solution.forces)
    return True, forces, moments, tau_q, coupling.T @ tau_q


def squeeze_effort(actuator_efforts: np.ndarray, effort_limits: np.ndarray) -> np.ndarray:
    """(n_actuated,) the effort each hand actuator squeezes with in the physics verdict when the
    hand applies a plan's finger forces [N m or N]: the plan's effort e_k (a grasp's
    ``actuator_efforts``) where its forces load the actuator, the actuator's limit where they do
    not (e_k = 0: the grasp asks nothing of that motor, which then only holds its finger's pose,
    and the verdict takes no bound of 0); at most the limit.

    Raises:
        InputError: arrays of different shapes, a negative or non-finite effort, a limit <= 0.
    """
    efforts = np.asarray(actuator_efforts, dtype=float)
    limits = np.asarray(effort_limits, dtype=float)
    if efforts.shape != limits.shape or efforts.ndim != 1:
        raise InputError(f"expected {limits.size} efforts, got shape {efforts.shape}", field="actuator_efforts")
    if not np.all(np.isfinite(efforts)) or np.any(efforts < 0.0):
        raise InputError(f"expected finite efforts >= 0, got {efforts.tolist()}", field="actuator_efforts")
    if not np.all(limits > 0.0):
        raise InputError(f"expected limits > 0, got {limits.tolist()}", field="effort_limits")
    return np.where(efforts > 0.0, np.minimum(efforts, limits), limits)
