"""The data link: protocol frames out, host commands in, over a pair of byte streams.

Output goes through ``stream.write(buf, n)`` (no slicing, no allocation); SAMPLES frames are
encoded in place by the protocol's FrameEncoder. Input is read without blocking: ``poll.ipoll(0)``
says whether a byte is waiting, ``readinto`` takes it into a preallocated buffer, and complete
bytes are fed to the StreamDecoder (command handling may allocate; the sample cycle never reads).
"""
import select

from protocol import codec

_RX_CHUNK = 64


class Link:
    def __init__(self, stdin, stdout, clock):
        self._in = stdin
        self._out = stdout
        self._clock = clock
        self._poll = select.poll()
        self._poll.register(stdin, select.POLLIN)
        self._one = bytearray(1)
        self._rx = bytearray(_RX_CHUNK)
        self.enc = codec.FrameEncoder()
        self.dec = codec.StreamDecoder()
        self.eof = False
        self.tx_frames = 0

    def write_samples(self, frame):
        """Encode and send a filled SamplesFrame stamped with the clock's last reading."""
        c = self._clock
        n = self.enc.samples(frame, c.t_epoch, c.t_us)
        self._out.write(self.enc.out, n)
        self.tx_frames += 1

    def send(self, msg_type, values):
        """Encode and send any message, stamped now (allocates)."""
        c = self._clock
        c.now()
        n = self.enc.message(msg_type, values, c.t_epoch, c.t_us)
        self._out.write(self.enc.out, n)
        self.tx_frames += 1

    def pending(self):
        """True when at least one input byte is waiting."""
        for _ in self._poll.ipoll(0):
            return True
        return False

    def receive(self):
        """Read every waiting byte; return (messages, new bad frames, new bad payloads)."""
        n = 0
        rx = self._rx
        while n < _RX_CHUNK and self.pending():
            try:
                got = self._in.readinto(self._one)
            except OSError:
                got = 0
            if not got:
                self.eof = True
                break
            rx[n] = self._one[0]
            n += 1
        if not n:
            return (), 0, 0
        dec = self.dec
        bad_frames = dec.crc_errors + dec.framing_errors + dec.version_errors
        bad_payloads = dec.payload_errors
        msgs = dec.feed(bytes(rx[:n]))
        return (msgs, dec.crc_errors + dec.framing_errors + dec.version_errors - bad_frames,
                dec.payload_errors - bad_payloads)

    def rx_errors(self):
        d = self.dec
        return d.crc_errors + d.framing_errors + d.version_errors + d.payload_errors

