"""Counts the colours of a Chromium screenshot (PNG, decoded with the
standard library only) and checks what the walking report must show: the
two legs of the robot in their distinct colours (left #1565c0, right
#c62828), the terrain (#555555) and the see-saw plank (#cc9966) of the
animation, and the plots' pure blue and red lines (plotters' BLUE, RED).

usage: python3 screenshot_colours.py REPORT.png ANIMATION.png
"""
import struct
import sys
import zlib

LEFT, RIGHT = (21, 101, 192), (198, 40, 40)
GROUND, PLANK = (85, 85, 85), (204, 153, 102)
PLOT_BLUE, PLOT_RED = (0, 0, 255), (255, 0, 0)


def decode(path):
    """(width, height, rows of RGB tuples) of an 8-bit RGB/RGBA PNG."""
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path}: not a PNG")
    pos, idat, w = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if depth != 8 or ctype not in (2, 6) or interlace:
                raise ValueError(f"{path}: unsupported PNG (depth {depth}, type {ctype})")
            bpp = 3 if ctype == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = w * bpp
    prev = bytearray(stride)
    rows = []
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pr = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pr) & 255
        rows.append(bytes(line))
        prev = line
    return w, h, rows, bpp


def count(path, colours, tol=12):
    w, h, rows, bpp = decode(path)
    n = {c: 0 for c in colours}
    for line in rows:
        for x in range(0, w * bpp, bpp):
            px = line[x], line[x + 1], line[x + 2]
            for c in colours:
                if abs(px[0] - c[0]) <= tol and abs(px[1] - c[1]) <= tol and abs(px[2] - c[2]) <= tol:
                    n[c] += 1
    return n


def main():
    report, anim = sys.argv[1], sys.argv[2]
    want = {
        report: {LEFT: 150, RIGHT: 150, GROUND: 200, PLANK: 300, PLOT_BLUE: 300, PLOT_RED: 300},
        anim: {LEFT: 150, RIGHT: 150, GROUND: 200, PLANK: 300},
    }
    names = {LEFT: "left leg", RIGHT: "right leg", GROUND: "terrain", PLANK: "see-saw plank",
             PLOT_BLUE: "plot lines (blue)", PLOT_RED: "plot lines (red)"}
    ok = True
    for path, need in want.items():
        got = count(path, list(need))
        for c, k in need.items():
            line = f"{path}: {names[c]}: {got[c]} pixels (need >= {k})"
            print(line)
            if got[c] < k:
                print(f"screenshot check: too few {names[c]} pixels in {path}", file=sys.stderr)
                ok = False
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
