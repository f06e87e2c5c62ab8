"""Check protocol/ against vectors.json; runs unchanged under CPython and MicroPython.

Usage: ``python check.py VECTORS.json`` (with the repository root on the import path, e.g.
``MICROPYPATH=. micropython protocol/vectors/check.py protocol/vectors/vectors.json``).
Prints one line per vector and a summary; exits 1 on any mismatch. The output of both
interpreters must be identical (tests/test_protocol_vectors.py).
"""
import binascii
import json
import sys

from protocol import codec, framing, messages
from protocol.fixed import put_f32_fixed


def hexlify(data):
    return binascii.hexlify(bytes(data)).decode()


def unhex(text):
    return binascii.unhexlify(text)


def type_by_name(name):
    for entry in messages.MESSAGES:
        if entry[1] == name:
            return entry[0]
    raise KeyError(name)


def plain(value):
    """Decoded field values in a form that prints the same on both interpreters."""
    if isinstance(value, bytes):
        return list(value)
    if isinstance(value, tuple):
        return ["%.9g" % v for v in value]
    return value


def check_message(case):
    msg_type = type_by_name(case["type"])
    encoder = codec.FrameEncoder()
    encoder.seq = case["seq"]
    n = encoder.message(msg_type, case["values"], case["t_epoch"], case["t_us"])
    wire = hexlify(encoder.out[:n])
    if wire != case["hex"]:
        return "encode mismatch " + wire
    decoder = codec.StreamDecoder()
    decoded = decoder.feed(unhex(case["hex"]))
    if len(decoded) != 1:
        return "decoded %d frames" % len(decoded)
    message = decoded[0]
    if message.name != case["type"] or message.seq != case["seq"]:
        return "header mismatch"
    if message.t_us != case["t_epoch"] * (1 << 30) + case["t_us"]:
        return "time mismatch %d" % message.t_us
    fields = messages.spec(msg_type)[2]
    parts = []
    for i in range(len(fields)):
        name = fields[i][0]
        got = plain(message.fields[name])
        want = case["values"][i]
        if fields[i][1] == "F":
            want = ["%.9g" % v for v in want]
        if got != want:
            return "field %s mismatch %r" % (name, got)
        parts.append("%s=%s" % (name, got))
    return "ok " + " ".join(parts)


def check_fixed(case):
    buf = bytearray(4)
    put_f32_fixed(buf, 0, case["n"], case["frac_bits"])
    return "ok" if hexlify(buf) == case["hex"] else "mismatch " + hexlify(buf)


def check_crc(case):
    data = case["text"].encode()
    out = bytearray(4)
    framing.crc32_into(data, 0, len(data), out, 0)
    if hexlify(out) != case["hex"]:
        return "mismatch " + hexlify(out)
    want = binascii.crc32(data) & 0xFFFFFFFF
    got = out[0] | (out[1] << 8) | (out[2] << 16) | (out[3] << 24)
    return "ok" if got == want else "differs from binascii.crc32"


def check_cobs(case):
    data = unhex(case["data"])
    out = bytearray(len(data) + 8)
    n = framing.cobs_encode_into(data, len(data), out)
    if hexlify(out[:n]) != case["hex"]:
        return "encode mismatch"
    back = bytearray(len(data) + 8)
    m = framing.cobs_decode_into(out, n, back)
    return "ok" if m == len(data) and bytes(back[:m]) == data else "decode mismatch"


def main(path):
    with open(path) as f:
        vectors = json.load(f)
    failures = 0
    total = 0
    for kind, check in (("messages", check_message), ("fixed", check_fixed), ("crc", check_crc),
                        ("cobs", check_cobs)):
        for case in vectors[kind]:
            result = check(case)
            total += 1
            if not result.startswith("ok"):
                failures += 1
            print("%s/%s: %s" % (kind, case["name"], result))
    print("%d passed, %d failed" % (total - failures, failures))
    return failures


if __name__ == "__main__":
    sys.exit(1 if main(sys.argv[1]) else 0)
