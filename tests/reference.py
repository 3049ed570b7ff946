"""An independent, slow forward-kinematics formulation for tests.

Built from SciPy rotations and plain matrix products, per joint type, without the
primitive flattening or compiled kernels the library uses.
"""

import numpy as np
from scipy.spatial.transform import Rotation

import iksolve as ik


def _rot(r: Rotation) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = r.as_matrix()
    return out


def _trans(v) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = v
    return out


def _quat(wxyz) -> Rotation:
    w, x, y, z = wxyz
    return Rotation.from_quat([x, y, z, w])


def joint_motion(joint: ik.Joint, q: np.ndarray, leader_q: float | None = None) -> np.ndarray:
    """The local motion M(q) (4, 4) of one joint, from its definition."""
    if isinstance(joint, ik.Fixed):
        return np.eye(4)
    if isinstance(joint, ik.Hinge):
        return _rot(Rotation.from_rotvec(np.array(joint.axis) * q[0]))
    if isinstance(joint, ik.Prismatic):
        return _trans(np.array(joint.axis) * q[0])
    if isinstance(joint, ik.Ball):
        seq = joint.order.upper() if joint.intrinsic else joint.order
        return _rot(Rotation.from_euler(seq, q))
    if isinstance(joint, ik.Translation3):
        return _trans(q)
    if isinstance(joint, ik.Spherical):
        return _rot(_quat(q))
    if isinstance(joint, ik.Free):
        return _trans(q[:3]) @ _rot(_quat(q[3:]))
    if isinstance(joint, ik.Mimic):
        value = joint.multiplier * leader_q + joint.offset
        if joint.revolute:
            return _rot(Rotation.from_rotvec(np.array(joint.axis) * value))
        return _trans(np.array(joint.axis) * value)
    if isinstance(joint, ik.Channels):
        out = np.eye(4)
        for channel, value in zip(joint.channels, q, strict=True):
            axis = {"x": [1, 0, 0], "y": [0, 1, 0], "z": [0, 0, 1]}[channel[0].lower()]
            step = (_rot(Rotation.from_rotvec(np.array(axis) * value))
                    if channel.lower().endswith("rotation") else _trans(np.array(axis) * value))
            out = out @ step
        return out
    if isinstance(joint, ik.Custom):
        return np.asarray(joint.transform(q), dtype=float)
    raise TypeError(type(joint))


def reference_fk(model: ik.Model, q: np.ndarray) -> dict[str, np.ndarray]:
    """World transform of every frame, computed joint by joint."""
    starts = np.cumsum([0] + [n.joint.nq for n in model.nodes])
    by_name = {n.name: i for i, n in enumerate(model.nodes)}
    world: list[np.ndarray] = []
    for i, node in enumerate(model.nodes):
        qj = q[starts[i]:starts[i + 1]]
        leader_q = None
        if isinstance(node.joint, ik.Mimic):
            leader_q = q[starts[by_name[node.joint.leader]]]
        local = node.origin @ joint_motion(node.joint, qj, leader_q)
        world.append(local if node.parent < 0 else world[node.parent] @ local)
    return {n.name: w for n, w in zip(model.nodes, world, strict=True)}


def numeric_jacobian(model: ik.Model, q: np.ndarray, effector: str, point: np.ndarray,
                     step: float = 1e-6) -> np.ndarray:
    """Central differences (6, nv) of a local point and the frame's rotation, via integrate."""
    out = np.zeros((6, model.dof_count))
    p_local = np.append(point, 1.0)
    for k in range(model.dof_count):
        dq = np.zeros(model.dof_count)
        dq[k] = step
        plus = reference_fk(model, model.integrate(q, dq))[effector]
        minus = reference_fk(model, model.integrate(q, -dq))[effector]
        out[:3, k] = (plus @ p_local - minus @ p_local)[:3] / (2 * step)
        turn = Rotation.from_matrix(plus[:3, :3] @ minus[:3, :3].T)
        out[3:, k] = turn.as_rotvec() / (2 * step)
    return out
