"""URDF reading for planar (sagittal) robots: plain dataclasses, no CasADi.

Only what the planar model needs is kept: joint tree, joint origins in the
x-z plane, inertias about y, sole frames and the foot's heel/toe extent.
Every violation of the planar assumptions is a CodegenError naming the file
and the element.
"""

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

from .errors import CodegenError

# Joint order of q in y = [x, z, phi, q] (docs/architecture.md, conventions).
JOINT_ORDER = ["l_hip", "l_knee", "l_ankle", "r_hip", "r_knee", "r_ankle"]
SOLE_FRAMES = ["l_sole", "r_sole"]
AXIS_TOL = 1e-12


@dataclass
class Inertial:
    mass: float
    com_x: float  # CoM in the link frame [m]
    com_z: float
    iyy: float  # rotational inertia about the link's y axis at the CoM [kg m^2]


@dataclass
class Link:
    name: str
    inertial: Inertial | None
    # collision boxes as (x_min, x_max, z_min, z_max) in the link frame
    boxes: list = field(default_factory=list)


@dataclass
class Joint:
    name: str
    kind: str  # "revolute", "continuous" or "fixed"
    parent: str
    child: str
    ox: float  # origin in the parent frame [m]
    oz: float
    pitch: float  # origin rotation about y [rad]
    axis_sign: float  # +1 for axis +y, -1 for -y, 0 for fixed
    lower: float = -math.inf
    upper: float = math.inf
    effort: float = math.inf
    velocity: float = math.inf


@dataclass
class Robot:
    name: str
    path: str
    root: str
    links: dict  # name -> Link, in file order
    joints: list  # in file order
    sha256: str

    def joint(self, name):
        for j in self.joints:
            if j.name == name:
                return j
        raise KeyError(name)

    def parent_joint(self, link):
        for j in self.joints:
            if j.child == link:
                return j
        return None

    def total_mass(self):
        return sum(l.inertial.mass for l in self.links.values() if l.inertial)


def _floats(text, n, file, element, attr):
    try:
        vals = [float(v) for v in (text or "").split()]
    except ValueError:
        raise CodegenError(file, element, f"attribute '{attr}' is not a list of numbers: '{text}'")
    if len(vals) != n:
        raise CodegenError(file, element, f"attribute '{attr}' needs {n} numbers, got {len(vals)}")
    if not all(math.isfinite(v) for v in vals):
        raise CodegenError(file, element, f"attribute '{attr}' is not finite: '{text}'")
    return vals


def _origin(el, file, element):
    """(xyz, rpy) of an optional <origin> child."""
    o = el.find("origin")
    if o is None:
        return [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    xyz = _floats(o.get("xyz", "0 0 0"), 3, file, element, "origin xyz")
    rpy = _floats(o.get("rpy", "0 0 0"), 3, file, element, "origin rpy")
    return xyz, rpy


def _rot(rpy):
    """URDF fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]


def _is_pitch_only(rpy):
    return abs(rpy[0]) < AXIS_TOL and abs(rpy[2]) < AXIS_TOL


def _sym_eigs_3(a):
    """Eigenvalues of a symmetric 3x3 matrix (closed form), ascending."""
    p1 = a[0][1] ** 2 + a[0][2] ** 2 + a[1][2] ** 2
    q = (a[0][0] + a[1][1] + a[2][2]) / 3.0
    if p1 == 0.0:
        return sorted([a[0][0], a[1][1], a[2][2]])
    p2 = (a[0][0] - q) ** 2 + (a[1][1] - q) ** 2 + (a[2][2] - q) ** 2 + 2 * p1
    p = math.sqrt(p2 / 6.0)
    b = [[(a[i][j] - (q if i == j else 0.0)) / p for j in range(3)] for i in range(3)]
    det = (
        b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1])
        - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0])
        + b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0])
    )
    r = max(-1.0, min(1.0, det / 2.0))
    phi = math.acos(r) / 3.0
    e1 = q + 2 * p * math.cos(phi)
    e3 = q + 2 * p * math.cos(phi + 2 * math.pi / 3)
    return sorted([e1, 3 * q - e1 - e3, e3])


def _inertial(el, file, lname):
    elem = f"link '{lname}' <inertial>"
    m_el = el.find("mass")
    if m_el is None or m_el.get("value") is None:
        raise CodegenError(file, elem, "missing <mass value=...>")
    mass = _floats(m_el.get("value"), 1, file, elem, "mass value")[0]
    if mass <= 0.0:
        raise CodegenError(file, elem, f"mass must be positive, got {mass}")
    xyz, rpy = _origin(el, file, elem)
    i_el = el.find("inertia")
    if i_el is None:
        raise CodegenError(file, elem, "missing <inertia>")
    names = ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]
    vals = {}
    for n in names:
        if i_el.get(n) is None:
            raise CodegenError(file, elem, f"<inertia> lacks attribute '{n}'")
        vals[n] = _floats(i_el.get(n), 1, file, elem, f"inertia {n}")[0]
    inertia = [
        [vals["ixx"], vals["ixy"], vals["ixz"]],
        [vals["ixy"], vals["iyy"], vals["iyz"]],
        [vals["ixz"], vals["iyz"], vals["izz"]],
    ]
    eig = _sym_eigs_3(inertia)
    scale = max(1.0, max(abs(e) for e in eig))
    if eig[0] <= 1e-12 * scale:
        raise CodegenError(file, elem, f"inertia is not positive definite (eigenvalues {', '.join(f'{e:.6g}' for e in eig)})")
    if eig[0] + eig[1] < eig[2] * (1 - 1e-9):
        raise CodegenError(file, elem, "inertia violates the triangle inequality (not a physical body)")
    # Rotate the inertia into the link frame; only the y-y entry matters in the plane.
    r = _rot(rpy)
    iyy = sum(r[1][a] * inertia[a][b] * r[1][b] for a in range(3) for b in range(3))
    return Inertial(mass, xyz[0], xyz[2], iyy)


def _boxes(el, file, lname):
    out = []
    for c in el.findall("collision"):
        box = c.find("geometry/box")
        if box is None:
            continue
        elem = f"link '{lname}' <collision><box>"
        size = _floats(box.get("size"), 3, file, elem, "size")
        if min(size) <= 0:
            raise CodegenError(file, elem, f"box size must be positive, got {size}")
        xyz, rpy = _origin(c, file, elem)
        if not (_is_pitch_only(rpy) and abs(rpy[1]) < AXIS_TOL):
            raise CodegenError(file, elem, "a foot box must be axis-aligned with its link (rpy = 0 0 0)")
        out.append((xyz[0] - size[0] / 2, xyz[0] + size[0] / 2, xyz[2] - size[2] / 2, xyz[2] + size[2] / 2))
    return out


def _axis_sign(j_el, file, jname):
    elem = f"joint '{jname}' <axis>"
    a_el = j_el.find("axis")
    axis = _floats(a_el.get("xyz"), 3, file, elem, "xyz") if a_el is not None else [1.0, 0.0, 0.0]
    n = math.sqrt(sum(v * v for v in axis))
    if n == 0.0:
        raise CodegenError(file, elem, "zero axis")
    axis = [v / n for v in axis]
    if abs(axis[0]) > 1e-9 or abs(axis[2]) > 1e-9:
        raise CodegenError(file, elem, f"axis must be +y or -y for a planar robot, got {a_el.get('xyz') if a_el is not None else '1 0 0 (URDF default)'}")
    return 1.0 if axis[1] > 0 else -1.0


def read_urdf(path):
    """Parse and validate a planar biped URDF."""
    import hashlib

    file = str(path)
    try:
        raw = open(path, "rb").read()
    except OSError as e:
        raise CodegenError(file, "file", f"cannot read: {e.strerror}")
    sha = hashlib.sha256(raw).hexdigest()
    try:
        root_el = ET.fromstring(raw)
    except ET.ParseError as e:
        raise CodegenError(file, "XML", f"malformed: {e}")
    if root_el.tag != "robot":
        raise CodegenError(file, f"<{root_el.tag}>", "the root element must be <robot>")

    links = {}
    for l_el in root_el.findall("link"):
        name = l_el.get("name")
        if not name:
            raise CodegenError(file, "<link>", "missing attribute 'name'")
        if name in links:
            raise CodegenError(file, f"link '{name}'", "defined twice")
        in_el = l_el.find("inertial")
        links[name] = Link(name, _inertial(in_el, file, name) if in_el is not None else None, _boxes(l_el, file, name))

    joints = []
    for j_el in root_el.findall("joint"):
        name = j_el.get("name")
        kind = j_el.get("type")
        elem = f"joint '{name}'"
        if not name:
            raise CodegenError(file, "<joint>", "missing attribute 'name'")
        if kind not in ("revolute", "continuous", "fixed"):
            raise CodegenError(file, elem, f"type '{kind}' is not supported (revolute, continuous or fixed)")
        p_el, c_el = j_el.find("parent"), j_el.find("child")
        if p_el is None or c_el is None:
            raise CodegenError(file, elem, "needs <parent link=...> and <child link=...>")
        parent, child = p_el.get("link"), c_el.get("link")
        for role, ln in (("parent", parent), ("child", child)):
            if ln not in links:
                raise CodegenError(file, elem, f"{role} link '{ln}' is not defined")
        xyz, rpy = _origin(j_el, file, elem)
        if not _is_pitch_only(rpy):
            raise CodegenError(file, elem, f"origin rpy {rpy} leaves the sagittal plane (only pitch is allowed)")
        j = Joint(name, kind, parent, child, xyz[0], xyz[2], rpy[1], 0.0)
        if kind != "fixed":
            j.axis_sign = _axis_sign(j_el, file, name)
            lim = j_el.find("limit")
            if lim is not None:
                for attr in ("lower", "upper", "effort", "velocity"):
                    if lim.get(attr) is not None:
                        setattr(j, attr, _floats(lim.get(attr), 1, file, elem, f"limit {attr}")[0])
                if j.lower > j.upper:
                    raise CodegenError(file, f"{elem} <limit>", f"lower {j.lower} > upper {j.upper}")
        joints.append(j)

    children = [j.child for j in joints]
    for c in set(children):
        if children.count(c) > 1:
            raise CodegenError(file, f"link '{c}'", "has more than one parent joint")
    roots = [n for n in links if n not in children]
    if len(roots) != 1:
        raise CodegenError(file, "<robot>", f"needs exactly one root link, found {roots}")
    robot = Robot(root_el.get("name", "robot"), file, roots[0], links, joints, sha)

    moving = [j.name for j in joints if j.kind != "fixed"]
    for jn in JOINT_ORDER:
        if jn not in moving:
            raise CodegenError(file, f"joint '{jn}'", "missing (seawalk needs the revolute joints " + ", ".join(JOINT_ORDER) + ")")
    extra = [jn for jn in moving if jn not in JOINT_ORDER]
    if extra:
        raise CodegenError(file, f"joint '{extra[0]}'", "unexpected moving joint (the planar biped has exactly " + ", ".join(JOINT_ORDER) + ")")
    for s in SOLE_FRAMES:
        if s not in links:
            raise CodegenError(file, f"link '{s}'", "missing foot (sole) frame")
        pj = robot.parent_joint(s)
        if pj is None or pj.kind != "fixed":
            raise CodegenError(file, f"link '{s}'", "the sole frame must hang on a fixed joint below the foot")
    return merge_fixed_joints(robot)


def _compose(parent, child):
    """Planar origin of `child`'s frame in `parent`'s parent: (ox, oz, pitch)."""
    c, s = math.cos(parent.pitch), math.sin(parent.pitch)
    return (parent.ox + c * child.ox + s * child.oz, parent.oz - s * child.ox + c * child.oz, parent.pitch + child.pitch)


def _merge_inertial(a, b, joint):
    """Inertial of link `a` with `b` (given in the frame behind `joint`) rigidly attached."""
    if b is None:
        return a
    c, s = math.cos(joint.pitch), math.sin(joint.pitch)
    bx = joint.ox + c * b.com_x + s * b.com_z
    bz = joint.oz - s * b.com_x + c * b.com_z
    if a is None:
        return Inertial(b.mass, bx, bz, b.iyy)
    m = a.mass + b.mass
    cx = (a.mass * a.com_x + b.mass * bx) / m
    cz = (a.mass * a.com_z + b.mass * bz) / m
    # Parallel axes about y through the common CoM (distances in the x-z plane).
    iyy = a.iyy + a.mass * ((a.com_x - cx) ** 2 + (a.com_z - cz) ** 2) + b.iyy + b.mass * ((bx - cx) ** 2 + (bz - cz) ** 2)
    return Inertial(m, cx, cz, iyy)


def merge_fixed_joints(robot):
    """Merge every fixed joint's child into its parent link, as Pinocchio does:
    its mass and inertia join the parent's, its children hang on the parent
    with composed origins. Only the frames the model needs stay (the sole
    frames); sensor frames and massive fixed parts cost no kernel size."""
    links = dict(robot.links)
    joints = list(robot.joints)
    while True:
        j = next((j for j in joints if j.kind == "fixed" and j.child not in SOLE_FRAMES), None)
        if j is None:
            break
        child = links.pop(j.child)
        parent = links[j.parent]
        boxes = list(parent.boxes)
        if abs(j.pitch) < AXIS_TOL:
            boxes += [(b[0] + j.ox, b[1] + j.ox, b[2] + j.oz, b[3] + j.oz) for b in child.boxes]
        links[j.parent] = Link(parent.name, _merge_inertial(parent.inertial, child.inertial, j), boxes)
        rest = []
        for k in joints:
            if k is j:
                continue
            if k.parent == child.name:
                ox, oz, pitch = _compose(j, k)
                k = Joint(k.name, k.kind, j.parent, k.child, ox, oz, pitch, k.axis_sign, k.lower, k.upper, k.effort, k.velocity)
            rest.append(k)
        joints = rest
    return Robot(robot.name, robot.path, robot.root, links, joints, robot.sha256)


def foot_extent(robot, sole):
    """(heel, toe) of the foot along the sole frame's x axis, from the foot's collision box."""
    pj = robot.parent_joint(sole)
    foot = robot.links[pj.parent]
    if not foot.boxes:
        raise CodegenError(robot.path, f"link '{foot.name}'", f"no <collision><box> giving the heel/toe extent of '{sole}'")
    if abs(pj.pitch) > AXIS_TOL:
        raise CodegenError(robot.path, f"joint '{pj.name}'", "the sole frame must be parallel to its foot (pitch 0)")
    x0 = min(b[0] for b in foot.boxes) - pj.ox
    x1 = max(b[1] for b in foot.boxes) - pj.ox
    if not (x0 < 0.0 < x1):
        raise CodegenError(robot.path, f"link '{foot.name}' <collision>", f"the sole frame must lie between heel and toe (heel {x0}, toe {x1})")
    return x0, x1
