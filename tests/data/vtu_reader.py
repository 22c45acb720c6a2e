"""Reader of pfsph's VTU snapshots (appended raw binary) for the end-to-end tests.

read_vtu(path, fail) checks the layout block by block, calls fail(message) on any defect and
returns (n_points, time, step, arrays). A FieldData String array (the snapshot's labels:
PFSPH_VERSION, CASE_NAME, CASE_FINGERPRINT) is a tuple of its values, each a str."""
import re, struct

SIZES = {"UInt8": 1, "UInt16": 2, "UInt64": 8, "Int64": 8, "Float32": 4, "Float64": 8}
FMT = {"UInt8": "B", "UInt16": "H", "UInt64": "Q", "Int64": "q", "Float32": "f", "Float64": "d"}

def read_vtu(path, fail):
    """Checks the appended-raw layout block by block; returns (n, time, step, arrays)."""
    b = open(path, "rb").read()
    marker = b'<AppendedData encoding="raw">'
    i = b.find(marker)
    if i < 0: fail(f"{path}: no <AppendedData encoding=\"raw\">")
    us = b.find(b"_", i + len(marker))
    if us < 0: fail(f"{path}: no '_' starting the appended data")
    head = b[:i].decode("utf-8", "replace")
    if not head.startswith("<?xml") or '<VTKFile type="UnstructuredGrid"' not in head:
        fail(f"{path}: not a VTK XML UnstructuredGrid file")
    m = re.search(r'<Piece NumberOfPoints="(\d+)" NumberOfCells="(\d+)"', head)
    if not m: fail(f"{path}: no <Piece NumberOfPoints=.. NumberOfCells=..>")
    n = int(m.group(1))
    data = b[us + 1:]
    arrays, expect_off = {}, 0
    decls = re.findall(r'<DataArray type="(\w+)" Name="(\w+)" (NumberOfTuples|NumberOfComponents)="(\d+)" '
                       r'format="appended" offset="(\d+)"/>', head)
    if not decls: fail(f"{path}: no appended DataArray")
    for typ, name, kind, cnt, off in decls:
        off, cnt = int(off), int(cnt)
        if off != expect_off: fail(f"{path}: array {name} at offset {off}, expected {expect_off}")
        if off + 8 > len(data): fail(f"{path}: array {name} starts past the end of the file")
        nbytes = struct.unpack_from("<Q", data, off)[0]
        count = cnt if kind == "NumberOfTuples" else n * cnt
        if typ == "String":  # (VTK's binary form: each value's bytes, then a NUL)
            if off + 8 + nbytes > len(data): fail(f"{path}: array {name} is cut off")
            values = data[off + 8:off + 8 + nbytes].split(b"\0")
            if nbytes == 0 or values[-1] != b"" or len(values) - 1 != count:
                fail(f"{path}: String array {name} does not hold {count} NUL-ended values")
            arrays[name] = tuple(v.decode("utf-8", "replace") for v in values[:-1])
            expect_off = off + 8 + nbytes
            continue
        if typ not in SIZES: fail(f"{path}: array {name} has the unknown type {typ}")
        if nbytes != count * SIZES[typ]:
            fail(f"{path}: array {name} has {nbytes} bytes, expected {count} x {SIZES[typ]}")
        if off + 8 + nbytes > len(data): fail(f"{path}: array {name} is cut off")
        arrays[name] = struct.unpack_from(f"<{count}{FMT[typ]}", data, off + 8)
        expect_off = off + 8 + nbytes
    if not re.fullmatch(rb"\s*</AppendedData>\s*</VTKFile>\s*", data[expect_off:]):
        fail(f"{path}: unexpected bytes after the last array (truncated or corrupt file?)")
    for need in ("TIME", "STEP", "Points", "type", "id", "velocity", "density"):
        if need not in arrays: fail(f"{path}: no '{need}' array")
    return n, arrays["TIME"][0], arrays["STEP"][0], arrays
