#!/usr/bin/env python3
"""Reference implementations for the HumanML3D 263-feature representation and MDMP's
uncertainty indices / metrics, written from the upstream MDMP scripts (uncertainty, evaluation, HumanML3D motion_process)
and, where they are silent, from the upstream HumanML3D preprocessing code
(EricGuo5513/HumanML3D: motion_representation.py, common/skeleton.py, common/quaternion.py).

Conventions: frame-major arrays, positions in metres, Y up, 22 joints in HumanML3D/SMPL order.
Quaternions are (w, x, y, z); ``qmul(q, r)`` is the Hamilton product q (x) r and ``qrot(q, v)``
rotates v by q (upstream's ``v + 2*(w*(q_vec x v) + q_vec x (q_vec x v))``).

Contents

* constants: JOINT_NAMES, PARENTS, KINEMATIC_CHAIN, RAW_OFFSETS, FACE_JOINT_INDX, FID_L/FID_R, ...
* recover_from_ric (upstream float32 torch semantics; torch.cumsum on CPU accumulates in double)
  and recover_from_ric_np (float64 numpy)
* recover_root_rot_pos_np, recover_from_rot (6D rotations + forward kinematics), offsets_from_positions
* features_from_positions (feature extraction, upstream process_file) with its helpers
  (inverse_kinematics, forward_kinematics, uniform_skeleton, gaussian_filter1d)
* joint_map (per-feature values -> per-joint sums, with upstream's root index bug fixed)
* uncertainty indices: mode_divergence, denoising_fluctuation (+ denoising_snapshot_steps),
  predicted_variance
* mpjpe_by_horizon
* synthetic_walk (a procedural test motion), formula_noise (the deterministic "noise" of the
  tiny_hml golden file) and predict (the reference prediction pipeline)

Feature extraction follows the upstream code where the reference document is silent; points where
upstream behaviour is reproduced although it looks accidental (see features_from_positions):

* IK facing: upstream's Skeleton.inverse_kinematics_np unpacks face_joint_indx = [2, 1, 17, 16]
  as ``l_hip, r_hip, sdr_r, sdr_l``, so the across vector of the *root rotation* is
  (joint1 - joint2) + (joint17 - joint16) (hip term reversed), while the initial "face +Z" step
  uses (joint2 - joint1) + (joint17 - joint16). Default ik_across_convention="upstream" (what
  the HumanML3D data were made with); "fixed" uses the facing step's vector.
* The forward direction is smoothed with scipy's gaussian_filter1d(sigma=20, mode='nearest').
* The IK root rotation of frame 0 is forced to the identity (``root_quat[0] = [1, 0, 0, 0]`` in
  MDM's / MDMP's data_loaders/humanml/common/skeleton.py; one copy of HumanML3D's
  common/skeleton.py has that line commented out: option root0_identity=False). With it,
  recover_from_ric and recover_from_rot reproduce the canonicalised positions; without it they
  return them rotated by the first root rotation (see features_from_positions). Consequence:
  feature 0 of frame 0 (rotation velocity) jumps to the smoothed facing of frame 1.
"""

import math
import os
import sys

import numpy as np

_HERE = os.path.dirname(os.path.abspath(__file__))
_TOOLS = os.path.dirname(_HERE)
for _p in (_HERE, _TOOLS):
    if _p not in sys.path:
        sys.path.insert(0, _p)

# ======================================================================================
# constants (§5.1, §5.2)
# ======================================================================================

N_JOINTS = 22
N_FEATS = 263

JOINT_NAMES = [
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2",
    "left_ankle", "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar",
    "right_collar", "head", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
    "left_wrist", "right_wrist",
]

# t2m_kinematic_chain (drawing order matters for colours)
KINEMATIC_CHAIN = [
    [0, 2, 5, 8, 11],        # right leg
    [0, 1, 4, 7, 10],        # left leg
    [0, 3, 6, 9, 12, 15],    # spine -> head
    [9, 14, 17, 19, 21],     # right arm
    [9, 13, 16, 18, 20],     # left arm
]

PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19]

# t2m_raw_offsets: unit direction of each joint's incoming bone in the rest pose
RAW_OFFSETS = np.array([
    [0, 0, 0], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, -1, 0], [0, 1, 0], [0, -1, 0],
    [0, -1, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1], [0, 1, 0], [1, 0, 0], [-1, 0, 0], [0, 0, 1],
    [0, -1, 0], [0, -1, 0], [0, -1, 0], [0, -1, 0], [0, -1, 0], [0, -1, 0],
], dtype=np.float64)

# r_hip, l_hip, sdr_r, sdr_l
FACE_JOINT_INDX = [2, 1, 17, 16]
FID_R = [8, 11]   # right ankle, right foot
FID_L = [7, 10]   # left ankle, left foot
L_IDX1, L_IDX2 = 5, 8   # lower legs (uniform_skeleton scale ratio)
FOOT_CONTACT_THRESHOLD = 0.002   # squared displacement per frame
SMOOTH_SIGMA = 20.0
HML_FPS = 20.0

# feature layout (§5.1)
ROT_VEL = 0
LIN_VEL = slice(1, 3)
ROOT_Y = 3
RIC = slice(4, 4 + 3 * (N_JOINTS - 1))              # 4..66
ROT6D = slice(67, 67 + 6 * (N_JOINTS - 1))          # 67..192
LOCAL_VEL = slice(193, 193 + 3 * N_JOINTS)          # 193..258
CONTACTS = slice(259, 263)                          # 259..262

# default presence-zone joints (docs/uncertainty.md): head, wrists, feet, pelvis
DEFAULT_ZONE_JOINTS = [15, 20, 21, 10, 11, 0]
UPSTREAM_ZONE_JOINTS = [0, 10, 11, 12, 20, 21]
UPSTREAM_ZONE_FACTOR = 10.0 / 3.0

MPJPE_HORIZONS_S = [0.5 * i for i in range(1, 12)]   # 0.5 .. 5.5 s

# plausible bone lengths (metres) of the synthetic test skeleton, per joint's incoming bone
DEFAULT_BONE_LENGTHS = np.array([
    0.0, 0.10, 0.10, 0.11, 0.40, 0.40, 0.13, 0.40, 0.40, 0.06, 0.13, 0.13, 0.21, 0.09, 0.09,
    0.10, 0.12, 0.12, 0.26, 0.26, 0.25, 0.25,
], dtype=np.float64)


# ======================================================================================
# quaternions (float64 numpy)
# ======================================================================================

def qinv(q):
    q = np.asarray(q, dtype=np.float64)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def qmul(q, r):
    """Hamilton product q (x) r, shapes (..., 4)."""
    q = np.asarray(q, dtype=np.float64)
    r = np.asarray(r, dtype=np.float64)
    q0, q1, q2, q3 = np.moveaxis(q, -1, 0)
    r0, r1, r2, r3 = np.moveaxis(r, -1, 0)
    w = q0 * r0 - q1 * r1 - q2 * r2 - q3 * r3
    x = q0 * r1 + q1 * r0 + q2 * r3 - q3 * r2
    y = q0 * r2 - q1 * r3 + q2 * r0 + q3 * r1
    z = q0 * r3 + q1 * r2 - q2 * r1 + q3 * r0
    return np.stack([w, x, y, z], axis=-1)


def qrot(q, v):
    """Rotate v (..., 3) by q (..., 4): v + 2*(w*uv + uuv), uv = q_vec x v, uuv = q_vec x uv."""
    q = np.asarray(q, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    qvec = q[..., 1:]
    uv = np.cross(qvec, v)
    uuv = np.cross(qvec, uv)
    return v + 2 * (q[..., :1] * uv + uuv)


def qbetween(v0, v1):
    """Quaternion rotating v0 onto v1 (upstream qbetween): normalize([|v0||v1| + v0.v1, v0 x v1])."""
    v0 = np.asarray(v0, dtype=np.float64)
    v1 = np.asarray(v1, dtype=np.float64)
    v = np.cross(v0, v1)
    w = np.sqrt((v0 ** 2).sum(-1, keepdims=True) * (v1 ** 2).sum(-1, keepdims=True)) + (v0 * v1).sum(-1, keepdims=True)
    q = np.concatenate([w, v], axis=-1)
    n = np.sqrt((q ** 2).sum(-1, keepdims=True))
    # Opposite directions (a fix, as the C++ engine): half a turn about the axis nearest to +Y that
    # is perpendicular to v0, instead of upstream's 0/0.
    aa = (v0 ** 2).sum(-1, keepdims=True) * np.ones_like(n)
    bad = (n < 1e-9 * np.maximum(aa, 1e-300))[..., 0]
    if np.any(bad):
        a = np.broadcast_to(v0, q[..., 1:].shape)[bad]
        a2 = (a ** 2).sum(-1, keepdims=True)
        axis = np.array([0.0, 1.0, 0.0]) - a * (a[:, 1:2] / a2)
        small = (axis ** 2).sum(-1) < 1e-12
        axis[small] = np.cross(a[small], np.array([1.0, 0.0, 0.0]))
        axis = axis / np.sqrt((axis ** 2).sum(-1, keepdims=True))
        q = q.copy()
        n = n.copy()
        q[bad] = np.concatenate([np.zeros((len(a), 1)), axis], axis=-1)
        n[bad] = 1.0
    return q / n


def quaternion_to_matrix(q):
    """Rotation matrices (..., 3, 3) of quaternions (..., 4), two_s = 2 / |q|^2 (upstream)."""
    q = np.asarray(q, dtype=np.float64)
    r, i, j, k = np.moveaxis(q, -1, 0)
    two_s = 2.0 / (q * q).sum(-1)
    o = np.stack([
        1 - two_s * (j * j + k * k), two_s * (i * j - k * r), two_s * (i * k + j * r),
        two_s * (i * j + k * r), 1 - two_s * (i * i + k * k), two_s * (j * k - i * r),
        two_s * (i * k - j * r), two_s * (j * k + i * r), 1 - two_s * (i * i + j * j),
    ], axis=-1)
    return o.reshape(q.shape[:-1] + (3, 3))


def quaternion_to_cont6d(q):
    """Continuous 6D: the first two columns of the rotation matrix, (m00, m10, m20, m01, m11, m21)."""
    m = quaternion_to_matrix(q)
    return np.concatenate([m[..., 0], m[..., 1]], axis=-1)


def cont6d_to_matrix(c):
    """x = a/|a|, z = normalize(x cross b), y = z cross x; matrix columns [x, y, z]."""
    c = np.asarray(c, dtype=np.float64)
    x_raw = c[..., 0:3]
    y_raw = c[..., 3:6]
    x = x_raw / np.sqrt((x_raw ** 2).sum(-1, keepdims=True))
    z = np.cross(x, y_raw)
    z = z / np.sqrt((z ** 2).sum(-1, keepdims=True))
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)


# ======================================================================================
# recover_from_ric (§5.3)
# ======================================================================================

def _torch_qinv(q):
    import torch
    mask = torch.ones_like(q)
    mask[..., 1:] = -mask[..., 1:]
    return q * mask


def _torch_qrot(q, v):
    import torch
    assert q.shape[-1] == 4 and v.shape[-1] == 3 and q.shape[:-1] == v.shape[:-1]
    original_shape = list(v.shape)
    q = q.contiguous().view(-1, 4)
    v = v.contiguous().view(-1, 3)
    qvec = q[:, 1:]
    uv = torch.cross(qvec, v, dim=1)
    uuv = torch.cross(qvec, uv, dim=1)
    return (v + 2 * (q[:, :1] * uv + uuv)).view(original_shape)


def _torch_recover_root_rot_pos(data):
    import torch
    rot_vel = data[..., 0]
    r_rot_ang = torch.zeros_like(rot_vel)
    r_rot_ang[..., 1:] = rot_vel[..., :-1]
    r_rot_ang = torch.cumsum(r_rot_ang, dim=-1)
    r_rot_quat = torch.zeros(data.shape[:-1] + (4,), dtype=data.dtype, device=data.device)
    r_rot_quat[..., 0] = torch.cos(r_rot_ang)
    r_rot_quat[..., 2] = torch.sin(r_rot_ang)
    r_pos = torch.zeros(data.shape[:-1] + (3,), dtype=data.dtype, device=data.device)
    r_pos[..., 1:, [0, 2]] = data[..., :-1, 1:3]
    r_pos = _torch_qrot(_torch_qinv(r_rot_quat), r_pos)
    r_pos = torch.cumsum(r_pos, dim=-2)
    r_pos[..., 1] = data[..., 3]
    return r_rot_quat, r_pos


def recover_from_ric_torch(data, joints_num=N_JOINTS):
    """recover_from_ric on a torch tensor [..., T, 263] -> [..., T, 22, 3], on its device and
    differentiable (the trainer's position loss uses it)."""
    import torch
    r_rot_quat, r_pos = _torch_recover_root_rot_pos(data)
    positions = data[..., 4:(joints_num - 1) * 3 + 4]
    positions = positions.reshape(positions.shape[:-1] + (-1, 3))
    positions = _torch_qrot(_torch_qinv(r_rot_quat[..., None, :]).expand(positions.shape[:-1] + (4,)), positions)
    positions[..., 0] += r_pos[..., 0:1]
    positions[..., 2] += r_pos[..., 2:3]
    return torch.cat([r_pos.unsqueeze(-2), positions], dim=-2)


def recover_from_ric(features, joints_num=N_JOINTS):
    """Upstream recover_from_ric with its float32 torch semantics on the CPU (torch.cumsum on
    float32 CPU tensors accumulates in double and rounds each output). features [..., T, 263]
    (numpy or torch) -> numpy float32 [..., T, 22, 3]."""
    import torch
    data = torch.as_tensor(np.ascontiguousarray(np.asarray(features, dtype=np.float32)))
    if data.dim() < 2:
        raise ValueError("recover_from_ric: features must be [..., T, F]")
    with torch.no_grad():
        positions = recover_from_ric_torch(data, joints_num)
    return positions.numpy().copy()


def recover_root_rot_pos_np(features):
    """float64: (root quaternion (cos a, 0, sin a, 0) [..., T, 4], root position [..., T, 3])."""
    data = np.asarray(features, dtype=np.float64)
    rot_vel = data[..., 0]
    ang = np.zeros_like(rot_vel)
    ang[..., 1:] = rot_vel[..., :-1]
    ang = np.cumsum(ang, axis=-1)
    q = np.zeros(data.shape[:-1] + (4,))
    q[..., 0] = np.cos(ang)
    q[..., 2] = np.sin(ang)
    r = np.zeros(data.shape[:-1] + (3,))
    r[..., 1:, 0] = data[..., :-1, 1]
    r[..., 1:, 2] = data[..., :-1, 2]
    r = qrot(qinv(q), r)
    r = np.cumsum(r, axis=-2)
    r[..., 1] = data[..., 3]
    return q, r


def recover_from_ric_np(features, joints_num=N_JOINTS):
    """float64 numpy version of recover_from_ric: [..., T, 263] -> [..., T, 22, 3] (float64)."""
    data = np.asarray(features, dtype=np.float64)
    q, r = recover_root_rot_pos_np(data)
    p = data[..., 4:(joints_num - 1) * 3 + 4].reshape(data.shape[:-1] + (joints_num - 1, 3))
    qq = np.broadcast_to(qinv(q)[..., None, :], p.shape[:-1] + (4,))
    p = qrot(qq, p)
    p[..., 0] += r[..., 0:1]
    p[..., 2] += r[..., 2:3]
    return np.concatenate([r[..., None, :], p], axis=-2)


# ======================================================================================
# recover_from_rot (§5.4)
# ======================================================================================

def offsets_from_positions(positions):
    """Bone offsets [22, 3] = raw offset direction x mean bone length over frames.
    positions [..., T, 22, 3] (any leading dims are averaged too)."""
    p = np.asarray(positions, dtype=np.float64).reshape(-1, N_JOINTS, 3)
    out = np.zeros((N_JOINTS, 3))
    for j in range(1, N_JOINTS):
        length = np.sqrt(((p[:, j] - p[:, PARENTS[j]]) ** 2).sum(-1)).mean()
        out[j] = RAW_OFFSETS[j] * length
    return out


def forward_kinematics_cont6d(cont6d, root_pos, offsets):
    """Skeleton.forward_kinematics_cont6d: cont6d [B, 22, 6], root_pos [B, 3], offsets [22, 3]
    -> joints [B, 22, 3]. For each chain R = R_root; for i >= 1: R = R . R_local[chain[i]],
    joint[chain[i]] = R . offset[chain[i]] + joint[chain[i-1]]."""
    cont6d = np.asarray(cont6d, dtype=np.float64)
    offsets = np.asarray(offsets, dtype=np.float64)
    B = cont6d.shape[0]
    joints = np.zeros((B, N_JOINTS, 3))
    joints[:, 0] = root_pos
    mats = cont6d_to_matrix(cont6d)   # [B, 22, 3, 3]
    for chain in KINEMATIC_CHAIN:
        R = mats[:, 0]
        for i in range(1, len(chain)):
            R = np.matmul(R, mats[:, chain[i]])
            joints[:, chain[i]] = np.matmul(R, offsets[chain[i]][:, None])[..., 0] + joints[:, chain[i - 1]]
    return joints


def recover_from_rot(features, offsets=None, joints_num=N_JOINTS):
    """Upstream recover_from_rot (float64): root rotation and position from recover_root_rot_pos,
    the root's 6D = quaternion_to_cont6d(root quaternion), joints 1..21 from features 67..192,
    forward kinematics along the chains with ``offsets`` [22, 3].
    offsets default: offsets_from_positions(recover_from_ric_np(features)) (the clip's own bone
    lengths, mean over frames). features [..., T, 263] -> [..., T, 22, 3] float64."""
    data = np.asarray(features, dtype=np.float64)
    if offsets is None:
        offsets = offsets_from_positions(recover_from_ric_np(data))
    q, r = recover_root_rot_pos_np(data)
    root6 = quaternion_to_cont6d(q)
    c = data[..., 4 + (joints_num - 1) * 3: 4 + (joints_num - 1) * 9]
    c = np.concatenate([root6, c], axis=-1).reshape(-1, joints_num, 6)
    joints = forward_kinematics_cont6d(c, r.reshape(-1, 3), offsets)
    return joints.reshape(data.shape[:-1] + (joints_num, 3))


# ======================================================================================
# feature extraction (§5.5, upstream process_file)
# ======================================================================================

def gaussian_filter1d(x, sigma, axis=0, mode="reflect", truncate=4.0, cval=0.0):
    """scipy.ndimage.gaussian_filter1d (order 0) in numpy: kernel exp(-x^2 / (2 sigma^2)) on
    x = -r..r, r = int(truncate * sigma + 0.5), normalised to sum 1; boundary modes as scipy:
    'reflect' (d c b a | a b c d | d c b a), 'nearest' (a a a | a b c d | d d d),
    'mirror' (d c b | a b c d | c b a), 'wrap' (a b c d | a b c d), 'constant' (cval).
    Extensions longer than the signal repeat the pattern, as scipy does."""
    x = np.asarray(x, dtype=np.float64)
    sd = float(sigma)
    lw = int(truncate * sd + 0.5)
    k = np.arange(-lw, lw + 1, dtype=np.float64)
    phi = np.exp(-0.5 / (sd * sd) * k ** 2)
    phi = phi / phi.sum()
    x = np.moveaxis(x, axis, 0)
    n = x.shape[0]
    idx = np.arange(-lw, n + lw)
    if mode == "nearest":
        m = np.clip(idx, 0, n - 1)
    elif mode == "reflect":
        m = np.mod(idx, 2 * n)
        m = np.where(m >= n, 2 * n - 1 - m, m)
    elif mode == "mirror":
        if n == 1:
            m = np.zeros_like(idx)
        else:
            p = 2 * n - 2
            m = np.mod(idx, p)
            m = np.where(m >= n, p - m, m)
    elif mode == "wrap":
        m = np.mod(idx, n)
    elif mode == "constant":
        m = None
    else:
        raise ValueError("gaussian_filter1d: unknown mode %r" % mode)
    if m is None:
        xp = np.full((n + 2 * lw,) + x.shape[1:], float(cval))
        xp[lw:lw + n] = x
    else:
        xp = x[m]
    out = np.zeros_like(x)
    for j in range(2 * lw + 1):
        out += phi[j] * xp[j:j + n]
    return np.moveaxis(out, 0, axis)


def _normalize(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.sqrt((v ** 2).sum(-1, keepdims=True))


def ik_across(joints, face_joint_idx=FACE_JOINT_INDX, convention="upstream"):
    """Across vector [T, 3] used for the root rotation in inverse kinematics.
    convention "upstream": Skeleton.inverse_kinematics_np unpacks face_joint_idx as
    (l_hip, r_hip, sdr_r, sdr_l), i.e. (j[1] - j[2]) + (j[17] - j[16]) for [2, 1, 17, 16];
    "fixed": (r_hip - l_hip) + (r_shoulder - l_shoulder) = (j[2] - j[1]) + (j[17] - j[16])."""
    a, b, sdr_r, sdr_l = face_joint_idx
    if convention == "upstream":
        l_hip, r_hip = a, b
    elif convention == "fixed":
        r_hip, l_hip = a, b
    else:
        raise ValueError("ik_across: convention must be 'upstream' or 'fixed'")
    across = (joints[:, r_hip] - joints[:, l_hip]) + (joints[:, sdr_r] - joints[:, sdr_l])
    if convention == "upstream":
        # Upstream's sum cancels when hips and shoulders are equally wide: use the fixed one there
        # (as the C++ engine does).
        fixed = (joints[:, a] - joints[:, b]) + (joints[:, sdr_r] - joints[:, sdr_l])
        tiny = (across ** 2).sum(-1) <= 1e-6 * (fixed ** 2).sum(-1)
        across = np.where(tiny[:, None], fixed, across)
    return across


def inverse_kinematics(joints, face_joint_idx=FACE_JOINT_INDX, smooth_forward=False,
                       smooth_mode="nearest", across_convention="upstream", sigma=SMOOTH_SIGMA,
                       root0_identity=True, continuous_root=True):
    """Skeleton.inverse_kinematics_np: joints [T, 22, 3] -> local quaternions [T, 22, 4].
    continuous_root (a fix, as the C++ engine): flip root quaternions whose dot product with the
    previous frame's is negative, so the stored angular velocity asin(y) stays the half-angle through
    a turn of 180 degrees (upstream recovers such turns as a jump).
    Root (index 0) = qbetween(forward, +Z) with forward = normalize(cross(up, across)) (optionally
    Gaussian-smoothed along time before normalising), frame 0 set to the identity when
    root0_identity; for each chain R = root quaternion, then for each bone:
    R_loc = qinv(R) (x) qbetween(raw_offset[child], normalize(child - parent)), R = R (x) R_loc."""
    joints = np.asarray(joints, dtype=np.float64)
    T = joints.shape[0]
    across = _normalize(ik_across(joints, face_joint_idx, across_convention))
    forward = np.cross(np.array([[0.0, 1.0, 0.0]]), across)
    if smooth_forward:
        forward = gaussian_filter1d(forward, sigma, axis=0, mode=smooth_mode)
    forward = _normalize(forward)
    target = np.repeat(np.array([[0.0, 0.0, 1.0]]), T, axis=0)
    root_quat = qbetween(forward, target)
    if root0_identity:
        root_quat[0] = np.array([1.0, 0.0, 0.0, 0.0])
    if continuous_root:
        for t in range(1, T):
            if np.dot(root_quat[t - 1], root_quat[t]) < 0:
                root_quat[t] = -root_quat[t]
    quat = np.zeros((T, N_JOINTS, 4))
    quat[:, 0] = root_quat
    for chain in KINEMATIC_CHAIN:
        R = root_quat
        for j in range(len(chain) - 1):
            u = np.repeat(RAW_OFFSETS[chain[j + 1]][None], T, axis=0)
            v = _normalize(joints[:, chain[j + 1]] - joints[:, chain[j]])
            rot_u_v = qbetween(u, v)
            R_loc = qmul(qinv(R), rot_u_v)
            quat[:, chain[j + 1]] = R_loc
            R = qmul(R, R_loc)
    return quat


def forward_kinematics(quat, root_pos, offsets):
    """Skeleton.forward_kinematics_np: quat [T, 22, 4], root_pos [T, 3], offsets [22, 3]."""
    quat = np.asarray(quat, dtype=np.float64)
    offsets = np.asarray(offsets, dtype=np.float64)
    T = quat.shape[0]
    joints = np.zeros((T, N_JOINTS, 3))
    joints[:, 0] = root_pos
    for chain in KINEMATIC_CHAIN:
        R = quat[:, 0]
        for i in range(1, len(chain)):
            R = qmul(R, quat[:, chain[i]])
            joints[:, chain[i]] = qrot(R, np.broadcast_to(offsets[chain[i]], (T, 3))) + joints[:, chain[i - 1]]
    return joints


def uniform_skeleton(positions, target_offsets, across_convention="upstream", root0_identity=True):
    """Upstream uniform_skeleton: retarget to ``target_offsets`` [22, 3] (raw direction x length):
    root trajectory scaled by the ratio of lower-leg lengths (joints 5 and 8), IK on the source
    (no smoothing), FK with the target offsets."""
    positions = np.asarray(positions, dtype=np.float64)
    tgt = np.asarray(target_offsets, dtype=np.float64)
    src = offsets_from_positions(positions[:1])
    src_leg = np.abs(src[L_IDX1]).max() + np.abs(src[L_IDX2]).max()
    tgt_leg = np.abs(tgt[L_IDX1]).max() + np.abs(tgt[L_IDX2]).max()
    scale = tgt_leg / src_leg
    root = positions[:, 0] * scale
    quat = inverse_kinematics(positions, FACE_JOINT_INDX, smooth_forward=False,
                              across_convention=across_convention, root0_identity=root0_identity)
    return forward_kinematics(quat, root, tgt)


def resample(positions, fps, target_fps=HML_FPS):
    """Linear resampling in time of [T, 22, 3] from fps to target_fps (frames at k / target_fps
    that lie inside the clip)."""
    positions = np.asarray(positions, dtype=np.float64)
    T = positions.shape[0]
    if abs(float(fps) - float(target_fps)) < 1e-9:
        return positions.copy()
    duration = (T - 1) / float(fps)
    n = int(math.floor(duration * target_fps + 1e-9)) + 1
    t = np.arange(n) / float(target_fps) * float(fps)
    i0 = np.clip(np.floor(t).astype(np.int64), 0, T - 1)
    i1 = np.clip(i0 + 1, 0, T - 1)
    w = (t - i0)[:, None, None]
    return positions[i0] * (1 - w) + positions[i1] * w


def features_from_positions(positions, fps=HML_FPS, target_offsets=None,
                            feet_thre=FOOT_CONTACT_THRESHOLD, smooth_forward=True,
                            smooth_mode="nearest", ik_across_convention="upstream",
                            root0_identity=True, return_all=False):
    """HumanML3D feature extraction (upstream process_file) in float64.

    positions [T, 22, 3] (metres, Y up; at ``fps``, linearly resampled to 20 fps if different)
    -> features [T-1, 263].

    Steps: optional uniform skeleton (``target_offsets`` [22, 3]; default None = keep the input's
    own bone lengths); put on floor (subtract the min y over all joints and frames); move the
    first frame's root xz to the origin; rotate so the first frame faces +Z (forward =
    normalize(cross(up, across)), across = (r_hip - l_hip) + (r_shoulder - l_shoulder) of frame 0,
    face_joint_indx [2, 1, 17, 16]); foot contacts (squared per-frame displacement of joints 7, 10
    (left) and 8, 11 (right) < feet_thre); inverse kinematics with smooth_forward (Gaussian filter
    sigma 20 on the forward direction, mode ``smooth_mode``; across convention
    ``ik_across_convention``, see ik_across; r_rot[0] = identity when root0_identity) -> local
    quaternions, root rotation r_rot [T, 4];
    cont6d; root angular velocity arcsin(y of r_rot[i+1] (x) qinv(r_rot[i])); root linear velocity
    qrot(r_rot[i+1], root[i+1] - root[i]) (x, z); root height; ric (get_rifke: joints minus root
    xz, rotated by r_rot); local velocities qrot(r_rot[i], global[i+1] - global[i]);
    concatenation [rot vel, lin vel xz, root y, ric 1..21, rot6d 1..21, local vel 0..21,
    feet_l (7, 10), feet_r (8, 11)] of frames 0..T-2.

    With return_all a dict is returned: features [T-1, 263], global_positions [T, 22, 3] (after
    floor / origin / facing: upstream's "new ground truth positions"), root_quat [T, 4] (r_rot),
    local_quat [T, 22, 4], canonical [T-1, 22, 3] = qrot(r_rot[0], global_positions[:-1]):
    what recover_from_ric(features) reproduces; equal to global_positions[:-1] with the default
    root0_identity. (Without it, smoothing or the upstream across convention on a twisted torso
    make the IK's first-frame facing differ from the facing used to canonicalise, and the
    recovered motion is the canonicalised one rotated by r_rot[0] about the vertical axis through
    the origin; recover_from_rot then rotates the bodies the other way, see
    docs/uncertainty.md.) Also offsets [22, 3] (bone offsets of the extracted skeleton, frame 0)
    and feet_l / feet_r."""
    positions = np.array(positions, dtype=np.float64, copy=True)
    if positions.ndim != 3 or positions.shape[1:] != (N_JOINTS, 3):
        raise ValueError("features_from_positions: positions must be [T, 22, 3], got %s" % (positions.shape,))
    positions = resample(positions, fps)
    if positions.shape[0] < 2:
        raise ValueError("features_from_positions: need at least 2 frames")
    if target_offsets is not None:
        positions = uniform_skeleton(positions, target_offsets, across_convention=ik_across_convention,
                                     root0_identity=root0_identity)

    # put on floor
    floor_height = positions.min(axis=0).min(axis=0)[1]
    positions[:, :, 1] -= floor_height
    # xz at origin
    root_pos_init = positions[0]
    root_pose_init_xz = root_pos_init[0] * np.array([1.0, 0.0, 1.0])
    positions = positions - root_pose_init_xz
    # all initially face +Z
    r_hip, l_hip, sdr_r, sdr_l = FACE_JOINT_INDX
    across = (root_pos_init[r_hip] - root_pos_init[l_hip]) + (root_pos_init[sdr_r] - root_pos_init[sdr_l])
    across = across / np.sqrt((across ** 2).sum())
    forward_init = np.cross(np.array([[0.0, 1.0, 0.0]]), across[None])
    forward_init = _normalize(forward_init)
    root_quat_init = qbetween(forward_init, np.array([[0.0, 0.0, 1.0]]))
    root_quat_init = np.ones(positions.shape[:-1] + (4,)) * root_quat_init
    positions = qrot(root_quat_init, positions)
    global_positions = positions.copy()

    # foot contacts
    vel_l = ((positions[1:, FID_L] - positions[:-1, FID_L]) ** 2).sum(-1)
    vel_r = ((positions[1:, FID_R] - positions[:-1, FID_R]) ** 2).sum(-1)
    feet_l = (vel_l < feet_thre).astype(np.float64)
    feet_r = (vel_r < feet_thre).astype(np.float64)

    # IK, cont6d, root velocities
    quat = inverse_kinematics(positions, FACE_JOINT_INDX, smooth_forward=smooth_forward,
                              smooth_mode=smooth_mode, across_convention=ik_across_convention,
                              root0_identity=root0_identity)
    cont6d = quaternion_to_cont6d(quat)
    r_rot = quat[:, 0].copy()
    velocity = qrot(r_rot[1:], positions[1:, 0] - positions[:-1, 0])
    r_velocity = qmul(r_rot[1:], qinv(r_rot[:-1]))

    # ric (get_rifke)
    ric = positions.copy()
    ric[..., 0] -= ric[:, 0:1, 0]
    ric[..., 2] -= ric[:, 0:1, 2]
    ric = qrot(np.repeat(r_rot[:, None], N_JOINTS, axis=1), ric)

    root_y = ric[:, 0, 1:2]
    r_vel = np.arcsin(np.clip(r_velocity[:, 2:3], -1.0, 1.0))
    l_vel = velocity[:, [0, 2]]
    root_data = np.concatenate([r_vel, l_vel, root_y[:-1]], axis=-1)
    rot_data = cont6d[:, 1:].reshape(len(cont6d), -1)
    ric_data = ric[:, 1:].reshape(len(ric), -1)
    local_vel = qrot(np.repeat(r_rot[:-1, None], N_JOINTS, axis=1),
                     global_positions[1:] - global_positions[:-1]).reshape(len(global_positions) - 1, -1)
    data = np.concatenate([root_data, ric_data[:-1], rot_data[:-1], local_vel, feet_l, feet_r], axis=-1)
    assert data.shape[1] == N_FEATS
    if not return_all:
        return data
    canonical = qrot(np.broadcast_to(r_rot[0], global_positions[:-1].shape[:-1] + (4,)), global_positions[:-1])
    return {
        "features": data,
        "global_positions": global_positions,
        "root_quat": r_rot,
        "local_quat": quat,
        "canonical": canonical,
        "offsets": offsets_from_positions(global_positions[:1]),
        "feet_l": feet_l,
        "feet_r": feet_r,
    }


# ======================================================================================
# per-feature values -> joints (§4.2, corrected)
# ======================================================================================

def joint_map_indices(joints_num=N_JOINTS):
    """List of 22 index arrays: joint 0 -> [0, 1, 2, 3, 193, 194, 195]; joint j >= 1 ->
    ric 4+3(j-1)..+2, rot6d 67+6(j-1)..+5, local velocity 193+3j..+2. Foot contacts ignored."""
    J = joints_num
    ric0 = 4
    rot0 = ric0 + 3 * (J - 1)
    vel0 = rot0 + 6 * (J - 1)
    out = [np.array([0, 1, 2, 3, vel0, vel0 + 1, vel0 + 2], dtype=np.int64)]
    for j in range(1, J):
        idx = list(range(ric0 + 3 * (j - 1), ric0 + 3 * (j - 1) + 3))
        idx += list(range(rot0 + 6 * (j - 1), rot0 + 6 * (j - 1) + 6))
        idx += list(range(vel0 + 3 * j, vel0 + 3 * j + 3))
        out.append(np.array(idx, dtype=np.int64))
    return out


def joint_map(values, joints_num=N_JOINTS):
    """Sum per-feature values [..., 263] into per-joint values [..., 22] (float64 sums)."""
    v = np.asarray(values, dtype=np.float64)
    if v.shape[-1] != 4 + 3 * (joints_num - 1) + 6 * (joints_num - 1) + 3 * joints_num + 4:
        raise ValueError("joint_map: last dimension must be 263 for 22 joints, got %d" % v.shape[-1])
    return np.stack([v[..., idx].sum(-1) for idx in joint_map_indices(joints_num)], axis=-1)


def joint_map_upstream(values, joints_num=N_JOINTS):
    """Upstream compute_uncertainty_factor (root velocity mis-indexed as 189..191), for comparison."""
    v = np.asarray(values, dtype=np.float64)
    out = joint_map(v, joints_num)
    out[..., 0] = v[..., [0, 1, 2, 3, 189, 190, 191]].sum(-1)
    return out


# ======================================================================================
# uncertainty indices (§3.3)
# ======================================================================================

def mode_divergence(pred_xyz, frames=None):
    """pred_xyz [R, N, 22, 3] -> (std [N, 22, 3], mean over xyz [N, 22]); unbiased (R-1) std over
    the R repetitions, float64. With ``frames`` only frames < frames are computed, zero beyond."""
    p = np.asarray(pred_xyz, dtype=np.float64)
    if p.ndim != 4 or p.shape[-1] != 3:
        raise ValueError("mode_divergence: pred_xyz must be [R, N, J, 3]")
    if p.shape[0] < 2:
        raise ValueError("mode_divergence: needs at least 2 repetitions, got %d" % p.shape[0])
    std = p.std(axis=0, ddof=1)
    if frames is not None:
        std[int(frames):] = 0.0
    return std, std.mean(axis=-1)


def denoising_snapshot_steps(T, t_values=tuple(range(19, 0, -2))):
    """Sampler step indices k (t = T-1-k) after which x_{t-1} is snapshotted: t in {19, 17, ..., 1}
    (those < T). For T = 50: k = 30, 32, ..., 48."""
    return [T - 1 - t for t in t_values if 0 <= t <= T - 1]


def denoising_fluctuation(snapshots):
    """snapshots [S, R, N, 263] (normalised x_{t-1}) -> per-joint [R, N, 22]: unbiased variance over
    the S snapshots, then joint_map. Not de-normalised (as upstream)."""
    s = np.asarray(snapshots, dtype=np.float64)
    if s.shape[0] < 2:
        raise ValueError("denoising_fluctuation: needs at least 2 snapshots")
    return joint_map(s.var(axis=0, ddof=1))


def predicted_variance(logvar, std):
    """Final-step (t = 0) log-variance [R, N, 263] in normalised space -> variance in feature units
    exp(logvar) * std^2 -> joint_map -> [R, N, 22]."""
    l = np.asarray(logvar, dtype=np.float64)
    s = np.asarray(std, dtype=np.float64)
    return joint_map(np.exp(l) * s * s)


def presence_radius(sigma, k=1.0):
    """Presence-zone radius = k * sigma (sigma: a per-joint std in metres, e.g. unc_mode_divergence)."""
    return float(k) * np.asarray(sigma, dtype=np.float64)


# ======================================================================================
# MPJPE by horizon (§4.3, without upstream's zero-averaging)
# ======================================================================================

def mpjpe_by_horizon(pred_xyz, gt_xyz, prefix, fps, horizons=MPJPE_HORIZONS_S):
    """pred_xyz [R, N, 22, 3], gt_xyz [G, 22, 3] -> (horizons_s [H], mpjpe_mm [H]) float64.
    Horizon h -> frame P + round(h * fps), kept only if that frame < G and < N; value = mean over
    repetitions and joints of the L2 distance, x 1000 (mm)."""
    p = np.asarray(pred_xyz, dtype=np.float64)
    g = np.asarray(gt_xyz, dtype=np.float64)
    R, N = p.shape[0], p.shape[1]
    G = g.shape[0]
    hs, mm = [], []
    for h in horizons:
        f = int(prefix) + int(round(h * float(fps)))
        if f < G and f < N:
            e = np.sqrt(((p[:, f] - g[f][None]) ** 2).sum(-1))   # [R, J]
            hs.append(float(h))
            mm.append(float(e.mean() * 1000.0))
    return np.array(hs, dtype=np.float64), np.array(mm, dtype=np.float64)


# ======================================================================================
# synthetic test motion
# ======================================================================================

def roty(angle):
    """Rotation matrices [..., 3, 3] about +Y by angle [...] (rad): x' = c x + s z, z' = -s x + c z."""
    c, s = np.cos(angle), np.sin(angle)
    R = np.zeros(np.shape(angle) + (3, 3))
    R[..., 0, 0] = c
    R[..., 0, 2] = s
    R[..., 1, 1] = 1.0
    R[..., 2, 0] = -s
    R[..., 2, 2] = c
    return R


def synthetic_walk(T=60, fps=HML_FPS, speed=1.2, stride_frames=20.0, heading0=0.7,
                   turn_deg=60.0, turn_start=15, start_xz=(1.5, -0.8), y_offset=0.3,
                   twist=0.0, lengths=DEFAULT_BONE_LENGTHS, phase=0.0):
    """A procedural walking / turning skeleton [T, 22, 3] (float64): constant bone lengths
    (``lengths`` per joint's incoming bone), gait from sinusoidal hip / knee / arm angles, a slow
    turn of ``turn_deg`` degrees starting at frame ``turn_start`` (smoothstep), initial heading
    ``heading0`` rad about +Y, pelvis start at ``start_xz``, everything lifted by ``y_offset``
    (so the floor step has work to do). ``twist`` (rad) counter-rotates hips and shoulders with
    the gait (exercises the IK across convention). Body frame: x left, y up, z forward."""
    t = np.arange(T, dtype=np.float64)
    w = 2.0 * np.pi / float(stride_frames)
    s = w * t + phase
    u = np.clip((t - turn_start) / max(T - 1 - turn_start, 1), 0.0, 1.0)
    heading = heading0 + np.deg2rad(turn_deg) * (u * u * (3 - 2 * u))
    Rh = roty(heading)                  # body -> world
    tw = twist * np.sin(s)
    Rhip = np.matmul(Rh, roty(tw))
    Rsh = np.matmul(Rh, roty(-tw))

    def d(*v):
        v = np.broadcast_arrays(*[np.asarray(x, dtype=np.float64) * np.ones(T) for x in v])
        return _normalize(np.stack(v, axis=-1))

    a_l = 0.35 * np.sin(s)               # thigh angles (forward positive)
    a_r = 0.35 * np.sin(s + np.pi)
    k_l = 0.15 + 0.25 * 0.5 * (1 + np.cos(s - 0.6))   # knee flexion
    k_r = 0.15 + 0.25 * 0.5 * (1 + np.cos(s + np.pi - 0.6))
    b_l = -0.3 * np.sin(s)               # arm swing opposite to the same-side leg
    b_r = -0.3 * np.sin(s + np.pi)
    dirs = {
        1: (Rhip, d(1, -0.3, 0)), 2: (Rhip, d(-1, -0.3, 0)), 3: (Rh, d(0, 1, 0.05)),
        4: (Rhip, d(0, -np.cos(a_l), np.sin(a_l))), 5: (Rhip, d(0, -np.cos(a_r), np.sin(a_r))),
        6: (Rh, d(0, 1, 0.02)),
        7: (Rhip, d(0, -np.cos(a_l - k_l), np.sin(a_l - k_l))),
        8: (Rhip, d(0, -np.cos(a_r - k_r), np.sin(a_r - k_r))),
        9: (Rh, d(0, 1, -0.02)),
        10: (Rhip, d(0, -0.3 + 0.2 * np.sin(s), 1)), 11: (Rhip, d(0, -0.3 + 0.2 * np.sin(s + np.pi), 1)),
        12: (Rsh, d(0, 1, 0.05)), 13: (Rsh, d(1, 0.25, 0)), 14: (Rsh, d(-1, 0.25, 0)),
        15: (Rsh, d(0, 1, 0.3)), 16: (Rsh, d(1, -0.05, 0)), 17: (Rsh, d(-1, -0.05, 0)),
        18: (Rsh, d(0.1, -np.cos(b_l), np.sin(b_l))), 19: (Rsh, d(-0.1, -np.cos(b_r), np.sin(b_r))),
        20: (Rsh, d(0.05, -np.cos(b_l + 0.3), np.sin(b_l + 0.3))),
        21: (Rsh, d(-0.05, -np.cos(b_r + 0.3), np.sin(b_r + 0.3))),
    }
    fwd = np.stack([np.sin(heading), np.zeros(T), np.cos(heading)], axis=-1)
    step = speed / float(fps)
    root = np.zeros((T, 3))
    root[0] = [start_xz[0], 0.0, start_xz[1]]
    for i in range(1, T):
        root[i] = root[i - 1] + step * 0.5 * (fwd[i - 1] + fwd[i])
    root[:, 1] = 0.86 + 0.02 * np.cos(2 * s) + y_offset
    P = np.zeros((T, N_JOINTS, 3))
    P[:, 0] = root
    for j in range(1, N_JOINTS):
        R, dj = dirs[j]
        P[:, j] = P[:, PARENTS[j]] + lengths[j] * np.matmul(R, dj[..., None])[..., 0]
    return P


# ======================================================================================
# the deterministic noise of the tiny_hml golden file
# ======================================================================================

NOISE_FORMULA = ("numpy.float32(math.sin(0.37*(k+1) + 1.3*(r+1) + 0.011*f*(c+1) + 0.5*c) * 1.5)"
                 "  # float64 arithmetic, Python left-to-right evaluation, cast to float32;"
                 " k = 0..T (index into [T+1], 0 = x_T, k+1 = noise of sampler step k),"
                 " r = repetition, f = frame, c = feature")


def formula_noise(T1, R, N, F):
    """noise[k, r, f, c] = float32(math.sin(0.37*(k+1) + 1.3*(r+1) + 0.011*f*(c+1) + 0.5*c) * 1.5),
    shape [T1, R, N, F]. The argument is built with numpy float64 ops in Python's evaluation order
    ((0.37*(k+1) + 1.3*(r+1)) + (0.011*f)*(c+1)) + 0.5*c (IEEE ops, identical to the scalar
    expression); sin is libm's (math.sin), not numpy's SIMD sin, so C/C++ std::sin agrees."""
    k = np.arange(T1, dtype=np.float64).reshape(-1, 1, 1, 1)
    r = np.arange(R, dtype=np.float64).reshape(1, -1, 1, 1)
    f = np.arange(N, dtype=np.float64).reshape(1, 1, -1, 1)
    c = np.arange(F, dtype=np.float64).reshape(1, 1, 1, -1)
    arg = ((0.37 * (k + 1) + 1.3 * (r + 1)) + (0.011 * f) * (c + 1)) + 0.5 * c
    arg = np.ascontiguousarray(np.broadcast_to(arg, (T1, R, N, F)))
    flat = arg.ravel()
    s = np.fromiter(map(math.sin, flat.tolist()), dtype=np.float64, count=flat.size)
    return (s * 1.5).astype(np.float32).reshape(T1, R, N, F)


# ======================================================================================
# reference prediction pipeline
# ======================================================================================

def normalize_features(x, mean, std):
    """(x - mean) / std in float32."""
    x = np.asarray(x, dtype=np.float32)
    return ((x - np.asarray(mean, dtype=np.float32)) / np.asarray(std, dtype=np.float32)).astype(np.float32)


def denormalize_features(x, mean, std):
    """x * std + mean in float32."""
    x = np.asarray(x, dtype=np.float32)
    return (x * np.asarray(std, dtype=np.float32) + np.asarray(mean, dtype=np.float32)).astype(np.float32)


def predict(model, config, mean, std, input_features, text_embed, noise, guidance):
    """The full reference pipeline for an hml_vec model.

    input_features [G, 263] (de-normalised) -> normalise with mean / std (float32), zero-pad (in
    normalised space) to N frames (or cut to N), repeat for the R repetitions of ``noise``
    [T+1, R, N, F]; sample T steps with diffusion_ref (prefix = first prefix_frames frames,
    guidance as diffusion_ref.guided_output). Returns a dict of numpy arrays:
    motion_normalized [N, F], pred_features [R, N, F] (x * std + mean, float32), pred_xyz
    [R, N, 22, 3] (recover_from_ric), gt_xyz [G, 22, 3], unc_mode_divergence_xyz [N, 22, 3],
    unc_mode_divergence [N, 22] (R >= 2), unc_denoising [R, N, 22], unc_predicted_variance
    [R, N, 22] (learned variance only), final_logvar [R, N, F], step0_x0 [R, N, F],
    mpjpe_horizons_s, mpjpe_mm, denoising_steps (the k of the snapshots)."""
    import diffusion_ref
    N, F, T = config["n_frames"], config["n_feats"], config["diffusion_steps"]
    P = config["prefix_frames"]
    fps = config["fps"]
    x = normalize_features(input_features, mean, std)
    G = x.shape[0]
    motion = np.zeros((N, F), dtype=np.float32)
    motion[:min(G, N)] = x[:N]
    noise = np.asarray(noise, dtype=np.float32)
    R = noise.shape[1]
    motions = np.repeat(motion[None], R, axis=0)
    diff = diffusion_ref.Diffusion(config)
    out = diff.sample_loop(model, motions, text_embed, guidance, noise)
    final = out["final"]
    res = {"motion_normalized": motion}
    res["pred_features"] = denormalize_features(final, mean, std)
    res["pred_xyz"] = recover_from_ric(res["pred_features"])
    res["gt_xyz"] = recover_from_ric(np.asarray(input_features, dtype=np.float32))
    if R >= 2:
        sd, sm = mode_divergence(res["pred_xyz"])
        res["unc_mode_divergence_xyz"] = sd.astype(np.float32)
        res["unc_mode_divergence"] = sm.astype(np.float32)
    ks = denoising_snapshot_steps(T)
    snaps = np.stack([out["xt"][k + 1] if k + 1 < T else final for k in ks])
    res["unc_denoising"] = denoising_fluctuation(snaps).astype(np.float32)
    res["final_logvar"] = out["logvar"][T - 1].astype(np.float32)
    if config["learned_variance"]:
        res["unc_predicted_variance"] = predicted_variance(res["final_logvar"], std).astype(np.float32)
    res["step0_x0"] = out["x0"][0].astype(np.float32)
    hs, mm = mpjpe_by_horizon(res["pred_xyz"], res["gt_xyz"], P, fps)
    res["mpjpe_horizons_s"] = hs.astype(np.float32)
    res["mpjpe_mm"] = mm.astype(np.float32)
    res["denoising_steps"] = np.array(ks, dtype=np.int64)
    return res
