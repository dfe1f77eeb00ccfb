"""A minimal STEP (AP214) writer for axis-aligned boxes, so tests can exercise STEP input
without shipping CAD files. Each box is one B-rep solid of six planar faces."""

from __future__ import annotations


def box_step(lo, hi, name: str = "block") -> str:
    ents: list[str] = []

    def add(text: str) -> int:
        ents.append(text)
        return len(ents)

    ctx = add("APPLICATION_CONTEXT('automotive design')")
    add(f"APPLICATION_PROTOCOL_DEFINITION('international standard','automotive_design',2000,#{ctx})")
    pctx = add(f"PRODUCT_CONTEXT('',#{ctx},'mechanical')")
    prod = add(f"PRODUCT('{name}','{name}','',(#{pctx}))")
    form = add(f"PRODUCT_DEFINITION_FORMATION('','',#{prod})")
    dctx = add(f"PRODUCT_DEFINITION_CONTEXT('part definition',#{ctx},'design')")
    pdef = add(f"PRODUCT_DEFINITION('design','',#{form},#{dctx})")
    pshape = add(f"PRODUCT_DEFINITION_SHAPE('','',#{pdef})")
    length = add("(LENGTH_UNIT()NAMED_UNIT(*)SI_UNIT(.MILLI.,.METRE.))")
    angle = add("(NAMED_UNIT(*)PLANE_ANGLE_UNIT()SI_UNIT($,.RADIAN.))")
    solid_angle = add("(NAMED_UNIT(*)SI_UNIT($,.STERADIAN.)SOLID_ANGLE_UNIT())")
    unc = add(f"UNCERTAINTY_MEASURE_WITH_UNIT(LENGTH_MEASURE(1.E-07),#{length},'distance_accuracy_value','')")
    gctx = add(f"(GEOMETRIC_REPRESENTATION_CONTEXT(3)GLOBAL_UNCERTAINTY_ASSIGNED_CONTEXT((#{unc}))"
               f"GLOBAL_UNIT_ASSIGNED_CONTEXT((#{length},#{angle},#{solid_angle}))REPRESENTATION_CONTEXT('',''))")

    def pt(p):
        return add("CARTESIAN_POINT('',(%s))" % ",".join(f"{float(c):.6f}" for c in p))

    def direction(d):
        return add("DIRECTION('',(%s))" % ",".join(f"{float(c):.1f}" for c in d))

    x0, y0, z0 = lo
    x1, y1, z1 = hi
    corners = {(i, j, k): (x1 if i else x0, y1 if j else y0, z1 if k else z0)
               for i in (0, 1) for j in (0, 1) for k in (0, 1)}
    verts = {key: add(f"VERTEX_POINT('',#{pt(c)})") for key, c in corners.items()}
    edges = {}

    def edge(a, b):
        """An oriented edge from corner a to corner b, sharing one EDGE_CURVE per pair."""
        key = tuple(sorted((a, b)))
        if key not in edges:
            p, q = corners[key[0]], corners[key[1]]
            d = [q[i] - p[i] for i in range(3)]
            lng = max(abs(c) for c in d)
            vec = add(f"VECTOR('',#{direction([c / lng for c in d])},{lng:.6f})")
            line = add(f"LINE('',#{pt(p)},#{vec})")
            edges[key] = add(f"EDGE_CURVE('',#{verts[key[0]]},#{verts[key[1]]},#{line},.T.)")
        return add(f"ORIENTED_EDGE('',*,*,#{edges[key]},{'.T.' if (a, b) == key else '.F.'})")

    # each face: its outward normal, and its corners counter-clockwise seen from outside
    faces_def = [
        ((0, 0, -1), [(0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0)]),
        ((0, 0, 1), [(0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]),
        ((0, -1, 0), [(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)]),
        ((0, 1, 0), [(0, 1, 0), (0, 1, 1), (1, 1, 1), (1, 1, 0)]),
        ((-1, 0, 0), [(0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)]),
        ((1, 0, 0), [(1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)]),
    ]
    faces = []
    for normal, ring in faces_def:
        oriented = [edge(ring[i], ring[(i + 1) % 4]) for i in range(4)]
        loop = add("EDGE_LOOP('',(%s))" % ",".join(f"#{e}" for e in oriented))
        bound = add(f"FACE_OUTER_BOUND('',#{loop},.T.)")
        ref = (1, 0, 0) if normal[0] == 0 else (0, 1, 0)
        axis = add(f"AXIS2_PLACEMENT_3D('',#{pt(corners[ring[0]])},#{direction(normal)},#{direction(ref)})")
        plane = add(f"PLANE('',#{axis})")
        faces.append(add(f"ADVANCED_FACE('',(#{bound}),#{plane},.T.)"))
    shell = add("CLOSED_SHELL('',(%s))" % ",".join(f"#{f}" for f in faces))
    brep = add(f"MANIFOLD_SOLID_BREP('{name}',#{shell})")
    origin = add(f"AXIS2_PLACEMENT_3D('',#{pt((0, 0, 0))},#{direction((0, 0, 1))},#{direction((1, 0, 0))})")
    rep = add(f"ADVANCED_BREP_SHAPE_REPRESENTATION('',(#{brep},#{origin}),#{gctx})")
    add(f"SHAPE_DEFINITION_REPRESENTATION(#{pshape},#{rep})")
    data = "\n".join(f"#{i}={e};" for i, e in enumerate(ents, 1))
    return ("ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('archimedes test box'),'2;1');\n"
            f"FILE_NAME('{name}.step','2026-01-01T00:00:00',(''),(''),'','','');\n"
            "FILE_SCHEMA(('AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }'));\nENDSEC;\nDATA;\n"
            f"{data}\nENDSEC;\nEND-ISO-10303-21;\n")
