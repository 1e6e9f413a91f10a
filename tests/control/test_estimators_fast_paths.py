"""The depth Kalman's written-out n = 2 / n = 3 corrections give the general form's bits, and
its in-place history handling the bits of the history handling as first written, over a whole
run of delayed readings."""

import bisect
import random

import pytest

from gcs.control.estimators import DepthKalman, _Node


def _general_correct(kf, x, p, z):
    """The measurement update as first written, for any n: the oracle of the written-out forms."""
    n, r = kf.n, kf.r
    s = p[0] + r
    k = [p[i * n] / s for i in range(n)]
    innov = z - x[0]
    x2 = tuple(x[i] + k[i] * innov for i in range(n))
    # I - K H is the identity with its first column 1 - k0, -k1, -k2
    k0 = 1.0 - k[0]
    m = [k0 * p[j] for j in range(n)]
    for i in range(1, n):
        m.extend(p[i * n + j] - k[i] * p[j] for j in range(n))
    out = []
    for i in range(n):
        mi0 = m[i * n]
        out.append(mi0 * k0 + r * (k[i] * k[0]))
        out.extend(m[i * n + j] - mi0 * k[j] + r * (k[i] * k[j]) for j in range(1, n))
    return x2, tuple(out)


class _FirstWritten(DepthKalman):
    """The filter's history handling as first written: the general correction, a new node
    per re-propagated state and a trim at every push."""

    def predict(self, t_s, a_mps2):
        if not self._nodes:
            self._pending_a = a_mps2
            return
        last = self._nodes[-1]
        if t_s < last.t_s:
            return
        x, p = self._step(last.x, last.p, last.a_mps2, t_s - last.t_s)
        self._push_old(_Node(t_s, a_mps2, x, p))

    def correct(self, t_meas_s, depth_m):
        if not self._nodes:
            x0 = (depth_m,) + (0.0,) * (self.n - 1)
            self._push_old(_Node(t_meas_s, self._pending_a, x0, self._p0))
            return True
        newest = self._nodes[-1].t_s
        if t_meas_s < newest - self.history_s or t_meas_s < self._nodes[0].t_s:
            self.dropped += 1
            return False
        k = bisect.bisect_right(self._times, t_meas_s) - 1
        base = self._nodes[k]
        x, p = self._step(base.x, base.p, base.a_mps2, t_meas_s - base.t_s)
        x, p = _general_correct(self, x, p, depth_m)
        later = self._nodes[k + 1:]
        del self._nodes[k + 1:], self._times[k + 1:]
        self._push_old(_Node(t_meas_s, base.a_mps2, x, p))
        for node in later:
            prev = self._nodes[-1]
            x, p = self._step(prev.x, prev.p, prev.a_mps2, node.t_s - prev.t_s)
            self._push_old(_Node(node.t_s, node.a_mps2, x, p))
        return True

    def _push_old(self, node):
        if self._nodes and node.t_s == self._nodes[-1].t_s:
            self._nodes[-1] = node
        else:
            self._nodes.append(node)
            self._times.append(node.t_s)
        cut = bisect.bisect_left(self._times, node.t_s - self.history_s) - 1
        if cut > 0:
            del self._nodes[:cut], self._times[:cut]

    def state_at(self, t_s):
        if not self._nodes:
            return None
        last = self._nodes[-1]
        x, p = self._step(last.x, last.p, last.a_mps2, t_s - last.t_s)
        return (x[0], x[1], x[2] if self.n == 3 else 0.0, p[0])


def _random_state(rnd, n):
    x = tuple(rnd.uniform(-1, 1) for _ in range(n))
    a = [[rnd.uniform(-1, 1) for _ in range(n)] for _ in range(n)]
    # an asymmetric P too: the written-out forms must not assume symmetry (rounding breaks it)
    p = tuple(sum(a[i][k] * a[j][k] for k in range(n)) + (0.1 if i == j else 1e-9 * (i - j))
              for i in range(n) for j in range(n))
    return x, p


@pytest.mark.parametrize("bias_walk", [0.0, 0.01])
def test_written_out_correction_is_the_general_form_bit_for_bit(bias_walk):
    # noises of P's size: every term then reaches the result's last bits
    kf = _FirstWritten(accel_noise=3.0, depth_noise_m=0.8, bias_walk=bias_walk * 50)
    rnd = random.Random(7)
    for _ in range(500):
        x, p = _random_state(rnd, kf.n)
        z = rnd.uniform(-1, 1)
        assert kf._correct(x, p, z) == _general_correct(kf, x, p, z)


@pytest.mark.parametrize("bias_walk", [0.0, 0.01])
def test_a_run_of_delayed_readings_gives_the_first_written_filter_s_bits(bias_walk):
    """Readings delayed by 0-6 IMU ticks, some on a stored state's time, some too old, a
    changing sigma_a and repeated IMU stamps: every output and the stored history agree."""
    new = DepthKalman(accel_noise=0.5, depth_noise_m=0.003, bias_walk=bias_walk, history_s=0.2)
    old = _FirstWritten(accel_noise=0.5, depth_noise_m=0.003, bias_walk=bias_walk, history_s=0.2)
    rnd = random.Random(11)
    t = 0.0
    for k in range(3000):
        sigma = rnd.choice([0.5, 10.0])
        new.sigma_a = old.sigma_a = sigma
        t += rnd.choice([0.0, 0.01, 0.01, 0.013, 0.3 if k % 500 == 0 else 0.01])
        a = rnd.gauss(0.0, 0.3)
        new.predict(t, a)
        old.predict(t, a)
        if rnd.random() < 0.4:
            tm = rnd.choice([t - 0.01 * rnd.randint(0, 6), t - 0.5, t + 0.004])
            if new._times and rnd.random() < 0.2:
                tm = rnd.choice(new._times)  # exactly on a stored state
            z = rnd.uniform(0.0, 1.0)
            assert new.correct(tm, z) == old.correct(tm, z)
        tq = t + rnd.choice([0.0, 0.02, -0.005])
        s = new.state_at(tq)
        assert (None if s is None else (s.depth_m, s.rate_mps, s.bias_mps2, s.depth_var_m2)) == old.state_at(tq)
        assert new._times == old._times
        assert [(n.t_s, n.a_mps2, n.x, n.p) for n in new._nodes] == [(n.t_s, n.a_mps2, n.x, n.p) for n in old._nodes]
    assert new.dropped == old.dropped > 0
