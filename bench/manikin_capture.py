"""Synthetic raw captures of realistic manikin traffic, for the benchmarks.

The stream a real session carries: the answer to HELLO_REQ (HELLO, two GROUPs, 51 CHANNELs of the
default layout in protocol/manikin.py, ACK), the ACK of START, then 10 Hz fast frames (8 probes x
velocity + air temperature), 1 Hz slow frames (32 thermocouples, operative probe, humidity and its
temperature) and 1 Hz STATUS. Velocities are turbulent around 0.2 m/s, temperatures drift slowly.
"""
import numpy as np

from protocol import codec, constants as C, manikin as M

FAST_HZ, SLOW_HZ = 10, 1


def channel_table():
    """CHANNEL values (index, group, slot, name, quantity, unit, location, sensor) of the default layout."""
    table = []
    for group, descs in zip((M.GROUP_FAST, M.GROUP_SLOW), M.default_channel_descriptors()):
        for slot, (name, quantity, location, sensor) in enumerate(descs):
            table.append((len(table), group, slot, name, quantity, M.UNITS[quantity], location, sensor))
    return table


def handshake_frames(encoder):
    table = channel_table()
    n_fast = sum(1 for row in table if row[1] == M.GROUP_FAST)
    frames = [encoder.frame_bytes(C.T_HELLO, ["bench-0001", "bench", 1, 0, "bench", len(table), 2])]
    frames.append(encoder.frame_bytes(C.T_GROUP, [M.GROUP_FAST, "fast", 1_000_000 // FAST_HZ, n_fast]))
    frames.append(encoder.frame_bytes(C.T_GROUP, [M.GROUP_SLOW, "slow", 1_000_000 // SLOW_HZ, len(table) - n_fast]))
    frames += [encoder.frame_bytes(C.T_CHANNEL, list(row)) for row in table]
    frames.append(encoder.frame_bytes(C.T_ACK, [C.T_HELLO_REQ, 0]))
    frames.append(encoder.frame_bytes(C.T_ACK, [C.T_START, 1]))
    return b"".join(frames), n_fast, len(table) - n_fast


def write_capture(path, hours, seed=1):
    """Write ``hours`` of manikin traffic to ``path``; return the number of frames."""
    rng = np.random.default_rng(seed)
    encoder = codec.FrameEncoder()
    head, n_fast, n_slow = handshake_frames(encoder)
    fast, slow = codec.SamplesFrame(M.GROUP_FAST, n_fast), codec.SamplesFrame(M.GROUP_SLOW, n_slow)
    frames = 0
    with open(path, "wb") as f:
        f.write(head)
        for second in range(int(hours * 3600)):
            chunk = bytearray()
            base_c = 5.0 + 20.0 * second / (hours * 3600)
            v = np.abs(rng.normal(0.2, 0.06, (FAST_HZ, 8)))
            for k in range(FAST_HZ):
                for i in range(8):
                    fast.set_float(i, v[k, i])
                    fast.set_float(8 + i, base_c + 0.3 * rng.standard_normal())
                n = encoder.samples(fast, *codec.split_time_us((second * FAST_HZ + k) * 100_000))
                chunk += encoder.out[:n]
            for i in range(n_slow):
                slow.set_float(i, base_c + rng.normal(0, 0.5))
            slow.set_float(n_slow - 2, 50.0)  # humidity, %
            t = codec.split_time_us(second * 1_000_000)
            n = encoder.samples(slow, *t)
            chunk += encoder.out[:n]
            n = encoder.message(C.T_STATUS, (0, 150000, 0, second, 0), *t)
            chunk += encoder.out[:n]
            frames += FAST_HZ + 2
            f.write(chunk)
    return frames
