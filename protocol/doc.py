"""Render the byte tables of docs/protocol.md from the message table (run on CPython).

``python -m protocol.doc`` prints them; tests/test_protocol_doc.py checks the document holds
exactly this text between its ``<!-- tables -->`` markers, so the layout is written once.
"""
from protocol import constants, messages

KIND_TEXT = {
    "B": ("u8", "1"), "H": ("u16 LE", "2"), "I": ("u32 LE", "4"),
    "s": ("string: u8 length + UTF-8", "1+n"), "F": ("float32 LE [count]", "4*count"),
    "S": ("u8 [count]", "count"),
}


def _offset_text(offset, dynamic):
    return "%d" % offset if not dynamic else "+"


def render():
    """The Markdown byte tables of every message, in table order."""
    lines = []
    for msg_type, name, fields in messages.MESSAGES:
        direction = "device to host" if msg_type < 0x40 else "host to device"
        lines.append("### %s (0x%02X, %s)" % (name, msg_type, direction))
        lines.append("")
        if not fields:
            lines.append("Empty payload.")
            lines.append("")
            continue
        lines.append("| offset | field | type | bytes |")
        lines.append("|---|---|---|---|")
        offset = 0
        dynamic = False
        for field, kind in fields:
            text, size = KIND_TEXT[kind]
            lines.append("| %s | `%s` | %s | %s |" % (_offset_text(offset, dynamic), field, text, size))
            if kind in messages.FIXED_SIZES and not dynamic:
                offset += messages.FIXED_SIZES[kind]
            else:
                dynamic = True
        lines.append("")
    lines.append("Constants (protocol/constants.py): version %d.%d, header %d bytes, CRC %d bytes, "
                 "payload at most %d bytes, frame at most %d encoded bytes with its delimiter."
                 % (constants.VERSION_MAJOR, constants.VERSION_MINOR, constants.HEADER_LEN,
                    constants.CRC_LEN, constants.MAX_PAYLOAD, constants.MAX_FRAME))
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(render(), end="")
