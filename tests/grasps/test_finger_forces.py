"""Finger forces: the hand Jacobian against finite differences of finger points, tau = J^T f against
the virtual work of the contact forces, equilibrium of the object, the coupling to actuators."""

import numpy as np
import pytest
import trimesh

from graspplan.errors import InputError
from graspplan.grasps.finger_forces import finger_forces, squeeze_effort
from graspplan.robot import load_robot

HANDS = ["panda_gripper", "panda_barrett", "panda_allegro", "panda_salisbury"]


def point_on(hand, u, T_world_palm, link, p_link):
    """World position of the point p_link (3,) fixed in ``link``'s frame."""
    T = hand.link_transforms(u, T_world_palm)[hand.link_names.index(link)]
    return T[:3, :3] @ p_link + T[:3, 3]


@pytest.mark.parametrize("name", HANDS)
def test_point_jacobian_matches_finite_differences_of_fingertip_positions(name):
    robot = load_robot(name)
    hand = robot.hand
    rng = np.random.default_rng(11)
    T_world_palm = np.eye(4)
    T_world_palm[:3, 3] = [0.3, -0.1, 0.4]
    h = 1e-6
    for _ in range(3):
        u = rng.uniform(hand.u_lower, hand.u_upper)
        q = hand.expand(u)
        for finger in hand.fingers:
            link = finger.link_names[-1]
            p_link = rng.normal(scale=0.01, size=3)
            p = point_on(hand, u, T_world_palm, link, p_link)
            J = hand.point_jacobian(u, T_world_palm, link, p)
            for j in range(len(hand.joint_names)):
                dq = np.zeros(len(q))
                dq[j] = h
                # move each joint alone (coupled joints too), through the hand's kinematic tree
                T_plus = hand._tree.link_transforms(q + dq, T_world_palm)[hand.link_names.index(link)]
                T_minus = hand._tree.link_transforms(q - dq, T_world_palm)[hand.link_names.index(link)]
                v = (T_plus[:3, :3] @ p_link + T_plus[:3, 3] - T_minus[:3, :3] @ p_link - T_minus[:3, 3]) / (2 * h)
                np.testing.assert_allclose(J[:3, j], v, atol=1e-6)


def closed_salisbury_grasp(radius=0.03):
    """The Salisbury hand closed from its wide pre-shape on an upright cylinder under the palm."""
    robot = load_robot("panda_salisbury")
    hand = robot.hand
    cylinder = trimesh.creation.cylinder(radius=radius, height=0.12, sections=64)
    T_world_obj = np.eye(4)
    T_world_obj[2, 3] = 0.06
    T_world_palm = np.eye(4)
    T_world_palm[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T_world_palm[2, 3] = 0.145
    closing = hand.close_until_contact(T_world_palm, hand.preshapes["wide"], cylinder, T_world_obj)
    return robot, closing, T_world_palm, T_world_obj


def test_joint_torques_are_the_virtual_work_of_the_contact_forces():
    """tau_j = sum_c f_c . dp_c/dq_j with p_c fixed in its link, by finite differences of the
    contact points: the torques J^T f the grasp needs, found independently of the Jacobian."""
    from graspplan.sim.world import actuator_effort_limits

    robot, closing, T_world_palm, T_world_obj = closed_salisbury_grasp()
    hand = robot.hand
    contacts = closing.contacts
    assert len({c.finger for c in contacts}) == 3
    grasp_contacts = [c.to_grasp_contact("point_friction", friction=0.5) for c in contacts]
    load = np.array([0.0, 0.0, -2.0 * 9.81 * 0.2, 0.0, 0.0, 0.0])
    forces = finger_forces(hand, closing.u, T_world_palm, contacts, grasp_contacts, load,
                           center_of_mass=T_world_obj[:3, 3], squeeze=0.5,
                           effort_limits=actuator_effort_limits(robot))
    assert forces.feasible
    q = hand.expand(closing.u)
    rows = [hand.link_names.index(c.link) for c in contacts]
    T0 = hand._tree.link_transforms(q, T_world_palm)
    p_link = [np.linalg.inv(T0[r]) @ np.r_[c.position, 1.0] for r, c in zip(rows, contacts)]
    h = 1e-6
    expected = np.zeros(len(q))
    for j in range(len(q)):
        dq = np.zeros(len(q))
        dq[j] = h
        Tp, Tm = hand._tree.link_transforms(q + dq, T_world_palm), hand._tree.link_transforms(q - dq, T_world_palm)
        for r, p, f in zip(rows, p_link, forces.contact_forces):
            expected[j] += f @ ((Tp[r] @ p)[:3] - (Tm[r] @ p)[:3]) / (2 * h)
    np.testing.assert_allclose(forces.joint_torques, expected, atol=1e-7)
    assert np.max(np.abs(expected)) > 0.05  # a real load: the comparison is not of zeros
    # fully actuated: each actuator's effort is its joint's torque
    np.testing.assert_allclose(forces.generalised_efforts, forces.joint_torques)
    np.testing.assert_allclose(forces.actuator_efforts, np.abs(forces.joint_torques))


def test_contact_forces_balance_the_load_and_respect_friction_and_the_squeeze():
    from graspplan.sim.world import actuator_effort_limits

    robot, closing, T_world_palm, T_world_obj = closed_salisbury_grasp()
    hand = robot.hand
    com = T_world_obj[:3, 3]
    grasp_contacts = [c.to_grasp_contact("point_friction", friction=0.5) for c in closing.contacts]
    load = np.array([1.0, -2.0, -4.0, 0.01, 0.02, -0.01])
    squeeze = 0.8
    forces = finger_forces(hand, closing.u, T_world_palm, closing.contacts, grasp_contacts, load, center_of_mass=com,
                           squeeze=squeeze, effort_limits=actuator_effort_limits(robot))
    f, p, n = forces.contact_forces, forces.positions, forces.normals
    np.testing.assert_allclose(f.sum(axis=0) + load[:3], 0.0, atol=1e-6)
    np.testing.assert_allclose(np.cross(p - com, f).sum(axis=0) + load[3:], 0.0, atol=1e-6)
    normal = np.sum(f * n, axis=1)
    tangential = np.linalg.norm(f - normal[:, None] * n, axis=1)
    assert np.all(normal >= squeeze - 1e-6)
    assert np.all(tangential <= 0.5 * normal + 1e-6)


def test_a_friction_scale_keeps_every_contact_force_inside_its_cone_by_that_margin():
    from graspplan.sim.world import actuator_effort_limits

    robot, closing, T_world_palm, T_world_obj = closed_salisbury_grasp()
    hand, mu = robot.hand, 0.5
    com = T_world_obj[:3, 3]
    grasp_contacts = [c.to_grasp_contact("point_friction", friction=mu) for c in closing.contacts]
    load = np.array([0.0, 0.0, -4.9, 0.0, 0.0, 0.0])  # 2 x the weight of a 0.25 kg object

    def solve(scale):
        forces = finger_forces(hand, closing.u, T_world_palm, closing.contacts, grasp_contacts, load,
                               center_of_mass=com, squeeze=1.0, effort_limits=actuator_effort_limits(robot),
                               friction_scale=scale)
        f, n = forces.contact_forces, forces.normals
        normal = np.sum(f * n, axis=1)
        ratio = np.linalg.norm(f - normal[:, None] * n, axis=1) / normal
        np.testing.assert_allclose(f.sum(axis=0) + load[:3], 0.0, atol=1e-6)  # still holds the load
        return forces, normal, ratio

    _, normal_edge, ratio_edge = solve(1.0)
    # the least-squeeze solution leans on friction up to the cone's edge (the inscribed pyramid's
    # edge lies between mu cos(pi/8) and mu)
    assert ratio_edge.max() >= mu * np.cos(np.pi / 8) - 1e-6
    forces, normal, ratio = solve(0.7)
    assert np.all(ratio <= 0.7 * mu + 1e-6)  # 30% inside every cone
    assert normal.sum() > normal_edge.sum()  # which takes more squeeze
    assert forces.actuator_efforts.max() > 0.0
    for bad in (0.0, 1.5):
        with pytest.raises(InputError, match="friction_scale"):
            solve(bad)


def test_coupled_actuators_take_the_virtual_work_of_their_joints():
    """The Barrett finger: one motor, proximal ratio 1, distal 48/140. tau_u = tau_prox + r tau_dist
    (the power of the joints), and the motor effort in the sim's convention is tau_u / (1 + r^2)."""
    from graspplan.robot.hand import HandContact

    robot = load_robot("panda_barrett")
    hand = robot.hand
    u = np.array([0.0, 0.6, 0.6, 0.6])
    T_palm = hand.link_transforms(u, np.eye(4))
    tip = T_palm[hand.link_names.index("bh_f1_dist")] @ np.array([0.0, 0.0, 0.05, 1.0])
    contact = HandContact(position=tip[:3], normal=np.array([0.0, 0.0, -1.0]), link="bh_f1_dist", finger="f1")
    J = hand.point_jacobian(u, np.eye(4), "bh_f1_dist", tip[:3])
    f = np.array([0.0, 0.0, -3.0])  # pushing straight down on the object: one frictionless contact holding 3 N up
    from graspplan.grasp import Contact

    grasp_contact = Contact(position=tip[:3], normal=[0.0, 0.0, -1.0])
    forces = finger_forces(hand, u, np.eye(4), [contact], [grasp_contact], np.array([0.0, 0.0, 3.0, 0.0, 0.0, 0.0]),
                           center_of_mass=tip[:3], torque_scale=0.1, effort_limits=np.full(4, 10.0))
    np.testing.assert_allclose(forces.contact_forces[0], f, atol=1e-9)
    tau_q = J[:3].T @ f
    prox, dist = (hand.joint_names.index(f"bh_f1_{k}_joint") for k in ("prox", "dist"))
    r = hand.coupling[dist, 1]
    assert r == pytest.approx(48 / 140, abs=1e-5)
    np.testing.assert_allclose(forces.joint_torques, tau_q, atol=1e-12)
    assert forces.generalised_efforts[1] == pytest.approx(tau_q[prox] + r * tau_q[dist])
    assert forces.actuator_efforts[1] == pytest.approx(abs(tau_q[prox] + r * tau_q[dist]) / (1 + r**2))
    assert forces.generalised_efforts[2] == 0.0 and forces.generalised_efforts[3] == 0.0  # the other fingers
    assert forces.within_limits and forces.effort_margin == pytest.approx(1 - forces.actuator_efforts[1] / 10.0)
    weak = finger_forces(hand, u, np.eye(4), [contact], [grasp_contact], np.array([0.0, 0.0, 3.0, 0.0, 0.0, 0.0]),
                         center_of_mass=tip[:3], torque_scale=0.1, effort_limits=np.full(4, 0.5 * forces.actuator_efforts[1]))
    assert not weak.within_limits and weak.effort_margin == pytest.approx(-1.0)


def test_several_load_cases_take_the_largest_effort_and_must_all_be_held():
    from graspplan.sim.world import actuator_effort_limits

    robot, closing, T_world_palm, T_world_obj = closed_salisbury_grasp()
    hand = robot.hand
    grasp_contacts = [c.to_grasp_contact("point_friction", friction=0.5) for c in closing.contacts]
    down = np.array([0.0, 0.0, -3.0, 0.0, 0.0, 0.0])
    sideways = np.array([3.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    kwargs = dict(center_of_mass=T_world_obj[:3, 3], squeeze=0.5, effort_limits=actuator_effort_limits(robot))
    each = [finger_forces(hand, closing.u, T_world_palm, closing.contacts, grasp_contacts, w, **kwargs)
            for w in (down, sideways)]
    both = finger_forces(hand, closing.u, T_world_palm, closing.contacts, grasp_contacts, np.array([down, sideways]),
                         **kwargs)
    np.testing.assert_allclose(both.contact_forces, each[0].contact_forces)
    np.testing.assert_allclose(both.actuator_efforts, np.maximum(each[0].actuator_efforts, each[1].actuator_efforts))
    assert both.feasible and both.effort_margin == pytest.approx(min(e.effort_margin for e in each))


def test_squeeze_effort_is_the_plans_effort_where_the_forces_load_an_actuator():
    """Loaded actuators squeeze with the plan's effort (capped at the limit), unloaded ones hold
    their finger at the limit (the verdict takes no zero bound)."""
    limits = np.array([0.7, 0.7, 2.0, 1.5])
    planned = np.array([0.35, 0.0, 2.5, 1e-3])
    np.testing.assert_array_equal(squeeze_effort(planned, limits), [0.35, 0.7, 2.0, 1e-3])
    for bad, field in (([0.1, 0.1, 0.1], "actuator_efforts"), ([0.1, -0.1, 0.1, 0.1], "actuator_efforts"),
                       ([0.1, np.nan, 0.1, 0.1], "actuator_efforts")):
        with pytest.raises(InputError) as info:
            squeeze_effort(np.array(bad), limits)
        assert info.value.field == field
    with pytest.raises(InputError) as info:
        squeeze_effort(planned, np.array([0.7, 0.0, 2.0, 1.5]))
    assert info.value.field == "effort_limits"


SIX = np.array([[0, 0, -1], [0, 0, 1], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], dtype=float)


def fixed_squeeze_equations(hand, u, T_world_palm, contacts, com, load, squeezing, efforts):
    """(A, b): A f = b for the world contact forces f (3 k,) with which the grasp holds ``load``
    (6,) when each squeezing actuator pushes closed at its effort (the physics verdict's fingers)
    and the other joints hold: the object's equilibrium and the squeezers' torques, written
    directly in world coordinates, independently of the LP's local axes and scaling."""
    from graspplan.sim.schedule import closing_directions

    coupling = np.asarray(hand.coupling, dtype=float)
    r2 = np.sum(coupling**2, axis=0)
    d = closing_directions(hand)
    squeezers = np.flatnonzero(squeezing)
    k = len(contacts)
    A = np.zeros((6 + len(squeezers), 3 * k))
    for c, contact in enumerate(contacts):
        A[:3, 3 * c:3 * c + 3] = np.eye(3)
        arm = contact.position - com
        A[3:6, 3 * c:3 * c + 3] = np.array([[0, -arm[2], arm[1]], [arm[2], 0, -arm[0]], [-arm[1], arm[0], 0]])
        J = hand.point_jacobian(u, T_world_palm, contact.link, contact.position)
        A[6:, 3 * c:3 * c + 3] = (coupling.T @ J[:3].T)[squeezers]
    return A, np.concatenate([-load, d[squeezers] * r2[squeezers] * efforts[squeezers]])


def least_slip(A, b, normals, mu):
    """The smallest, over the solutions f of A f = b, of the largest |f_t| / (mu f_n) (> 1: every
    solution has a force outside its cone; inf: there is none), by a fine scan of the solutions'
    line (A's null space is one direction here: the squeeze between two fingertips that their
    holding joints take)."""
    from scipy.linalg import null_space

    f0, *_ = np.linalg.lstsq(A, b, rcond=None)
    if np.max(np.abs(A @ f0 - b)) > 1e-6:
        return np.inf  # these efforts balance the load with no forces at all
    N = null_space(A)
    assert N.shape[1] <= 1
    best = np.inf
    for alpha in np.linspace(-30.0, 30.0, 60001) if N.shape[1] else [0.0]:
        f = (f0 + alpha * N[:, 0] if N.shape[1] else f0).reshape(-1, 3)
        normal = np.sum(f * normals, axis=1)
        if np.all(normal > 0):
            best = min(best, float(np.max(np.linalg.norm(f - normal[:, None] * normals, axis=1) / (mu * normal))))
    return best


def test_the_shared_squeeze_balances_the_weight_with_the_efforts_the_fingers_apply():
    """The efforts planned for the six gravity directions, applied as the physics verdict does (the
    squeezing actuators at those constant efforts, the other joints holding), hold the weight
    straight down with contact forces inside the friction cones; the per-actuator largest of
    independently solved cases (the squeeze before) does not: those efforts need a force outside a
    cone (a slip) to balance the weight."""
    from graspplan.sim.schedule import squeezing_actuators
    from graspplan.sim.world import actuator_effort_limits

    robot, closing, T_world_palm, T_world_obj = closed_salisbury_grasp()
    hand, mu, mass = robot.hand, 0.5, 0.1
    com = T_world_obj[:3, 3]
    contacts = list({c.finger: c for c in closing.contacts}.values())  # one contact per finger: 3 point contacts
    assert len(contacts) == 3
    grasp_contacts = [c.to_grasp_contact("point_friction", friction=mu) for c in contacts]
    loads = np.column_stack([2.0 * 9.81 * mass * SIX, np.zeros((6, 3))])
    squeezing = squeezing_actuators(hand)
    limits = actuator_effort_limits(robot)
    normals = np.array([c.normal for c in grasp_contacts])

    def slip_ratio(efforts):
        """The least largest |f_t| / (mu f_n) of forces balancing the first load with these efforts."""
        A, b = fixed_squeeze_equations(hand, closing.u, T_world_palm, contacts, com, loads[0], squeezing, efforts)
        return least_slip(A, b, normals, mu)

    shared = finger_forces(hand, closing.u, T_world_palm, contacts, grasp_contacts, loads, center_of_mass=com,
                           squeeze=0.5, effort_limits=limits, squeezing=squeezing)
    assert shared.within_limits
    assert np.all(shared.actuator_efforts[squeezing] > 0.0)
    assert slip_ratio(shared.actuator_efforts) <= 1.0 + 1e-6
    # the reported forces are those of the first case: they solve its equations
    A, b = fixed_squeeze_equations(hand, closing.u, T_world_palm, contacts, com, loads[0], squeezing,
                                   shared.actuator_efforts)
    np.testing.assert_allclose(A @ shared.contact_forces.ravel(), b, atol=1e-6)

    independent = finger_forces(hand, closing.u, T_world_palm, contacts, grasp_contacts, loads, center_of_mass=com,
                                squeeze=0.5, effort_limits=limits)
    assert independent.within_limits
    assert slip_ratio(independent.actuator_efforts) > 1.0
    # each squeezing actuator gives at least what any of the six cases needs of it on its own
    for load in loads:
        alone = finger_forces(hand, closing.u, T_world_palm, contacts, grasp_contacts, load, center_of_mass=com,
                              squeeze=0.5, effort_limits=limits, squeezing=squeezing)
        assert alone.feasible


def test_a_squeezing_mask_of_the_wrong_length_is_refused():
    from graspplan.sim.world import actuator_effort_limits

    robot, closing, T_world_palm, T_world_obj = closed_salisbury_grasp()
    grasp_contacts = [c.to_grasp_contact("point_friction", friction=0.5) for c in closing.contacts]
    with pytest.raises(InputError, match="squeezing|flags"):
        finger_forces(robot.hand, closing.u, T_world_palm, closing.contacts, grasp_contacts, np.zeros(6),
                      center_of_mass=T_world_obj[:3, 3], effort_limits=actuator_effort_limits(robot),
                      squeezing=np.ones(2, dtype=bool))
