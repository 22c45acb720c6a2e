"""A small VTU writer for the end-to-end tests: the arrays pfsph writes (type, material,
velocity, density; TIME), raw appended binary. vtu(path, t, pos, typ=None, vel=None, rho=None, mat=None)."""
import struct


def vtu(path, t, pos, typ=None, vel=None, rho=None, mat=None):
    n = len(pos)
    pd = []
    if typ is not None: pd.append(('type="UInt8" Name="type" NumberOfComponents="1"', struct.pack(f"<{n}B", *typ)))
    if mat is not None: pd.append(('type="UInt16" Name="material" NumberOfComponents="1"', struct.pack(f"<{n}H", *mat)))
    vel = vel or [(0.0, 0.0, 0.0)] * n
    pd.append(('type="Float32" Name="velocity" NumberOfComponents="3"', struct.pack(f"<{3*n}f", *[c for v in vel for c in v])))
    rho = rho or [1000.0] * n
    pd.append(('type="Float32" Name="density" NumberOfComponents="1"', struct.pack(f"<{n}f", *rho)))
    blocks, off, xml = [], 0, []
    def da(attrs, raw):
        nonlocal off
        xml.append(f'<DataArray {attrs} format="appended" offset="{off}"/>\n')
        blocks.append(struct.pack("<Q", len(raw)) + raw)
        off += 8 + len(raw)
    xml.append('<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
               'header_type="UInt64">\n<UnstructuredGrid>\n<FieldData>\n')
    da('type="Float64" Name="TIME" NumberOfTuples="1"', struct.pack("<d", t))
    xml.append(f'</FieldData>\n<Piece NumberOfPoints="{n}" NumberOfCells="0">\n<PointData>\n')
    for a, raw in pd: da(a, raw)
    xml.append('</PointData>\n<Points>\n')
    da('type="Float64" Name="Points" NumberOfComponents="3"', struct.pack(f"<{3*n}d", *[c for p in pos for c in p]))
    xml.append('</Points>\n</Piece>\n</UnstructuredGrid>\n<AppendedData encoding="raw">\n_')
    open(path, "wb").write("".join(xml).encode() + b"".join(blocks) + b"\n</AppendedData>\n</VTKFile>\n")
