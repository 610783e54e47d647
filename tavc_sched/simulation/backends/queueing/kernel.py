"""The queueing engine's event loop: one numba kernel, for every learner.

:func:`tavc_sched.simulation.backends.queueing.engine.simulate` builds a trial's
:class:`~tavc_sched.simulation.trial.core.TrialCore` and runs it on the :class:`QueueingStepper`
defined here: the trial core's motion and service for this backend. The kernel is the simulation the pure-Python loop of
``tests/reference_engine.py`` spells out -- the same heap order (time, then
a global sequence number), the same virtual leg clocks, the same float operations in the
same order -- so a trial log is bit-identical to that oracle's for the same seed
(``tests/simulation/backends/queueing/test_engine_identity.py`` pins both to hashes).

Decisions. A learner that opts in (``kernel_kind()`` names one of
``learners.KERNEL_KINDS``: ``q`` with ε-greedy, uniform or per-task exploration, or
softmax; ``random``; ``fixed``) is decided in the kernel, draw for draw as its own
``choose`` and ``observe`` would. Its state crosses through its public
``to_arrays()`` / ``from_arrays()``: the kernel copies in the Q-tables and the block of
uniforms and writes them back at every external event and at the end, so the learner is
then exactly what its own methods would leave (``dedicated_circuit`` and
``robot_state`` read it). Any other learner -- WoLF-PHC, a plug-in, a subclass that
changes ``choose`` -- is ``K_PYTHON``: the kernel returns at each decision
(``NEED_DECISION``) and at each Q-table snapshot, Python calls the learner's
``observe`` and ``choose``, and the kernel goes on from there (``ACT_DISPATCH``). So
every learner gets the same loop; ``simulate(..., fast=False)`` sends a built-in learner
down the Python decision path too, which is how the pinned hashes prove the two agree.

What else stays in Python, and why:

* External events (``remove_robot``, ``add_robot``, ``set_value``). They are rare, need
  strings, names and the shared rule :func:`~tavc_sched.simulation.trial.rules.breakdown_candidates`,
  and they draw from the random streams in a different pattern (breakdown picks,
  fresh Q-tables). The kernel returns at each one (an ``EVENT`` stop); the trial core
  applies it, calling the stepper back (``remove``, ``add``, ``ask``, ``set_value``),
  and the next call of the kernel performs the action that left.
* Random numbers. Both streams are drawn by NumPy exactly as the reference loop draws
  them (``QueueingParams.sample(1.0, rng, size=4096)`` and ``rng.random(256)`` on the
  timing stream; ``rng.random(1024)`` blocks and Q-table draws on the learner stream),
  so no sampler is re-implemented. Between two external events only one kind of block
  is drawn from each stream, so :class:`_Stream` may draw blocks *ahead* of the kernel;
  at an external event it rewinds the generator to the state just after the last block
  the kernel actually started, which is the state the reference loop has then.
* The roster, the learner's calls, the snapshot rows of a Python learner and the trial
  log: the trial core's (:mod:`~tavc_sched.simulation.trial.core`).

The kernel keeps its state in preallocated arrays (robots, global heap, per-leg heaps,
queues, logs). When an array could overflow during the next event, the kernel returns
before popping it and Python grows the array; so every kernel call ends at a clean
point between two events.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numba import njit

from tavc_sched.simulation.learners import non_finite_q
from tavc_sched.simulation.trial.core import DECIDE as DECIDE_STOP
from tavc_sched.simulation.trial.core import DONE as DONE_STOP
from tavc_sched.simulation.trial.core import EVENT as EVENT_STOP
from tavc_sched.simulation.trial.core import OBSERVE as OBSERVE_STOP
from tavc_sched.simulation.trial.core import REMOVED as REMOVED_STOP
from tavc_sched.simulation.trial.core import SNAPSHOT as SNAPSHOT_STOP
from tavc_sched.simulation.trial.core import ZERO_TRAVERSAL as ZERO_STOP
from tavc_sched.simulation.trial.core import Stop

# Event codes and robot phases: one definition (trial.py), shared with the oracle; the
# underscore keeps the event code _EXTERNAL apart from the return code EXTERNAL below.
from tavc_sched.simulation.trial.rules import _BLOCK
from tavc_sched.simulation.trial.rules import EXTERNAL as _EXTERNAL
from tavc_sched.simulation.trial.rules import FREE_LEG as _FREE_LEG
from tavc_sched.simulation.trial.rules import GONE as _GONE
from tavc_sched.simulation.trial.rules import IN_SERVICE as _IN_SERVICE
from tavc_sched.simulation.trial.rules import LEG as _LEG
from tavc_sched.simulation.trial.rules import ON_LEG as _ON_LEG
from tavc_sched.simulation.trial.rules import QUEUED as _QUEUED
from tavc_sched.simulation.trial.rules import SERVICE as _SERVICE
from tavc_sched.simulation.trial.rules import SNAPSHOT as _SNAPSHOT
from tavc_sched.simulation.trial.rules import START as _START

__all__ = ["QueueingStepper"]


# Robot columns: ri (int64) and rf (float64).
R_PHASE, R_WHERE, R_TOKEN, R_POS, R_STATE, R_CIRC, R_LAST, R_ALIVE, R_RESUME, R_FIXED = range(10)
R_SPEED, R_TSTART, R_REMOVED, R_ELAPSED = range(4)
# Leg columns: lf (float64: virtual clock, its last update) and li (int64).
L_V, L_T = 0, 1
L_N, L_VER, L_HLEN = 0, 1, 2
# Counters (cnt, int64): sequence number, heap length, positions in the two random
# buffers, log lengths, and what a return reports.
C_SEQ, C_HEAP, C_UNIT, C_LU, C_VISITS, C_TRAV, C_SNAP, C_OUT_A, C_OUT_B = range(9)
# Float outputs (fl): time of the reported event, time of a pending breakdown.
F_NOW, F_SINCE = 0, 1
# Parameters: par (float64) and ipar (int64).
P_HORIZON, P_BETA, P_REF, P_ALPHA, P_GAMMA, P_SCALE, P_EPS, P_TAU = range(8)
I_NCIRC, I_KIND, I_FREE, I_NTARGETS = range(4)
# Learner kinds of the kernel: the built-in rules it decides itself, and K_PYTHON, a
# learner whose decisions Python makes (the kernel returns at each one).
K_EPSILON, K_PER_TASK, K_SOFTMAX, K_RANDOM, K_FIXED, K_PYTHON = range(6)
_KINDS = {"epsilon": K_EPSILON, "per-task": K_PER_TASK, "softmax": K_SOFTMAX,
          "random": K_RANDOM, "fixed": K_FIXED}
# Kernel return codes and entry actions.
(DONE, EXTERNAL, PENDING_REMOVED, ZERO_TRAVERSAL, NEED_UNITS, NEED_LEARNER, NEED_SPACE,
 NON_FINITE, NEED_DECISION, NEED_SNAPSHOT) = range(10)
ACT_NONE, ACT_REMOVE, ACT_DECIDE, ACT_DISPATCH = range(4)

# cache=True: the compile (tens of seconds) is paid once, then loaded from __pycache__.
# _nrt=False: the kernel allocates nothing, and without numba's runtime the arrays handed
# between the helpers are not reference-counted -- that counting took two thirds of the
# kernel's time.
_jit = njit(cache=True, _nrt=False)

_UNITS_PER_EVENT = 2  # most unit draws one event takes (a service start and a leg)
_CHOICE_DRAWS = 2  # most learner uniforms one decision takes (explore, then which)
_HEAP_PUSHES = 8  # more than the pushes of one event (at most four)
_MAX_AHEAD = 16  # blocks a stream's flat buffer may hold before it is synced


# ---- binary heaps keyed by (time, sequence number) ---------------------------------------
# items[i] = (seq, x, y, z). A pushed item always has the largest sequence number so far,
# so on the way up it only has to compare times.
@_jit
def _heap_push(keys, items, n, t, seq, x, y, z):
    i = n
    while i > 0:
        p = (i - 1) >> 1
        if keys[p] <= t:
            break
        keys[i] = keys[p]
        items[i, 0], items[i, 1], items[i, 2], items[i, 3] = items[p, 0], items[p, 1], items[p, 2], items[p, 3]
        i = p
    keys[i] = t
    items[i, 0], items[i, 1], items[i, 2], items[i, 3] = seq, x, y, z
    return n + 1


@_jit
def _heap_pop(keys, items, n):
    """Remove the top (read it before calling); returns the new length."""
    n -= 1
    if n == 0:
        return 0
    t, s = keys[n], items[n, 0]
    x, y, z = items[n, 1], items[n, 2], items[n, 3]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= n:
            break
        if c + 1 < n and (keys[c + 1] < keys[c] or (keys[c + 1] == keys[c] and items[c + 1, 0] < items[c, 0])):
            c += 1
        if keys[c] < t or (keys[c] == t and items[c, 0] < s):
            keys[i] = keys[c]
            items[i, 0], items[i, 1], items[i, 2], items[i, 3] = items[c, 0], items[c, 1], items[c, 2], items[c, 3]
            i = c
        else:
            break
    keys[i] = t
    items[i, 0], items[i, 1], items[i, 2], items[i, 3] = s, x, y, z
    return n


@_jit
def _push(heap, cnt, t, code, a, ver):
    hf, hi = heap
    cnt[C_SEQ] += 1
    cnt[C_HEAP] = _heap_push(hf, hi, cnt[C_HEAP], t, cnt[C_SEQ], code, a, ver)


@_jit
def _unit(ub, cnt):
    x = ub[cnt[C_UNIT]]
    cnt[C_UNIT] += 1
    return x


@_jit
def _learner_uniform(lu, cnt):
    x = lu[cnt[C_LU]]
    cnt[C_LU] += 1
    return x


# ---- legs ---------------------------------------------------------------------------------
@_jit
def _reschedule(leg, now, ri, heap, legs, ctl):
    lf, li, lhf, lhi, _ = legs
    cnt, par = ctl[0], ctl[2]
    li[leg, L_VER] += 1
    n_h = li[leg, L_HLEN]
    while n_h > 0 and lhi[leg, 0, 2] != ri[lhi[leg, 0, 1], R_TOKEN]:
        n_h = _heap_pop(lhf[leg], lhi[leg], n_h)  # entry of a removed robot
    li[leg, L_HLEN] = n_h
    if n_h > 0:
        slow = 1.0 + par[P_BETA] * (li[leg, L_N] - 1)
        _push(heap, cnt, now + (lhf[leg, 0] - lf[leg, L_V]) * slow, _LEG, leg, li[leg, L_VER])


@_jit
def _enter_leg(r, a, b, now, ri, rf, heap, legs, ctl, ub):
    lf, li, lhf, lhi, leg_dist = legs
    cnt, par, ipar = ctl[0], ctl[2], ctl[3]
    leg = a * ipar[I_NTARGETS] + b
    if ipar[I_FREE]:
        # Without congestion a leg is a pure delay: one event per robot, no clock.
        _push(heap, cnt, now + leg_dist[leg] / rf[r, R_SPEED] * _unit(ub, cnt), _FREE_LEG, r, ri[r, R_TOKEN])
    else:
        n = li[leg, L_N]
        v = lf[leg, L_V]
        if n:
            v += (now - lf[leg, L_T]) / (1.0 + par[P_BETA] * (n - 1))
            lf[leg, L_V] = v
        lf[leg, L_T] = now
        li[leg, L_N] = n + 1
        cnt[C_SEQ] += 1
        work = v + leg_dist[leg] / rf[r, R_SPEED] * _unit(ub, cnt)
        li[leg, L_HLEN] = _heap_push(lhf[leg], lhi[leg], li[leg, L_HLEN], work, cnt[C_SEQ], r, ri[r, R_TOKEN], 0)
    ri[r, R_PHASE] = _ON_LEG
    ri[r, R_WHERE] = leg
    ri[r, R_POS] = a
    if not ipar[I_FREE]:
        _reschedule(leg, now, ri, heap, legs, ctl)


# ---- targets --------------------------------------------------------------------------------
@_jit
def _start_service(r, tg, now, ri, rf, heap, targets, ctl, ub):
    busy, serv_ver, _, _, service_base = targets
    cnt, par = ctl[0], ctl[2]
    busy[tg] = r
    serv_ver[tg] += 1
    ri[r, R_PHASE] = _IN_SERVICE
    ri[r, R_WHERE] = tg
    duration = service_base[tg] * par[P_REF] / rf[r, R_SPEED] * _unit(ub, cnt)
    _push(heap, cnt, now + duration, _SERVICE, tg, serv_ver[tg])


@_jit
def _arrive(r, tg, now, ri, rf, heap, targets, ctl, ub):
    busy, _, queue, qlen, _ = targets
    if busy[tg] < 0:
        _start_service(r, tg, now, ri, rf, heap, targets, ctl, ub)
    else:
        queue[tg, qlen[tg]] = r
        qlen[tg] += 1
        ri[r, R_PHASE] = _QUEUED
        ri[r, R_WHERE] = tg


@_jit
def _free_server(tg, now, ri, rf, heap, targets, ctl, ub):
    busy, serv_ver, queue, qlen, _ = targets
    busy[tg] = -1
    serv_ver[tg] += 1
    if qlen[tg]:
        r = queue[tg, 0]
        qlen[tg] -= 1
        for j in range(qlen[tg]):
            queue[tg, j] = queue[tg, j + 1]
        _start_service(r, tg, now, ri, rf, heap, targets, ctl, ub)


@_jit
def _remove(r, now, ri, rf, heap, legs, targets, ctl, ub):
    """Take robot ``r`` out of its leg, queue or server (its learner state is Python's)."""
    lf, li = legs[0], legs[1]
    _, _, queue, qlen, _ = targets
    par, ipar = ctl[2], ctl[3]
    phase, where = ri[r, R_PHASE], ri[r, R_WHERE]
    ri[r, R_ALIVE] = 0
    rf[r, R_REMOVED] = now
    ri[r, R_TOKEN] += 1
    ri[r, R_PHASE] = _GONE
    if phase == _ON_LEG and not ipar[I_FREE]:
        n = li[where, L_N]
        if n:
            lf[where, L_V] += (now - lf[where, L_T]) / (1.0 + par[P_BETA] * (n - 1))
        lf[where, L_T] = now
        li[where, L_N] = n - 1
        _reschedule(where, now, ri, heap, legs, ctl)
    elif phase == _QUEUED:
        m = qlen[where]
        j = 0
        while queue[where, j] != r:
            j += 1
        for i in range(j, m - 1):
            queue[where, i] = queue[where, i + 1]
        qlen[where] = m - 1
    elif phase == _IN_SERVICE:
        _free_server(where, now, ri, rf, heap, targets, ctl, ub)


# ---- learners -----------------------------------------------------------------------------
@_jit
def _argmax(row):
    best = 0
    for a in range(1, row.shape[0]):
        if row[a] > row[best]:
            best = a  # strictly greater: ties to the lowest index, like list.index(max)
    return best


@_jit
def _choose(r, state, ri, q, ctl, lu):
    """``choose`` of QLearner / RandomLearner / FixedLearner, draw for draw."""
    cnt, par, ipar = ctl[0], ctl[2], ctl[3]
    n, kind = ipar[I_NCIRC], ipar[I_KIND]
    if kind == K_FIXED:
        return ri[r, R_FIXED]
    if kind == K_RANDOM:
        return min(int(_learner_uniform(lu, cnt) * n), n - 1)
    row = q[r, n if state < 0 else state]
    if kind == K_SOFTMAX:
        # Two passes over exp instead of an array of weights: no allocation, and exp
        # gives the same value both times.
        top = row[_argmax(row)]
        total = 0.0
        for a in range(n):
            total += math.exp((row[a] - top) / par[P_TAU])
        u = _learner_uniform(lu, cnt)
        acc = 0.0
        for a in range(n):
            acc += math.exp((row[a] - top) / par[P_TAU]) / total
            if u < acc:
                return a
        return n - 1
    if _learner_uniform(lu, cnt) < par[P_EPS]:
        if kind == K_EPSILON:
            return min(int(_learner_uniform(lu, cnt) * n), n - 1)
        other = min(int(_learner_uniform(lu, cnt) * (n - 1)), n - 2)
        greedy = _argmax(row)
        return other if other < greedy else other + 1
    return _argmax(row)


@_jit
def _observe(r, state, action, reward, next_state, q, ctl):
    """``QLearner.observe`` (the TD update); the other kernel learners do not learn.

    Returns whether the updated Q value is not finite (the trial must stop, as
    ``QLearner`` stops it).
    """
    par, ipar = ctl[2], ctl[3]
    n = ipar[I_NCIRC]
    if ipar[I_KIND] > K_SOFTMAX:
        return False
    nxt = q[r, n if next_state < 0 else next_state]
    target = reward * par[P_SCALE] + par[P_GAMMA] * nxt[_argmax(nxt)]
    row = q[r, n if state < 0 else state]
    value = row[action] + par[P_ALPHA] * (target - row[action])
    row[action] = value
    return value - value != 0.0  # inf or NaN: x - x is 0.0 for every finite x


@_jit
def _snapshot(now, ri, q, logs, ctl):
    sf, si = logs[4], logs[5]
    cnt, ipar = ctl[0], ctl[3]
    if ipar[I_KIND] > K_SOFTMAX:
        return  # no Q-tables
    n = ipar[I_NCIRC]
    j = cnt[C_SNAP]
    for r in range(ri.shape[0]):
        if not ri[r, R_ALIVE]:
            continue
        for s in range(n + 1):
            for a in range(n):
                sf[j, 0], sf[j, 1] = now, q[r, s, a]
                si[j, 0], si[j, 1], si[j, 2] = r, -1 if s == n else s, a
                j += 1
    cnt[C_SNAP] = j


@_jit
def _dispatch(r, k, now, ri, rf, heap, legs, ctl, ub):
    # r_pos is the sink the robot stands at: its start sink or its last delivery.
    ri[r, R_CIRC] = k
    rf[r, R_TSTART] = now
    _enter_leg(r, ri[r, R_POS], 2 * k, now, ri, rf, heap, legs, ctl, ub)


@_jit
def _decide(r, now, ri, rf, q, heap, legs, ctl, ub, lu):
    _dispatch(r, _choose(r, ri[r, R_STATE], ri, q, ctl, lu), now, ri, rf, heap, legs, ctl, ub)


@_jit
def _decision_due(r, now, observe, ctl):
    """For a Python learner: report that robot ``r`` decides now (``observe``: after
    learning from the traversal it just completed, the last one logged)."""
    cnt, fl = ctl[0], ctl[1]
    fl[F_NOW] = now
    cnt[C_OUT_A], cnt[C_OUT_B] = r, observe
    return NEED_DECISION


@_jit
def _shortfall(ri, heap, logs, ctl, ub, lu):
    """The first buffer the next event might overrun (a NEED_ code), else 0."""
    cnt, ipar = ctl[0], ctl[3]
    if ub.shape[0] - cnt[C_UNIT] < _UNITS_PER_EVENT:
        return NEED_UNITS
    if ipar[I_KIND] <= K_RANDOM and lu.shape[0] - cnt[C_LU] < _CHOICE_DRAWS:
        return NEED_LEARNER
    rows = ri.shape[0] * (ipar[I_NCIRC] + 1) * ipar[I_NCIRC]
    if (heap[0].shape[0] - cnt[C_HEAP] < _HEAP_PUSHES or logs[0].shape[0] <= cnt[C_VISITS]
            or logs[2].shape[0] <= cnt[C_TRAV] or logs[4].shape[0] - cnt[C_SNAP] < 2 * rows):
        return NEED_SPACE
    return 0


@_jit
def run_kernel(robots, heap, legs, targets, logs, ctl, ub, lu, action, actor):
    """Run the event loop until the horizon, an external event or a full buffer.

    One long function on purpose: this is the Python loop of the reference engine
    (``service_done`` inlined, the rest in the helpers above) and reads best side by
    side with it; splitting it further would only add argument lists. On entry it first
    performs ``action`` for robot ``actor`` at time ``fl[F_NOW]`` (what Python decided at
    an external event, or, for a Python learner, the circuit it chose: ``cnt[C_OUT_B]``).
    Returns a status code; outputs go to ``cnt[C_OUT_A/B]`` and ``fl``.
    """
    ri, rf, q = robots
    busy, serv_ver = targets[0], targets[1]
    vf, vi, tf, ti = logs[0], logs[1], logs[2], logs[3]
    cnt, fl, par, ipar, values, pend, pend_n = ctl
    leg_ver = legs[1][:, L_VER]
    n_targets = ipar[I_NTARGETS]
    hf, hi = heap
    if action == ACT_REMOVE:
        _remove(actor, fl[F_NOW], ri, rf, heap, legs, targets, ctl, ub)
    elif action == ACT_DECIDE:
        _decide(actor, fl[F_NOW], ri, rf, q, heap, legs, ctl, ub, lu)
    elif action == ACT_DISPATCH:
        _dispatch(actor, cnt[C_OUT_B], fl[F_NOW], ri, rf, heap, legs, ctl, ub)
    python = ipar[I_KIND] == K_PYTHON
    while cnt[C_HEAP] > 0:
        need = _shortfall(ri, heap, logs, ctl, ub, lu)
        if need:
            return need
        now, code, a, ver = hf[0], hi[0, 1], hi[0, 2], hi[0, 3]
        cnt[C_HEAP] = _heap_pop(hf, hi, cnt[C_HEAP])
        if now > par[P_HORIZON]:
            break
        if code == _FREE_LEG:
            if ver == ri[a, R_TOKEN]:
                _arrive(a, ri[a, R_WHERE] % n_targets, now, ri, rf, heap, targets, ctl, ub)
        elif code == _LEG:
            if ver == leg_ver[a]:
                lf, li, lhf, lhi, _ = legs
                r = lhi[a, 0, 1]
                # The clock reaches the entry's key exactly now; taking it (not the
                # recomputed sum) keeps float rounding from accumulating.
                lf[a, L_V] = lhf[a, 0]
                lf[a, L_T] = now
                li[a, L_N] -= 1
                li[a, L_HLEN] = _heap_pop(lhf[a], lhi[a], li[a, L_HLEN])
                _reschedule(a, now, ri, heap, legs, ctl)
                _arrive(r, a % n_targets, now, ri, rf, heap, targets, ctl, ub)
        elif code == _SERVICE:
            if ver == serv_ver[a]:
                tg = a
                r = busy[tg]
                k = tg >> 1
                j = cnt[C_VISITS]
                vf[j], vi[j, 0], vi[j, 1] = now, r, tg
                cnt[C_VISITS] = j + 1
                ri[r, R_LAST] = tg
                ri[r, R_POS] = tg
                _free_server(tg, now, ri, rf, heap, targets, ctl, ub)
                if pend_n[k]:
                    # A breakdown that found nobody on circuit k takes the first robot
                    # to visit it; Python drops its learner state and logs the event.
                    fl[F_NOW], fl[F_SINCE] = now, pend[k, 0]
                    pend_n[k] -= 1
                    for i in range(pend_n[k]):
                        pend[k, i] = pend[k, i + 1]
                    ri[r, R_PHASE] = _GONE  # it holds no leg, queue or server any more
                    _remove(r, now, ri, rf, heap, legs, targets, ctl, ub)
                    cnt[C_OUT_A], cnt[C_OUT_B] = r, k
                    return PENDING_REMOVED
                if not tg & 1:  # picked up at a source: on to that circuit's sink
                    _enter_leg(r, tg, tg + 1, now, ri, rf, heap, legs, ctl, ub)
                    continue
                duration = now - rf[r, R_TSTART]
                if duration <= 0.0:
                    cnt[C_OUT_B] = k
                    return ZERO_TRAVERSAL
                w = values[k]
                reward = w / duration
                j = cnt[C_TRAV]
                ti[j, 0], ti[j, 1] = r, k
                tf[j, 0], tf[j, 1], tf[j, 2], tf[j, 3], tf[j, 4] = rf[r, R_TSTART], now, duration, reward, w
                cnt[C_TRAV] = j + 1
                if python:
                    return _decision_due(r, now, 1, ctl)
                if _observe(r, ri[r, R_STATE], k, reward, k, q, ctl):
                    cnt[C_OUT_A] = r
                    return NON_FINITE
                ri[r, R_STATE] = k
                _decide(r, now, ri, rf, q, heap, legs, ctl, ub, lu)
        elif code == _START:
            if ri[a, R_ALIVE]:
                k = ri[a, R_RESUME]
                if k >= 0:
                    ri[a, R_CIRC], rf[a, R_TSTART] = k, -rf[a, R_ELAPSED]
                    _enter_leg(a, 2 * k, 2 * k + 1, 0.0, ri, rf, heap, legs, ctl, ub)
                elif python:
                    return _decision_due(a, now, 0, ctl)
                else:
                    _decide(a, now, ri, rf, q, heap, legs, ctl, ub, lu)
        elif code == _EXTERNAL:
            fl[F_NOW] = now
            cnt[C_OUT_A] = a
            return EXTERNAL
        elif python:  # a snapshot of the tables of a learner the kernel does not hold
            fl[F_NOW] = now
            return NEED_SNAPSHOT
        else:
            _snapshot(now, ri, q, logs, ctl)
    _snapshot(par[P_HORIZON], ri, q, logs, ctl)  # (nothing for a Python learner)
    return DONE


# ---- the Python side ------------------------------------------------------------------------
class _Stream:
    """A stream drawn in blocks, handed to the kernel as one flat buffer.

    Mirrors a Python-loop buffer (the current block ``cur`` and position ``pos``)
    exactly. :meth:`extend` draws the next block ahead of need, remembering the
    generator state before it; :meth:`sync` takes the number of values the kernel used,
    makes ``cur``/``pos`` what the Python loop would hold and rewinds the generator to
    before the first block drawn ahead and not reached -- as if it was never drawn.
    Python may draw from the generator itself only between a sync and the next extend.
    """

    def __init__(self, rng: np.random.Generator, draw: Callable[[], np.ndarray],
                 cur: np.ndarray, pos: int):
        self.rng, self.draw = rng, draw
        self.cur, self.pos = cur, pos
        self._reset()

    def _reset(self) -> None:
        self.flat = np.ascontiguousarray(self.cur[self.pos:], dtype=np.float64)
        self._ahead: list[np.ndarray] = []
        self._before: list[dict] = []  # generator state before each block drawn ahead

    def extend(self) -> None:
        self._before.append(self.rng.bit_generator.state)
        block = np.asarray(self.draw(), dtype=np.float64)
        self._ahead.append(block)
        self.flat = np.concatenate([self.flat, block])

    def sync(self, used: int) -> None:
        left = len(self.cur) - self.pos
        if used <= left:
            self.pos += used
            blocks = 0
        else:
            size = len(self._ahead[0])
            blocks = -(-(used - left) // size)
            self.cur = self._ahead[blocks - 1]
            self.pos = used - left - size * (blocks - 1)
        if blocks < len(self._ahead):
            self.rng.bit_generator.state = self._before[blocks]
        self._reset()


def _kind(lrn: Any, python: bool) -> int:
    """The kernel's learner kind: the rule the learner's ``kernel_kind()`` names (its
    opt-in; ``learners.KERNEL_KINDS``), else, or with ``python``, K_PYTHON."""
    opt_in = getattr(lrn, "kernel_kind", None)
    name = None if python or opt_in is None else opt_in()
    return K_PYTHON if name is None else _KINDS[name]


class QueueingStepper:
    """The queueing backend's :class:`~tavc_sched.simulation.trial.core.Stepper`: the kernel
    arrays of one trial, advanced by the kernel.

    Parameters
    ----------
    core
        The trial's :class:`~tavc_sched.simulation.trial.core.TrialCore` (its robots and
        learner already made).
    python_decisions
        Every decision by the learner object in Python, even one the kernel could take
        (the reference path of the pinned hashes).

    Notes
    -----
    Only ``advance(core.horizon)`` is supported: the kernel runs to the horizon.

    Examples
    --------
    >>> from tavc_sched.simulation.trial.core import DONE, TrialCore
    >>> from tavc_sched.simulation.scenario import Scenario
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [6, 1]}],
    ...     "robots": {"count": 1, "speed": 0.25}})
    >>> core = TrialCore(sc, 2, horizon=600.0)
    >>> stepper = QueueingStepper(core)
    >>> stepper.advance(core.horizon).kind == DONE   # a built-in learner: all in the kernel
    True
    """

    def __init__(self, core: Any, python_decisions: bool = False):
        self.core = core
        sc, lrn = core.scenario, core.lrn
        params = sc.queueing_params
        names = sc.circuit_names
        n_circ = len(names)
        n_t = 2 * n_circ
        points = [p for c in sc.circuits for p in (c.source, c.sink)]
        n_rob = max(len(core.name), core.capacity, 1)
        self.kind = _kind(lrn, python_decisions or core.choose is not None)
        self.n_circ = n_circ
        self.horizon = core.horizon
        self.rng = np.random.Generator(np.random.PCG64(core.timing_ss))
        ri = np.zeros((n_rob, 10), dtype=np.int64)
        ri[:, R_PHASE], ri[:, R_WHERE], ri[:, R_STATE], ri[:, R_RESUME] = _GONE, -1, -1, -1
        rf = np.zeros((n_rob, 4))
        rf[:, R_SPEED], rf[:, R_REMOVED] = 1.0, math.nan
        self.robots = (ri, rf, np.zeros((n_rob, n_circ + 1, n_circ)))
        # An id no robot of the trial holds (a continuation's gap) keeps these defaults:
        # gone, never alive.
        for rob in core.initial:
            self._load_robot(rob.robot, rob.last_circuit, rob.speed, 0.0, rob.state)
            if rob.resume is not None:
                ri[rob.robot, R_RESUME], rf[rob.robot, R_ELAPSED] = rob.resume
        initial = [rob.robot for rob in core.initial]
        self._load_learners(initial)
        n_legs = n_t * n_t
        leg_dist = np.array([params.leg_distance(points[a], points[b])
                             for a in range(n_t) for b in range(n_t)])
        self.legs = (np.zeros((n_legs, 2)), np.zeros((n_legs, 3), dtype=np.int64),
                     np.zeros((n_legs, n_rob)), np.zeros((n_legs, n_rob, 4), dtype=np.int64), leg_dist)
        ref = params.reference_speed
        service_base = np.array([params.service_mean(names[t >> 1], "sink" if t & 1 else "source", ref)
                                 for t in range(n_t)])
        self.targets = (np.full(n_t, -1, dtype=np.int64), np.zeros(n_t, dtype=np.int64),
                        np.zeros((n_t, n_rob), dtype=np.int64), np.zeros(n_t, dtype=np.int64), service_base)
        spec = core.spec
        eps = spec.epsilon * (n_circ - 1) if spec.exploration == "per-task" else spec.epsilon
        par = np.array([core.horizon, params.congestion, ref, spec.alpha, spec.gamma, spec.reward_scale,
                        eps, spec.tau])
        ipar = np.array([n_circ, self.kind, params.congestion == 0.0, n_t], dtype=np.int64)
        n_ev = len(sc.events) + 1
        self.ctl = (np.zeros(9, dtype=np.int64), np.zeros(2), par, ipar,
                    np.array(core.values, dtype=np.float64), np.zeros((n_circ, n_ev)),
                    np.zeros(n_circ, dtype=np.int64))
        self._init_heap(sc, initial)
        self._init_logs(n_rob)
        self.units = _Stream(self.rng, lambda: params.sample(1.0, self.rng, size=_BLOCK),
                             np.empty(0), 0)
        self.learner = None
        if self.kind <= K_RANDOM:
            # The learner's own block of uniforms (to_arrays): the kernel continues it.
            u = lrn.to_arrays()["uniforms"]
            gen, size = u["rng"], len(u["block"])
            self.learner = _Stream(gen, lambda: gen.random(size), np.array(u["block"]),
                                   u["position"])
        self.uni: list[float] = []  # breakdown picks, drawn in Python as in the loop
        self.uni_i = 0
        self._action = (ACT_NONE, -1)
        self._queued: list[Stop] = []
        self._top_up_due = True  # before the first call and after each external event
        self._done = False

    # -- setup -----------------------------------------------------------------------------
    def _load_robot(self, rid: int, circuit: int, speed: float, now: float, state: int) -> None:
        """Robot ``rid`` standing at the sink of ``circuit`` from ``now`` on."""
        ri, rf, _ = self.robots
        ri[rid, R_PHASE], ri[rid, R_POS] = _GONE, 2 * circuit + 1
        ri[rid, R_STATE], ri[rid, R_LAST] = state, 2 * circuit + 1
        ri[rid, R_ALIVE], ri[rid, R_CIRC] = True, 0
        rf[rid, R_SPEED], rf[rid, R_TSTART], rf[rid, R_REMOVED] = speed, now, math.nan

    def _load_learners(self, rids: Sequence[int]) -> None:
        """Copy in what the learner holds for robots ``rids`` (just drawn or restored)."""
        if self.kind > K_SOFTMAX and self.kind != K_FIXED:
            return
        ri, _, q = self.robots
        arrays = self.core.lrn.to_arrays()
        for rid in rids:
            if self.kind == K_FIXED:
                ri[rid, R_FIXED] = arrays["circuits"][rid]
            else:
                q[rid] = arrays["q"][rid]

    def _init_heap(self, sc: Any, initial: Sequence[int]) -> None:
        # Initial entries in the order the reference loop pushes them: events, starts,
        # snapshots. Sorted by (time, seq) they already form a valid heap.
        horizon = self.horizon
        entries = [(ev.at_s, _EXTERNAL, i) for i, ev in enumerate(sc.events) if ev.at_s <= horizon]
        entries += [(0.0, _START, rid) for rid in initial]
        step = sc.snapshot_minutes * 60.0
        n_snap = int(math.ceil(horizon / step)) if step > 0 else 1
        entries += [(j * step if step > 0 else 0.0, _SNAPSHOT, j) for j in range(n_snap)]
        order = sorted(range(len(entries)), key=lambda i: (entries[i][0], i))
        cap = max(64, 2 * len(entries) + 4 * len(self.robots[0]) + _HEAP_PUSHES)
        hf, hi = np.zeros(cap), np.zeros((cap, 4), dtype=np.int64)
        for pos, i in enumerate(order):
            hf[pos] = entries[i][0]
            hi[pos] = (i + 1, entries[i][1], entries[i][2], 0)
        self.heap = (hf, hi)
        self.ctl[0][C_SEQ] = self.ctl[0][C_HEAP] = len(entries)
        self.n_snap = n_snap

    def _init_logs(self, n_rob: int) -> None:
        visits = 4096  # doubled on demand; snapshots are counted exactly
        rows = n_rob * (self.n_circ + 1) * self.n_circ * (self.n_snap + 2)
        self.logs = (np.zeros(visits), np.zeros((visits, 2), dtype=np.int64),
                     np.zeros((visits // 2, 5)), np.zeros((visits // 2, 2), dtype=np.int64),
                     np.zeros((max(rows, 1), 2)), np.zeros((max(rows, 1), 3), dtype=np.int64))

    # -- running ---------------------------------------------------------------------------
    def _grow(self) -> None:
        """Double every buffer that the next event could overrun."""
        cnt = self.ctl[0]

        def bigger(a: np.ndarray, used: int) -> np.ndarray:
            out = np.zeros((2 * len(a), *a.shape[1:]), dtype=a.dtype)
            out[:used] = a[:used]
            return out

        hf, hi = self.heap
        if len(hf) - cnt[C_HEAP] < _HEAP_PUSHES:
            self.heap = (bigger(hf, cnt[C_HEAP]), bigger(hi, cnt[C_HEAP]))
        logs = list(self.logs)
        for i, used in ((0, C_VISITS), (1, C_VISITS), (2, C_TRAV), (3, C_TRAV), (4, C_SNAP), (5, C_SNAP)):
            rows = len(self.robots[0]) * (self.n_circ + 1) * self.n_circ
            if len(logs[i]) - cnt[used] < (2 * rows if i >= 4 else 1):
                logs[i] = bigger(logs[i], cnt[used])
        self.logs = tuple(logs)

    def _call(self, action: int = ACT_NONE, actor: int = -1) -> int:
        return run_kernel(self.robots, self.heap, self.legs, self.targets, self.logs, self.ctl,
                          self.units.flat, self.learner.flat if self.learner else self.units.flat,
                          action, actor)

    def _sync(self) -> None:
        """Bring the Python-side streams and learner to the kernel's point in time.

        Valid between any two events: the kernel has then drawn units and learner
        uniforms only, so rewinding to the last block started is exact.
        """
        cnt = self.ctl[0]
        self.units.sync(int(cnt[C_UNIT]))
        cnt[C_UNIT] = 0
        if self.learner is not None:
            self.learner.sync(int(cnt[C_LU]))
            cnt[C_LU] = 0
            self.core.lrn.from_arrays({"uniforms": {"block": self.learner.cur.tolist(),
                                                    "position": self.learner.pos}})
        self._store_tables()

    def _top_up(self) -> None:
        """Draw the next block of a stream the next event might exhaust."""
        if len(self.units.flat) < _UNITS_PER_EVENT:
            self.units.extend()
        if self.learner is not None and len(self.learner.flat) < _CHOICE_DRAWS:
            self.learner.extend()

    def _store_tables(self) -> None:
        """Write the kernel's Q-tables back into the learner (greedy, robot_state read them)."""
        if self.kind <= K_SOFTMAX:
            q, lrn = self.robots[2], self.core.lrn
            lrn.from_arrays({"q": {rid: q[rid] for rid in lrn.to_arrays()["q"]}})

    def advance(self, until: float) -> Stop:
        """Run the kernel until the core is needed (see :class:`~..core.Stop`)."""
        if self._queued:  # first: the decision after an observation is the common case
            return self._queued.pop(0)
        if until < self.horizon:
            raise ValueError("the queueing stepper runs to the horizon (until >= horizon)")
        if self._done:
            return Stop(DONE_STOP, self.horizon)
        cnt, fl = self.ctl[0], self.ctl[1]
        action, actor = self._action
        self._action = (ACT_NONE, -1)
        if self._top_up_due:
            self._top_up()
            self._top_up_due = False
        while True:
            status = self._call(action, actor)
            action, actor = ACT_NONE, -1
            if status in (NEED_UNITS, NEED_LEARNER):
                stream = self.units if status == NEED_UNITS else self.learner
                if len(stream.flat) > _MAX_AHEAD * _BLOCK:
                    self._sync()  # drop the used part (else each extend copies it all)
                stream.extend()
            elif status == NEED_SPACE:
                self._grow()
            elif status == DONE:
                self._store_tables()
                self._done = True
                if self.kind == K_PYTHON:  # the last snapshot of a learner the kernel lacks
                    return Stop(SNAPSHOT_STOP, self.horizon)
                return Stop(DONE_STOP, self.horizon)
            else:
                return self._stop(status, float(fl[F_NOW]), int(cnt[C_OUT_A]), int(cnt[C_OUT_B]))

    def _stop(self, status: int, now: float, a: int, b: int) -> Stop:
        """The core's :class:`Stop` for a kernel return that needs Python."""
        if status == PENDING_REMOVED:
            return Stop(REMOVED_STOP, now, robot=a, circuit=b, since=float(self.ctl[1][F_SINCE]))
        if status == NEED_DECISION:
            ri = self.robots[0]
            if not b:
                return Stop(DECIDE_STOP, now, a, -1, int(ri[a, R_STATE]))
            j = int(self.ctl[0][C_TRAV]) - 1  # learn from the traversal just logged, then decide
            k, reward = int(self.logs[3][j, 1]), float(self.logs[2][j, 3])
            state = int(ri[a, R_STATE])
            ri[a, R_STATE] = k
            self._queued.append(Stop(DECIDE_STOP, now, a, -1, k))
            return Stop(OBSERVE_STOP, now, a, k, state, reward)
        if status == NEED_SNAPSHOT:
            return Stop(SNAPSHOT_STOP, now)
        if status == ZERO_TRAVERSAL:
            return Stop(ZERO_STOP, now, circuit=b)
        if status == NON_FINITE:
            q, state = self.robots[2], int(self.robots[0][a, R_STATE])
            j = self.ctl[0][C_TRAV] - 1
            k, reward = int(self.logs[3][j, 1]), float(self.logs[2][j, 3])
            raise non_finite_q(a, float(q[a, self.n_circ if state < 0 else state, k]),
                               reward, self.core.spec.reward_scale, file=self.core.scenario.file)
        # EXTERNAL: Python's draws for the event come before the kernel's.
        self._sync()
        self._top_up_due = True
        return Stop(EVENT_STOP, now, index=a)

    # -- what the core asks of it ------------------------------------------------------------
    def add(self, robot: int, circuit: int, speed: float, now: float) -> None:
        self._load_robot(robot, circuit, speed, now, -1)
        self._load_learners([robot])

    def remove(self, robot: int) -> None:
        self._action = (ACT_REMOVE, robot)

    def set_value(self, circuit: int, value: float) -> None:
        self.ctl[4][circuit] = value

    def hold_breakdown(self, circuit: int, now: float) -> None:
        pend, pend_n = self.ctl[5], self.ctl[6]
        pend[circuit, pend_n[circuit]] = now
        pend_n[circuit] += 1

    def ask(self, robot: int) -> None:
        if self.kind == K_PYTHON:
            self._queued.append(Stop(DECIDE_STOP, float(self.ctl[1][F_NOW]), robot=robot,
                                     state=int(self.robots[0][robot, R_STATE])))
        else:
            self._action = (ACT_DECIDE, robot)

    def dispatch(self, robot: int, circuit: int) -> None:
        self.ctl[0][C_OUT_B] = circuit
        self._action = (ACT_DISPATCH, robot)

    def last_circuit(self, robot: int) -> int:
        return int(self.robots[0][robot, R_LAST]) >> 1

    def pick(self, n: int) -> int:
        if self.uni_i == len(self.uni):
            self.uni = self.rng.random(256).tolist()
            self.uni_i = 0
        self.uni_i += 1
        return min(int(self.uni[self.uni_i - 1] * n), n - 1)

    def columns(self) -> dict[str, Any]:
        """The kernel's logs and final robot state, as trial._build_log takes them."""
        cnt = self.ctl[0]
        ri, rf, _ = self.robots
        n = len(self.core.name)
        vf, vi, tf, ti, sf, si = self.logs
        nv, nt, ns = cnt[C_VISITS], cnt[C_TRAV], cnt[C_SNAP]
        return {
            "visits": (vf[:nv], vi[:nv, 0], vi[:nv, 1]),
            "traversals": {"robot": ti[:nt, 0], "circuit": ti[:nt, 1], "start_s": tf[:nt, 0],
                           "end_s": tf[:nt, 1], "duration_s": tf[:nt, 2], "reward": tf[:nt, 3],
                           "value": tf[:nt, 4]},
            "snapshots": {"time_s": sf[:ns, 0], "robot": si[:ns, 0], "state": si[:ns, 1],
                          "action": si[:ns, 2], "q": sf[:ns, 1]},
            "state": ri[:n, R_STATE].tolist(),
            "last": ri[:n, R_LAST].tolist(),
            "circ": ri[:n, R_CIRC].tolist(),
            "tstart": rf[:n, R_TSTART].tolist(),
        }
