#!/usr/bin/env python3
"""Writes the project's robot models (robots/*.urdf) from published figures.

Reads the numbers (joint origins, axes, limits; link masses, centres of mass,
inertia tensors) of a reference description and writes a fresh, minimal URDF:
links with inertials and joints with origin, axis and limit, in depth-first
order from the root, with no geometry, meshes, dynamics, gazebo or
transmission data. Number strings are written exactly as published (only
surrounding whitespace is normalised), so the kinematics are bit-identical.

usage: write_urdf.py REFERENCE.urdf HEADER.txt OUT.urdf
"""
import sys
import xml.etree.ElementTree as ET


def norm(s):
    return " ".join(s.split())


def attrs(el, keys):
    return " ".join(f'{k}="{norm(el.get(k))}"' for k in keys if el is not None and el.get(k) is not None)


def main(ref, header, out):
    robot = ET.parse(ref).getroot()
    links = {l.get("name"): l for l in robot.findall("link")}
    joints = robot.findall("joint")
    children = {}
    has_parent = set()
    for j in joints:
        children.setdefault(j.find("parent").get("link"), []).append(j)
        has_parent.add(j.find("child").get("link"))
    roots = [n for n in links if n not in has_parent]
    assert len(roots) == 1, roots
    lines = ['<?xml version="1.0"?>', "<!--"]
    lines += [l.rstrip() for l in open(header).read().strip().splitlines()]
    lines += ["-->", f'<robot name="{robot.get("name")}">']

    def link(name, depth):
        el = links[name]
        inertial = el.find("inertial")
        if inertial is None:
            lines.append(f'  <link name="{name}"/>')
        else:
            lines.append(f'  <link name="{name}">')
            lines.append("    <inertial>")
            o = inertial.find("origin")
            if o is not None and (o.get("xyz") or o.get("rpy")):
                lines.append(f"      <origin {attrs(o, ['xyz', 'rpy'])}/>")
            lines.append(f'      <mass value="{norm(inertial.find("mass").get("value"))}"/>')
            i = inertial.find("inertia")
            lines.append(f"      <inertia {attrs(i, ['ixx', 'ixy', 'ixz', 'iyy', 'iyz', 'izz'])}/>")
            lines.append("    </inertial>")
            lines.append("  </link>")
        for j in children.get(name, []):
            kind = j.get("type")
            lines.append(f'  <joint name="{j.get("name")}" type="{kind}">')
            lines.append(f'    <parent link="{name}"/>')
            child = j.find("child").get("link")
            lines.append(f'    <child link="{child}"/>')
            o = j.find("origin")
            if o is not None:
                lines.append(f"    <origin {attrs(o, ['xyz', 'rpy'])}/>")
            if kind != "fixed":
                a = j.find("axis")
                if a is not None:
                    lines.append(f"    <axis {attrs(a, ['xyz'])}/>")
                lim = j.find("limit")
                if lim is not None:
                    lines.append(f"    <limit {attrs(lim, ['lower', 'upper', 'effort', 'velocity'])}/>")
            lines.append("  </joint>")
            link(child, depth + 1)

    link(roots[0], 0)
    lines.append("</robot>")
    open(out, "w").write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main(*sys.argv[1:])
