"""Hypothesis strategies for protocol v1 messages, derived from the message table."""
from hypothesis import strategies as st

from protocol import messages

_SCALAR = {
    "B": st.integers(0, 0xFF),
    "H": st.integers(0, 0xFFFF),
    "I": st.integers(0, 0xFFFFFFFF),
    "s": st.text(max_size=30),
}


@st.composite
def message_values(draw, msg_type):
    """Values in table order for one message of ``msg_type``."""
    fields = messages.spec(msg_type)[2]
    count = draw(st.integers(0, 40))
    values = []
    for name, kind in fields:
        if name == messages.COUNT_FIELD:
            values.append(count)
        elif kind == "F":
            values.append(draw(st.lists(st.floats(width=32, allow_nan=False), min_size=count, max_size=count)))
        elif kind == "S":
            values.append(draw(st.lists(st.integers(0, 3), min_size=count, max_size=count)))
        else:
            values.append(draw(_SCALAR[kind]))
    return values


@st.composite
def any_message(draw):
    """(type, values, seq, t_epoch, t_us) of a random table message."""
    msg_type = draw(st.sampled_from([entry[0] for entry in messages.MESSAGES]))
    return (msg_type, draw(message_values(msg_type)), draw(st.integers(0, 0xFFFF)),
            draw(st.integers(0, 0xFFFF)), draw(st.integers(0, 2**30 - 1)))
