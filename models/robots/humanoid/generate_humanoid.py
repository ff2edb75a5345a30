#!/usr/bin/env python3
"""Writes humanoid.urdf: rhomp's upper-body humanoid (see README.md beside this file).

The numbers live here, once; the URDF is generated from them so that masses and inertias stay
consistent with the geometry (each link's inertia is that of a solid of uniform density filling
its collision primitive, or a small sphere for the joint-housing links without collision
geometry). Run:  python3 generate_humanoid.py > humanoid.urdf
"""
import math
import sys

# ---- geometry helpers -------------------------------------------------------------------------

def inertia_box(m, sx, sy, sz):
    return (m * (sy * sy + sz * sz) / 12, m * (sx * sx + sz * sz) / 12, m * (sx * sx + sy * sy) / 12)

def inertia_cylinder(m, r, l):
    side = m * (3 * r * r + l * l) / 12
    return (side, side, m * r * r / 2)

def inertia_sphere(m, r):
    i = 2 * m * r * r / 5
    return (i, i, i)

def inertia_capsule(m, r, l):
    """Solid capsule along z: a cylinder of length l and two hemispheres, uniform density."""
    v_cyl = math.pi * r * r * l
    v_sph = 4.0 / 3.0 * math.pi * r ** 3
    m_cyl = m * v_cyl / (v_cyl + v_sph)
    m_sph = m - m_cyl
    izz = m_cyl * r * r / 2 + 2 * m_sph * r * r / 5
    # hemispheres: own inertia about their centroid (83/320 m r^2) shifted to the capsule centre
    d = l / 2 + 3 * r / 8
    ixx = m_cyl * (3 * r * r + l * l) / 12 + m_sph * (83.0 / 320.0 * r * r + d * d)
    return (ixx, ixx, izz)

SHAPE_INERTIA = {
    "box": lambda m, g: inertia_box(m, *g["size"]),
    "cylinder": lambda m, g: inertia_cylinder(m, g["radius"], g["length"]),
    "capsule": lambda m, g: inertia_capsule(m, g["radius"], g["length"]),
    "sphere": lambda m, g: inertia_sphere(m, g["radius"]),
}

def fmt(values):
    return " ".join(f"{v:.6g}" for v in values)

# ---- the robot --------------------------------------------------------------------------------

links = []   # (name, mass, inertial origin xyz, geometry dict or None)
joints = []  # (name, type, parent, child, xyz, axis, lower, upper, velocity, effort)

def link(name, mass, geometry=None, xyz=(0, 0, 0)):
    links.append((name, mass, xyz, geometry))

def joint(name, parent, child, xyz, axis, lower, upper, velocity, effort):
    joints.append((name, "revolute", parent, child, xyz, axis, lower, upper, velocity, effort))

# Lower body stand-in (fixed base): a pedestal 0.78 m high.
link("base_link", 25.0, {"type": "box", "size": (0.26, 0.26, 0.78)}, (0, 0, 0.39))
# Torso: yaw at the waist, then pitch; chest box 0.20 x 0.30 x 0.30.
link("waist_link", 3.0, {"type": "cylinder", "radius": 0.11, "length": 0.08}, (0, 0, 0.04))
joint("torso_yaw", "base_link", "waist_link", (0, 0, 0.78), (0, 0, 1), -1.0, 1.0, 1.0, 80.0)
link("torso_link", 10.0, {"type": "box", "size": (0.20, 0.30, 0.30)}, (0, 0, 0.15))
joint("torso_pitch", "waist_link", "torso_link", (0, 0, 0.08), (0, 1, 0), -0.2, 0.6, 1.0, 120.0)
# Head: pan and tilt; a sphere of radius 0.09 whose top is at about 1.34 m.
link("neck_link", 0.3, xyz=(0, 0, 0.03))
joint("head_pan", "torso_link", "neck_link", (0, 0, 0.30), (0, 0, 1), -1.4, 1.4, 2.0, 10.0)
link("head_link", 2.5, {"type": "sphere", "radius": 0.09}, (0.0, 0, 0.03))
joint("head_tilt", "neck_link", "head_link", (0, 0, 0.06), (0, 1, 0), -0.5, 1.1, 2.0, 10.0)

def arm(side):
    s = 1.0 if side == "l" else -1.0
    p = side + "_"
    # Shoulder: pitch (y), roll (x), yaw (z) intersect at the shoulder centre, 0.22 m off the midline.
    link(p + "shoulder_link", 0.6, {"type": "sphere", "radius": 0.06})
    joint(p + "shoulder_pitch", "torso_link", p + "shoulder_link", (0, s * 0.22, 0.26), (0, 1, 0), -3.0, 1.0, 1.8, 60.0)
    link(p + "shoulder_roll_link", 0.4)
    # roll > 0 abducts the left arm (+y); mirrored for the right one
    lo, hi = (-0.3, 2.0) if s > 0 else (-2.0, 0.3)
    joint(p + "shoulder_roll", p + "shoulder_link", p + "shoulder_roll_link", (0, 0, 0), (1, 0, 0), lo, hi, 1.8, 60.0)
    link(p + "upper_arm_link", 1.8, {"type": "capsule", "radius": 0.045, "length": 0.22}, (0, 0, -0.15))
    joint(p + "shoulder_yaw", p + "shoulder_roll_link", p + "upper_arm_link", (0, 0, 0), (0, 0, 1), -1.6, 1.6, 2.0, 30.0)
    # Elbow 0.30 m below the shoulder; flexion is negative about y (brings the forearm forward).
    link(p + "forearm_link", 1.1, {"type": "capsule", "radius": 0.04, "length": 0.20}, (0, 0, -0.14))
    joint(p + "elbow", p + "upper_arm_link", p + "forearm_link", (0, 0, -0.30), (0, 1, 0), -2.6, 0.0, 2.0, 30.0)
    # Spherical wrist 0.27 m below the elbow: yaw (z), pitch (y), roll (x).
    link(p + "wrist_yaw_link", 0.15)
    joint(p + "wrist_yaw", p + "forearm_link", p + "wrist_yaw_link", (0, 0, -0.27), (0, 0, 1), -1.8, 1.8, 2.5, 8.0)
    link(p + "wrist_pitch_link", 0.15)
    joint(p + "wrist_pitch", p + "wrist_yaw_link", p + "wrist_pitch_link", (0, 0, 0), (0, 1, 0), -1.2, 1.2, 2.5, 8.0)
    # Palm: a capsule along the hand (6 cm wide and thick, 10 cm long), so that every pair with
    # the hands has an exact distance (no GJK).
    link(p + "hand_link", 0.4, {"type": "capsule", "radius": 0.03, "length": 0.04}, (0, 0, -0.055))
    joint(p + "wrist_roll", p + "wrist_pitch_link", p + "hand_link", (0, 0, 0), (1, 0, 0), -0.8, 0.8, 2.5, 8.0)
    # Two opposing fingers hinged at the bottom of the palm; q > 0 opens both (0 = closed).
    link(p + "finger_a_link", 0.05, {"type": "capsule", "radius": 0.012, "length": 0.06}, (0, 0, -0.04))
    joint(p + "finger_a", p + "hand_link", p + "finger_a_link", (0.015, 0, -0.10), (0, -1, 0), 0.0, 1.0, 2.0, 3.0)
    link(p + "finger_b_link", 0.05, {"type": "capsule", "radius": 0.012, "length": 0.06}, (0, 0, -0.04))
    joint(p + "finger_b", p + "hand_link", p + "finger_b_link", (-0.015, 0, -0.10), (0, 1, 0), 0.0, 1.0, 2.0, 3.0)

arm("l")
arm("r")

# Joint-housing links have no collision geometry: they sit inside the neighbouring shapes.
HOUSING_RADIUS = 0.04

def geometry_xml(g):
    if g["type"] == "box":
        return f'<box size="{fmt(g["size"])}"/>'
    if g["type"] == "sphere":
        return f'<sphere radius="{g["radius"]:.6g}"/>'
    return f'<{g["type"]} radius="{g["radius"]:.6g}" length="{g["length"]:.6g}"/>'

def write(out):
    out.write('<?xml version="1.0"?>\n')
    out.write("<!-- Generated by generate_humanoid.py; edit the numbers there. Capsules are a rhomp extension\n"
              "     (<capsule radius length>: length between the cap centres, axis z, as in SDF). -->\n")
    out.write('<robot name="rhomp_humanoid">\n')
    for name, mass, xyz, g in links:
        ixx, iyy, izz = SHAPE_INERTIA[g["type"]](mass, g) if g else inertia_sphere(mass, HOUSING_RADIUS)
        out.write(f'  <link name="{name}">\n')
        out.write(f'    <inertial>\n      <origin xyz="{fmt(xyz)}" rpy="0 0 0"/>\n      <mass value="{mass:.6g}"/>\n')
        out.write(f'      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>\n'
                  '    </inertial>\n')
        if g:
            out.write(f'    <collision>\n      <origin xyz="{fmt(xyz)}" rpy="0 0 0"/>\n'
                      f'      <geometry>{geometry_xml(g)}</geometry>\n    </collision>\n')
        out.write("  </link>\n")
    for name, kind, parent, child, xyz, axis, lower, upper, velocity, effort in joints:
        out.write(f'  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
                  f'    <origin xyz="{fmt(xyz)}" rpy="0 0 0"/>\n    <axis xyz="{fmt(axis)}"/>\n'
                  f'    <limit lower="{lower:.6g}" upper="{upper:.6g}" velocity="{velocity:.6g}" effort="{effort:.6g}"/>\n'
                  "  </joint>\n")
    out.write("</robot>\n")

if __name__ == "__main__":
    write(sys.stdout)
