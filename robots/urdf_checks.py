"""Checks a URDF's text before anything else reads it: encoding, XML, tree, numbers, meshes.

Pinocchio (urdfdom) and yourdfpy stop at the first problem with terse messages, recurse on deep
trees, and some of their choices are silently wrong (a collision element with a NaN scale is
skipped, a joint that is its own parent becomes a one-joint robot). This module reads the file
once with expat, keeping every element's line, and refuses what cannot be right with an
:class:`~robots.errors.InvalidUrdfError` subclass that names the line, the element and the fix.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from xml.parsers import expat

from robots.errors import (
    BadMeshError,
    BadUrdfValueError,
    InvalidUrdfError,
    NotUrdfError,
    NotXmlError,
    UnsupportedJointError,
    UrdfEncodingError,
    UrdfTreeError,
)

__all__ = [
    "JOINT_TYPES",
    "MAX_DEPTH",
    "MAX_JOINTS",
    "MAX_MESH_BYTES",
    "MAX_SCALE",
    "MAX_URDF_BYTES",
    "CheckedXml",
    "check_mesh_file",
    "check_urdf_text",
    "parse_urdf_file",
]

#: The joint types of the URDF specification.
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
#: Deepest element nesting accepted (a URDF needs 5: robot/link/visual/geometry/mesh).
MAX_DEPTH = 64
#: Most joints accepted: Pinocchio's Data grows with the square of the joint count
#: (300 joints take 2.5 s, 1000 exhaust the memory).
MAX_JOINTS = 200
#: Largest URDF file read [bytes].
MAX_URDF_BYTES = 64 * 2**20
#: Largest mesh file read [bytes].
MAX_MESH_BYTES = 256 * 2**20
#: Largest |mesh scale| and smallest non-zero one (a 1e9 scale swallows every collision pair).
MAX_SCALE, MIN_SCALE = 1e3, 1e-6
#: Largest primitive size (box side, radius, length) [m] and origin coordinate [m].
MAX_SIZE, MAX_COORD = 100.0, 1e4

_AXIS_NEEDED = ("revolute", "continuous", "prismatic", "planar")
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
_NONFINITE = re.compile(r"^[+-]?(nan|inf|infinity)$", re.IGNORECASE)
_SHAPES = {"box": ("size",), "cylinder": ("radius", "length"), "sphere": ("radius",)}
_SHAPES |= {"capsule": ("radius", "length"), "mesh": ("filename",)}
# children a URDF element may hold once
_SINGLE = {
    "joint": ("parent", "child", "origin", "axis", "limit", "mimic", "dynamics"),
    "inertial": ("origin", "mass", "inertia"),
    "visual": ("origin", "geometry"),
    "collision": ("origin", "geometry"),
}


@dataclass(frozen=True)
class CheckedXml:
    """A URDF's element tree with the source line of each element (``line(el)``)."""

    path: str
    root: ET.Element
    lines: dict

    def line(self, el: ET.Element) -> int | None:
        return self.lines.get(el)


def _short(s: str, n: int = 60) -> str:
    return s if len(s) <= n else s[: n - 3] + "..."


def _decode_check(path: str, data: bytes) -> None:
    """Refuse UTF-16/32 and any file that is not UTF-8 (ASCII is UTF-8)."""
    boms = {
        b"\xff\xfe\x00\x00": "UTF-32",
        b"\x00\x00\xfe\xff": "UTF-32",
        b"\xff\xfe": "UTF-16",
        b"\xfe\xff": "UTF-16",
    }
    head = data[:4]
    for bom, name in boms.items():
        if head.startswith(bom):
            raise UrdfEncodingError(path, 1, "the file", f"it is {name}-encoded", _ENCODING_FIX)
    if len(data) >= 2 and (data[0] == 0 or data[1] == 0):
        raise UrdfEncodingError(
            path, 1, "the file", "it is UTF-16-encoded (no byte-order mark)", _ENCODING_FIX
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise UrdfEncodingError(
            path,
            line,
            "the file",
            f"byte 0x{data[exc.start]:02x} is not UTF-8 (a latin-1 file?)",
            _ENCODING_FIX,
        ) from None
    first = text.split("?>", 1)[0] if text.lstrip().startswith("<?xml") else ""
    if "encoding" in first and not text.isascii():
        enc = first.split("encoding", 1)[1].split("=", 1)[-1].strip().split()[0].strip("'\"")
        if enc.lower().replace("_", "-") not in ("utf-8", "utf8"):
            raise UrdfEncodingError(
                path,
                1,
                "the XML declaration",
                f"it declares encoding {enc!r} for a file with non-ASCII characters",
                _ENCODING_FIX,
            )


_ENCODING_FIX = (
    "save the URDF as UTF-8 (e.g. `iconv -f LATIN1 -t UTF-8 in.urdf > out.urdf`) with"
    ' <?xml version="1.0" encoding="UTF-8"?>'
)


def _parse(path: str, data: bytes) -> CheckedXml:
    parser = expat.ParserCreate()
    stack: list[ET.Element] = []
    lines: dict = {}
    holder: list[ET.Element] = []

    def start(tag, attrs):
        if len(stack) >= MAX_DEPTH:
            raise UrdfTreeError(
                path,
                parser.CurrentLineNumber,
                f"element <{_short(tag, 30)}>",
                f"elements nest more than {MAX_DEPTH} deep",
                "remove the nesting (a URDF needs 5 levels: robot/link/visual/geometry/mesh)",
            )
        el = ET.Element(tag, attrs)
        lines[el] = parser.CurrentLineNumber
        if stack:
            stack[-1].append(el)
        else:
            holder.append(el)
        stack.append(el)

    def end(tag):
        stack.pop()

    def entity(name, *args):
        raise InvalidUrdfError(
            path,
            parser.CurrentLineNumber,
            f"<!ENTITY {_short(str(name), 30)}>",
            "the file declares XML entities, which irmt does not expand",
            "write the values out in the URDF (run xacro first if it came from a .xacro)",
        )

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.EntityDeclHandler = entity
    try:
        parser.Parse(data, True)
    except expat.ExpatError as exc:
        raise NotXmlError(path, exc.lineno, exc.offset, expat.ErrorString(exc.code)) from None
    if not holder:
        raise NotXmlError(path, None, None, "no root element")
    return CheckedXml(path, holder[0], lines)


def parse_urdf_file(path: str | Path) -> CheckedXml:
    """Read, decode and parse a URDF file, then run :func:`check_urdf_text`'s checks."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > MAX_URDF_BYTES:
            raise InvalidUrdfError(
                str(p),
                None,
                "the file",
                f"it is {size / 2**20:.0f} MiB, over the {MAX_URDF_BYTES // 2**20} MiB limit",
                "a URDF is a small text file: check that this is the right file",
            )
        data = p.read_bytes()
    except OSError as exc:
        raise NotUrdfError(str(p), f"it cannot be read ({exc.strerror or exc})") from None
    return check_urdf_text(str(p), data)


def check_urdf_text(path: str, data: bytes) -> CheckedXml:
    """Check a URDF's bytes: encoding, XML, the ``<robot>`` root, the joint tree, every number.

    ``path`` is only used in messages. Returns the element tree with source lines.
    """
    _decode_check(path, data)
    doc = _parse(path, data)
    root = doc.root
    if root.tag != "robot":
        raise NotUrdfError(path, f"the root element is <{root.tag}>, a URDF's is <robot>")
    for el in root.iter():
        xacro = el.tag.startswith("xacro:") or any(
            "${" in v or "$(" in v for v in el.attrib.values()
        )
        if xacro:
            raise InvalidUrdfError(
                path,
                doc.line(el),
                f"element <{_short(el.tag, 30)}>",
                "this is a xacro file (macros, ${...} or $(...)), not a URDF yet",
                "expand it first: `xacro arm.urdf.xacro > arm.urdf`, then load arm.urdf",
            )
    links = root.findall("link")
    if not links:
        raise NotUrdfError(path, "it has no <link> element")
    _Checker(doc).run()
    return doc


class _Checker:
    def __init__(self, doc: CheckedXml):
        self.doc = doc
        self.path = doc.path

    # -- numbers ----------------------------------------------------------------------------

    def floats(
        self,
        el: ET.Element,
        attr: str,
        n: int,
        element: str,
        fix: str,
        *,
        bound: float | None = None,
    ) -> tuple[float, ...] | None:
        s = el.get(attr)
        if s is None:
            return None
        shown = f'<{el.tag} {attr}="{_short(s)}">'
        parts = s.split()
        line = self.doc.line(el)
        if len(parts) != n:
            raise BadUrdfValueError(
                self.path, line, element, f"{shown} needs {n} number(s), got {len(parts)}", fix
            )
        if not all(_NUMBER.match(x) or _NONFINITE.match(x) for x in parts):
            # the C++ parsers read plain decimals only: no "1_0", "0x10" or ",5"
            raise BadUrdfValueError(self.path, line, element, f"{shown} is not a number", fix)
        vals = tuple(float(x) for x in parts)
        if not all(math.isfinite(v) for v in vals):
            raise BadUrdfValueError(
                self.path, line, element, f"{shown} is not finite (NaN or inf)", fix
            )
        if bound is not None and any(abs(v) > bound for v in vals):
            raise BadUrdfValueError(self.path, line, element, f"{shown} is beyond ±{bound:g}", fix)
        return vals

    def origin(self, parent: ET.Element, element: str) -> None:
        for o in parent.findall("origin"):
            fix = "give the origin as finite metres (xyz) and radians (rpy)"
            self.floats(o, "xyz", 3, element, fix, bound=MAX_COORD)
            self.floats(o, "rpy", 3, element, fix)

    # -- links ------------------------------------------------------------------------------

    def link(self, lk: ET.Element) -> None:
        name = lk.get("name")
        element = f"link {name!r}"
        for inertial in lk.findall("inertial"):
            self.origin(inertial, element)
            for m in inertial.findall("mass"):
                (mass,) = self.floats(m, "value", 1, element, "give the mass in kg") or (0.0,)
                if mass < 0:
                    raise BadUrdfValueError(
                        self.path,
                        self.doc.line(m),
                        element,
                        f"the mass {mass:g} is negative",
                        "give the mass in kg (>= 0)",
                    )
            for inertia in inertial.findall("inertia"):
                for a in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
                    self.floats(inertia, a, 1, element, "give finite inertias [kg m^2]")
        for kind in ("visual", "collision"):
            for part in lk.findall(kind):
                self.origin(part, element)
                for geom in part.findall("geometry"):
                    self.geometry(geom, f"{element} {kind}")

    def geometry(self, geom: ET.Element, element: str) -> None:
        def positive(el, attr, n):
            fix = f"give <{el.tag} {attr}> as {n} positive size(s) in metres, at most {MAX_SIZE:g}"
            vals = self.floats(el, attr, n, element, fix, bound=MAX_SIZE)
            if vals is not None and min(vals) <= 0:
                raise BadUrdfValueError(
                    self.path,
                    self.doc.line(el),
                    element,
                    f'<{el.tag} {attr}="{el.get(attr)}"> is not positive',
                    fix,
                )

        shapes = [el for el in geom if el.tag in _SHAPES]
        if len(shapes) != 1 or len(geom) != 1:
            raise BadUrdfValueError(
                self.path,
                self.doc.line(geom),
                element,
                f"<geometry> holds {len(geom)} element(s), {len(shapes)} of them a shape",
                f"give exactly one shape: {', '.join(f'<{s}>' for s in _SHAPES)}",
            )
        shape = shapes[0]
        missing = [a for a in _SHAPES[shape.tag] if shape.get(a) is None]
        if missing:
            raise BadUrdfValueError(
                self.path,
                self.doc.line(shape),
                element,
                f"<{shape.tag}> has no {missing[0]}=",
                f"give <{shape.tag} {' '.join(f'{a}=...' for a in _SHAPES[shape.tag])}>",
            )
        for box in geom.findall("box"):
            positive(box, "size", 3)
        for shape in geom.findall("cylinder") + geom.findall("capsule"):
            positive(shape, "radius", 1)
            positive(shape, "length", 1)
        for sphere in geom.findall("sphere"):
            positive(sphere, "radius", 1)
        for mesh in geom.findall("mesh"):
            line = self.doc.line(mesh)
            fn = mesh.get("filename", "")
            if not fn.strip():
                raise BadUrdfValueError(
                    self.path, line, element, "<mesh> has no filename", "give the mesh's path"
                )
            fix = (
                f"give the mesh scale as 3 non-zero numbers with |s| between {MIN_SCALE:g} and"
                f" {MAX_SCALE:g} (0.001 for a mesh in millimetres)"
            )
            vals = self.floats(mesh, "scale", 3, f"{element} mesh {_short(fn)!r}", fix)
            if vals is not None and any(not MIN_SCALE <= abs(v) <= MAX_SCALE for v in vals):
                raise BadUrdfValueError(
                    self.path,
                    line,
                    f"{element} mesh {_short(fn)!r}",
                    f'scale="{mesh.get("scale")}" is zero or absurd',
                    fix,
                )

    # -- joints -----------------------------------------------------------------------------

    def joint(self, j: ET.Element, links: set[str]) -> tuple[str, str]:
        name = j.get("name")
        line = self.doc.line(j)
        element = f"joint {name!r}"
        jtype = j.get("type")
        if jtype not in JOINT_TYPES:
            raise UnsupportedJointError(
                self.path,
                line,
                element,
                f"type {_short(str(jtype), 30)!r} is not a URDF joint type",
                f"use one of {', '.join(JOINT_TYPES)}",
            )
        parent, child = self.joint_ends(j, links, line, element)
        self.origin(j, element)
        self.joint_axis(j, jtype, element)
        self.joint_limit(j, jtype, line, element)
        self.joint_numbers(j, element)
        return parent, child

    def joint_ends(
        self, j: ET.Element, links: set[str], line: int | None, element: str
    ) -> tuple[str, str]:
        """The joint's parent and child links: both links of the URDF, and different."""
        ends = []
        for tag in ("parent", "child"):
            el = j.find(tag)
            link = None if el is None else el.get("link")
            if link is None or link not in links:
                shown = "missing" if link is None else f"{_short(link)!r}, not a link of the URDF"
                raise UrdfTreeError(
                    self.path,
                    line,
                    element,
                    f"its <{tag} link=...> is {shown}",
                    "name one of the links: "
                    + _short(", ".join(sorted(n for n in links if n)), 200),
                )
            ends.append(link)
        parent, child = ends
        if parent == child:
            raise UrdfTreeError(
                self.path,
                line,
                element,
                f"it is its own parent (parent and child are both link {parent!r})",
                "a joint connects two different links: fix its <parent> or <child>",
            )
        return parent, child

    def joint_axis(self, j: ET.Element, jtype: str, element: str) -> None:
        """A finite axis, non-zero where the joint type moves along it."""
        axis = j.find("axis")
        if axis is not None:
            vals = self.floats(axis, "xyz", 3, element, "give the axis as a unit 3-vector")
            if jtype in _AXIS_NEEDED and vals is not None and math.hypot(*vals) < 1e-9:
                raise BadUrdfValueError(
                    self.path,
                    self.doc.line(axis),
                    element,
                    f'the {jtype} joint\'s <axis xyz="{axis.get("xyz")}"> is the zero vector',
                    'give the joint\'s axis as a unit 3-vector, e.g. xyz="0 0 1"',
                )

    def joint_limit(self, j: ET.Element, jtype: str, line: int | None, element: str) -> None:
        """The <limit> a revolute or prismatic joint needs: effort and velocity given and not
        negative, lower <= upper."""
        lim = j.find("limit")
        if lim is None and jtype in ("revolute", "prismatic"):
            raise BadUrdfValueError(
                self.path,
                line,
                element,
                f"the {jtype} joint has no <limit>",
                'add <limit lower="..." upper="..." effort="..." velocity="..."/> (a URDF'
                ' requires it), or make the joint "continuous"',
            )
        if lim is not None:
            fix = "give finite limits: lower <= upper [rad or m], effort >= 0, velocity >= 0"
            for a in ("effort", "velocity"):
                if lim.get(a) is None:
                    raise BadUrdfValueError(
                        self.path,
                        self.doc.line(lim),
                        element,
                        f"its <limit> has no {a}= (a URDF requires effort and velocity)",
                        f'add {a}="..." to the <limit> (velocity in rad/s or m/s)',
                    )
            got = {a: self.floats(lim, a, 1, element, fix) for a in ("lower", "upper")}
            for a in ("effort", "velocity"):
                v = self.floats(lim, a, 1, element, fix)
                if v is not None and v[0] < 0:
                    raise BadUrdfValueError(
                        self.path,
                        self.doc.line(lim),
                        element,
                        f'<limit {a}="{lim.get(a)}"> is negative',
                        f"give the {a} limit as a positive number",
                    )
            lo, hi = got["lower"], got["upper"]
            if jtype in ("revolute", "prismatic") and lo and hi and lo[0] > hi[0]:
                raise BadUrdfValueError(
                    self.path,
                    self.doc.line(lim),
                    element,
                    f"lower limit {lo[0]:g} is above upper limit {hi[0]:g}",
                    "swap them",
                )

    def joint_numbers(self, j: ET.Element, element: str) -> None:
        """Finite numbers in the joint's <dynamics>, <safety_controller>, <calibration> and
        <mimic>."""
        for tag, attrs in (
            ("dynamics", ("damping", "friction")),
            ("safety_controller", ("soft_lower_limit", "soft_upper_limit", "k_position")),
            ("safety_controller", ("k_velocity",)),
            ("calibration", ("rising", "falling")),
            ("mimic", ("multiplier", "offset")),
        ):
            for el in j.findall(tag):
                for a in attrs:
                    self.floats(el, a, 1, element, f"give <{tag} {a}> as a finite number")

    # -- the whole tree ---------------------------------------------------------------------

    def single_children(self) -> None:
        """Refuse a second <child>, <origin>, <limit>... where a URDF allows one (the parsers
        would each keep a different one)."""
        single = dict(_SINGLE, link=("inertial",))
        for parent in [*self.doc.root.findall("joint"), *self.doc.root.findall("link")]:
            kinds = [parent, *parent.findall("inertial"), *parent.findall("visual")]
            kinds += parent.findall("collision")
            for el in kinds:
                for tag in single.get(el.tag, ()):
                    found = el.findall(tag)
                    if len(found) > 1:
                        who = f"{parent.tag} {parent.get('name')!r}"
                        raise UrdfTreeError(
                            self.path,
                            self.doc.line(found[1]),
                            who,
                            f"<{el.tag}> holds {len(found)} <{tag}> elements",
                            f"keep one <{tag}>",
                        )

    def named(self, elements: list[ET.Element], kind: str) -> dict[str, ET.Element]:
        """``elements`` (all <link> or all <joint>) by name; each must have its own."""
        out: dict[str, ET.Element] = {}
        for e in elements:
            name = e.get("name")
            if not name:
                raise UrdfTreeError(
                    self.path,
                    self.doc.line(e),
                    f"a <{kind}>",
                    "it has no name",
                    'give it name="..."',
                )
            if name in out:
                raise UrdfTreeError(
                    self.path,
                    self.doc.line(e),
                    f"{kind} {name!r}",
                    f"the name is used twice (also at line {self.doc.line(out[name])})",
                    f"give every {kind} its own name",
                )
            out[name] = e
        return out

    def run(self) -> None:
        root, doc, path = self.doc.root, self.doc, self.path
        self.single_children()
        links = self.named(root.findall("link"), "link")
        joints = root.findall("joint")
        if len(joints) > MAX_JOINTS:
            raise UrdfTreeError(
                path,
                None,
                "the robot",
                f"it has {len(joints)} joints, more than the {MAX_JOINTS} irmt loads",
                "load a URDF of the arm alone",
            )
        names = self.named(joints, "joint")
        parent_of: dict[str, tuple[str, str]] = {}
        children: dict[str, list[str]] = {}
        for j in joints:
            name = j.get("name")
            parent, child = self.joint(j, set(links))
            if child in parent_of:
                other = parent_of[child][0]
                raise UrdfTreeError(
                    path,
                    doc.line(j),
                    f"joint {name!r}",
                    f"link {child!r} already has parent joint {other!r}: a link has one parent",
                    "a URDF is a tree: close kinematic loops outside the URDF, or drop one joint",
                )
            parent_of[child] = (name, parent)
            children.setdefault(parent, []).append(child)
        for j in joints:
            for m in j.findall("mimic"):
                target = m.get("joint")
                if target not in names or target == j.get("name"):
                    raise UrdfTreeError(
                        path,
                        doc.line(m),
                        f"joint {j.get('name')!r}",
                        f"<mimic joint={_short(str(target))!r}> names no other joint",
                        "name the joint it follows",
                    )
        for lk in links.values():
            self.link(lk)
        roots = [n for n in links if n not in parent_of]
        if not roots:
            cycle = self.cycle(next(iter(links)), parent_of)
            raise UrdfTreeError(
                path, None, "joints " + ", ".join(cycle), "they form a loop", _LOOP_FIX
            )
        if len(roots) > 1:
            raise UrdfTreeError(
                path,
                None,
                "the robot",
                f"it has {len(roots)} root links ({_short(', '.join(roots), 200)}): links not"
                " connected by joints",
                "connect every link to the tree with a joint (one root link)",
            )
        seen = {roots[0]}
        todo = [roots[0]]
        while todo:  # iterative: a chain of any length
            for c in children.get(todo.pop(), []):
                if c not in seen:
                    seen.add(c)
                    todo.append(c)
        lost = [n for n in links if n not in seen]
        if lost:
            cycle = self.cycle(lost[0], parent_of)
            raise UrdfTreeError(
                path, None, "joints " + ", ".join(cycle), "they form a loop", _LOOP_FIX
            )

    @staticmethod
    def cycle(link: str, parent_of: dict) -> list[str]:
        order: list[str] = []
        seen: dict[str, int] = {}
        while link not in seen and link in parent_of:
            seen[link] = len(order)
            joint, link = parent_of[link]
            order.append(joint)
        return order[seen.get(link, 0) :][:10]


_LOOP_FIX = "a URDF is a tree: remove one joint of the loop (close loops outside the URDF)"


def check_mesh_file(urdf: str, link: str, filename: str, resolved: str) -> None:
    """Refuse a mesh file that is too big, empty, or not the mesh it claims to be
    (binary STL whose triangle count does not match its size; OBJ without faces, or faces that
    name missing vertices). Other formats are left to the mesh loader."""
    p = Path(resolved)
    element = f"link {link!r} mesh {_short(filename)!r}"
    fix = "re-export the mesh (STL, OBJ or DAE) or point the URDF at the right file"
    size = p.stat().st_size
    if size == 0:
        raise BadMeshError(urdf, None, element, f"{resolved} is empty", fix)
    if size > MAX_MESH_BYTES:
        raise BadMeshError(
            urdf,
            None,
            element,
            f"{resolved} is {size / 2**20:.0f} MiB, over {MAX_MESH_BYTES // 2**20} MiB",
            "decimate the mesh",
        )
    suffix = p.suffix.lower()
    if suffix == ".stl":
        with p.open("rb") as f:
            head = f.read(84)
            ascii_stl = head.lstrip().startswith(b"solid") and b"facet" in f.read(4096)
        if ascii_stl:
            return
        if size < 84:
            raise BadMeshError(urdf, None, element, f"{resolved} is a truncated STL", fix)
        n = int.from_bytes(head[80:84], "little")
        if n == 0:
            raise BadMeshError(urdf, None, element, f"{resolved} holds no triangle", fix)
        if size != 84 + 50 * n:
            raise BadMeshError(
                urdf,
                None,
                element,
                f"{resolved} says it holds {n} triangles ({84 + 50 * n} bytes) but has"
                f" {size} bytes",
                fix,
            )
    elif suffix == ".obj":
        vertices = faces = 0
        worst = 0
        with p.open("rb") as f:
            for raw in f:
                if raw.startswith(b"v "):
                    vertices += 1
                elif raw.startswith(b"f "):
                    faces += 1
                    for tok in raw.split()[1:]:
                        try:
                            worst = max(worst, abs(int(tok.split(b"/", 1)[0])))
                        except ValueError:
                            raise BadMeshError(
                                urdf, None, element, f"{resolved} has a bad face line", fix
                            ) from None
        if faces == 0 or vertices < 3:
            raise BadMeshError(
                urdf, None, element, f"{resolved} holds no face ({vertices} vertices)", fix
            )
        if worst > vertices:
            raise BadMeshError(
                urdf,
                None,
                element,
                f"{resolved} has a face on vertex {worst} but only {vertices} vertices",
                fix,
            )
