"""The angle-domain repetitive controller of ``mprc_rc`` (core/control/include/mprc/rc.h) in pure Python, and
the read of an angle table it shares with the feedforward table."""

from __future__ import annotations

__all__ = ["Rc", "table_read", "TWO_PI"]

#: 2 pi as the C core writes it (servo.c, rc.c)
TWO_PI = 6.283185307179586


def table_read(t, mask: int, x: float) -> float:
    """``mprc_table_read_inline``: T[i] + (x - i) (T[i+1] - T[i]), i = floor x, indices mod N."""
    i0 = int(x)
    i = i0 & mask
    i1 = (i + 1) & mask
    return t[i] + (x - float(i0)) * (t[i1] - t[i])


class Rc:
    """The angle-domain plug-in repetitive controller of ``mprc_rc`` (core/control/include/mprc/rc.h), with
    its table: read u = T[i] + f (T[i+1] - T[i]) at x = phi N / 2 pi; write at x - m dx [bins] with
    the weights s - s g, s g of k_r e - (1 - q) T, s = min(1, |dx|), dx the wrapped x[n] - x[n-1]."""

    def __init__(self, n_bins: int, gain: float, q: float, lead: float):
        self.n_bins, self.mask = n_bins, n_bins - 1
        self.bins_per_rad = float(n_bins) / TWO_PI
        self.n_bins_r, self.half_bins = float(n_bins), 0.5 * float(n_bins)
        self.gain, self.forget, self.lead = gain, 1.0 - q, lead
        self.reset()

    def reset(self) -> None:
        self.table = [0.0] * self.n_bins
        self.x_prev, self.primed = 0.0, False

    def step(self, phi: float, e: float, learn: bool) -> float:
        """``mprc_rc_step_inline``: the read, dx = x - x_prev wrapped into [-N/2, N/2], the update."""
        x = phi * self.bins_per_rad
        u = table_read(self.table, self.mask, x)
        dx = x - self.x_prev
        if not self.primed:
            self.primed, self.x_prev = True, x
            return u
        self.x_prev = x
        if abs(dx) > self.half_bins:
            dx = dx - self.n_bins_r if dx > 0.0 else dx + self.n_bins_r
        if learn:
            self.update(x, dx, e)
        return u

    def update(self, x: float, dx: float, e: float) -> None:
        """``mprc_rc_update_inline`` at the read's position x [bins], moved dx [bins] since the last sample."""
        t = self.table
        s = abs(dx)
        s = s if s < 1.0 else 1.0
        ke, xw = self.gain * e, x - self.lead * dx
        j0 = int(xw)
        if xw < float(j0):
            j0 = j0 - 1
        g = xw - float(j0)
        j = j0 & self.mask
        j1 = (j + 1) & self.mask
        b = s * g
        a = s - b
        t0, t1 = t[j], t[j1]
        t[j] = t0 + a * (ke - self.forget * t0)
        t[j1] = t1 + b * (ke - self.forget * t1)
