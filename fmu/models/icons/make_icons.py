"""Draws the two FMUs' `model.png` icons (128 x 128 RGBA) with the standard library only, so
the committed PNGs can be remade byte for byte: `python3 fmu/models/icons/make_icons.py`. Each
is written to its model's folder, `fmu/models/src/<model>/icon.png`.

- controller: a feedback loop (a block with an arrow in, an arrow out and the return path)
  on blue;
- plant: the aerial manipulator from above (four rotors on an X frame and the arm) on green.
"""

import math
import os
import struct
import zlib

N = 128


def canvas(bg):
    return [[bg for _ in range(N)] for _ in range(N)]


def disc(img, cx, cy, r, col, ring=None):
    for y in range(N):
        for x in range(N):
            d = math.hypot(x + 0.5 - cx, y + 0.5 - cy)
            if (d <= r) if ring is None else (r - ring <= d <= r):
                img[y][x] = col


def rect(img, x0, y0, x1, y1, col):
    for y in range(max(0, y0), min(N, y1)):
        for x in range(max(0, x0), min(N, x1)):
            img[y][x] = col


def line(img, x0, y0, x1, y1, w, col):
    for y in range(N):
        for x in range(N):
            px, py = x + 0.5, y + 0.5
            dx, dy = x1 - x0, y1 - y0
            t = max(0.0, min(1.0, ((px - x0) * dx + (py - y0) * dy) / (dx * dx + dy * dy)))
            if math.hypot(px - (x0 + t * dx), py - (y0 + t * dy)) <= w / 2:
                img[y][x] = col


def rounded_background(img, col, radius=18):
    clear = (0, 0, 0, 0)
    for y in range(N):
        for x in range(N):
            cx = min(max(x + 0.5, radius), N - radius)
            cy = min(max(y + 0.5, radius), N - radius)
            img[y][x] = col if math.hypot(x + 0.5 - cx, y + 0.5 - cy) <= radius else clear


def arrow_head(img, x, y, direction, size, col):
    # direction: +1 right, -1 left (horizontal arrows only)
    for i in range(size):
        rect(img, x - direction * i, y - (size - i) // 2 - 1, x - direction * i + 1, y + (size - i) // 2 + 1, col)


def png(img):
    raw = b"".join(b"\x00" + b"".join(struct.pack("BBBB", *p) for p in row) for row in img)

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", N, N, 8, 6, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def controller():
    img = canvas((0, 0, 0, 0))
    rounded_background(img, (31, 78, 140, 255))
    white = (255, 255, 255, 255)
    rect(img, 44, 34, 84, 70, white)           # the controller block
    rect(img, 50, 40, 78, 64, (31, 78, 140, 255))
    line(img, 12, 52, 44, 52, 5, white)         # reference in
    arrow_head(img, 43, 52, 1, 10, white)
    line(img, 84, 52, 116, 52, 5, white)        # command out
    arrow_head(img, 117, 52, 1, 10, white)
    line(img, 100, 52, 100, 100, 5, white)      # feedback path
    line(img, 100, 100, 28, 100, 5, white)
    line(img, 28, 100, 28, 52, 5, white)
    return img


def plant():
    img = canvas((0, 0, 0, 0))
    rounded_background(img, (38, 120, 74, 255))
    white = (255, 255, 255, 255)
    for sx, sy in [(-1, -1), (1, -1), (1, 1), (-1, 1)]:
        line(img, 64, 64, 64 + sx * 30, 64 + sy * 30, 7, white)
        disc(img, 64 + sx * 30, 64 + sy * 30, 17, white, ring=4)
    disc(img, 64, 64, 11, white)
    line(img, 64, 64, 64, 122, 5, (255, 214, 90, 255))   # the arm towards the surface
    disc(img, 64, 118, 5, (255, 214, 90, 255))
    return img


if __name__ == "__main__":
    here = os.path.dirname(os.path.abspath(__file__))
    for name, draw in [("controller", controller), ("plant", plant)]:
        with open(os.path.join(here, "..", "src", name, "icon.png"), "wb") as f:
            f.write(png(draw()))
