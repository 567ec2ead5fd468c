#!/usr/bin/env python3
"""An independent transcription of the BPS basis law documented in src/oakink/gen/bps.hpp
(std::mt19937_64 written out from the C++ standard's definition, plain Python floats, which are
IEEE-754 doubles): prints the basis' FNV-1a fingerprint for tests/gen/test_bps.cpp.

Usage: bps_law.py SEED COUNT RADIUS"""
import math
import struct
import sys

MASK = (1 << 64) - 1


def mt19937_64(seed):
    n, m = 312, 156
    mt = [seed & MASK]
    for i in range(1, n):
        mt.append((6364136223846793005 * (mt[-1] ^ (mt[-1] >> 62)) + i) & MASK)
    idx = n
    while True:
        if idx >= n:
            for i in range(n):
                x = (mt[i] & 0xFFFFFFFF80000000) | (mt[(i + 1) % n] & 0x7FFFFFFF)
                mt[i] = mt[(i + m) % n] ^ (x >> 1) ^ (0xB5026F5AA96619E9 if x & 1 else 0)
            idx = 0
        y = mt[idx]
        idx += 1
        y ^= (y >> 29) & 0x5555555555555555
        y ^= (y << 17) & 0x71D67FFFEDA60000
        y ^= (y << 37) & 0xFFF7EEE000000000
        y ^= y >> 43
        yield y & MASK


def main(seed, count, radius):
    rng = mt19937_64(seed)
    u = lambda: (next(rng) >> 11) * 2.0 ** -53
    h = 1469598103934665603
    for _ in range(count):
        while True:
            x, y, z = 2 * u() - 1, 2 * u() - 1, 2 * u() - 1
            s = x * x + y * y + z * z
            if 1e-6 <= s <= 1:
                break
        norm = math.sqrt(s)
        r = radius * math.sqrt(u())
        for v in (x / norm * r, y / norm * r, z / norm * r):
            for byte in struct.pack('<d', v):
                h = ((h ^ byte) * 1099511628211) & MASK
    print(f'{h:#x}')


if __name__ == '__main__':
    main(int(sys.argv[1], 0), int(sys.argv[2]), float(sys.argv[3]))
