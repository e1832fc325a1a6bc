"""Lockstep simulated time over ROS: a node's part in it, and the clock
master's loop (the bookkeeping is node_kit.lockstep's, without ROS).

A launch makes a run lockstep by naming its participants on the master:

* ``/lockstep/participants``: the nodes of the chain besides the clock
  master (names resolved against ``/``), e.g. ``[manual_input, PathFilter,
  record]``;
* ``/lockstep/patience`` (10 s of wall time): how long the master waits for
  a tick before it names the node it waits for and ends the run (status 1);
* ``/lockstep/start_patience`` (60 s): the same for the start, while the
  nodes start and connect.

A node takes part through :func:`join`, which gives it a :class:`Lockstep`
when it is named there and a :class:`FreeRunning` otherwise, with the same
calls: publishers and subscribers that count, timers on the clock
(:meth:`Lockstep.every`) and the time of a tick (:meth:`Lockstep.now_ns`).
In lockstep, a timer's callbacks run in the node's ``/clock`` callback and a
message's callback under the same lock, so a node does one thing at a time,
and a message is handled at the later of its tick and its header stamp: it
may arrive before the ``/clock`` that its publisher saw. The master's loop is
:class:`LockstepClock`. ``/lockstep/end`` (latched) says when the master has
ended time, so that a participant that leaves (the commander, its profile
played) ends only once the recorder has everything.
"""
from __future__ import annotations

import contextlib
import functools
import sys
import threading
import time
import warnings
from collections.abc import Callable, Iterator
from typing import Any

import rospy
from rosgraph_msgs.msg import Clock

from .lockstep import Barrier, ForeignPublisherError, LockstepError, Report
from .pacing import Pacer

PARTICIPANTS_PARAM = "/lockstep/participants"
PATIENCE_PARAM = "/lockstep/patience"
START_PATIENCE_PARAM = "/lockstep/start_patience"
REPORTS_TOPIC = "/lockstep/reports"
END_TOPIC = "/lockstep/end"
PATIENCE = 10.0        # wall s a tick may take before the master gives up on it
START_PATIENCE = 60.0  # wall s for the nodes to start and connect
RESEND_PERIOD = 0.05   # wall s between looks at the connections (they change without a callback)
CLOCK_RESET_NS = 1_000_000_000  # a /clock this far back is a clock set back, not a race
SWITCH_INTERVAL = 0.0002  # s: see Lockstep


def _synchronous_publisher(topic: str, cls: Any, latch: bool = False) -> rospy.Publisher:
    """A publisher that writes in the calling thread (queue_size None): when
    publish returns, the message is on its way to every connected subscriber,
    which is what counting it as sent means."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SyntaxWarning)  # rospy's advice for queue_size
        return rospy.Publisher(topic, cls, tcp_nodelay=True, latch=latch, queue_size=None)


def _positive_param(name: str, default: float) -> float:
    value = rospy.get_param(name, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0 \
            or value == float("inf"):
        raise LockstepError(f"parameter {name} = {value!r} is invalid: give a number of wall "
                            "seconds > 0")
    return float(value)


def participants_param() -> list[str] | None:
    """The resolved names of the run's participants, or None (no lockstep run).

    Raises:
        LockstepError: the parameter is not a list of node names.
    """
    names = rospy.get_param(PARTICIPANTS_PARAM, None)
    if names is None:
        return None
    if not isinstance(names, list) or not all(isinstance(n, str) and n.strip() for n in names):
        raise LockstepError(f"parameter {PARTICIPANTS_PARAM} = {names!r} is invalid: give a "
                            "list of node names")
    return [rospy.names.ns_join("/", n.strip()) if not n.startswith("/") else n for n in names]


def _time_ns(stamp: Any) -> int:
    return int(stamp.secs) * 1_000_000_000 + int(stamp.nsecs)


class FreeRunning:
    """A node's clock and topics outside a lockstep run: plain rospy."""

    lockstep = False

    def __init__(self) -> None:
        self.lock = threading.RLock()  # the node's callbacks serialise on it, as in lockstep
        # under wall time the clock itself, exact and without building a
        # rospy.Time per message (rospy decides at init_node)
        self._wall = rospy.rostime.is_wallclock()

    def now_ns(self, stamp: Any = None) -> int:
        """ROS time, ns (`stamp` is ignored: a message is handled on arrival)."""
        return time.time_ns() if self._wall else rospy.Time.now().to_nsec()

    def publisher(self, topic: str, cls: Any, queue_size: int = 10, **kw: Any) -> Any:
        """rospy.Publisher(topic, cls, queue_size=..., **kw)."""
        return rospy.Publisher(topic, cls, queue_size=queue_size, **kw)

    def subscriber(self, topic: str, cls: Any, callback: Callable[..., None],
                   callback_args: Any = None, queue_size: int = 10, **kw: Any) -> Any:
        """rospy.Subscriber(topic, cls, callback, ...)."""
        if callback_args is None:
            return rospy.Subscriber(topic, cls, callback, queue_size=queue_size, **kw)
        return rospy.Subscriber(topic, cls, callback, callback_args=callback_args,
                                queue_size=queue_size, **kw)

    def every(self, period: float, callback: Callable[[int], None]) -> Any:
        """A rospy.Timer calling `callback(now_ns)` every `period` s of ROS time."""
        # reset: a clock set back must not end the timer thread
        def tick(event: Any) -> None:
            with self.lock:
                callback(self.now_ns())
        return rospy.Timer(rospy.Duration.from_sec(period), tick, reset=True)

    def ready(self) -> None:
        """Nothing to say outside lockstep."""

    def leave(self) -> None:
        """Nothing to say outside lockstep."""

    def wait_for_end(self, wait: float = 0.0) -> bool:
        """Nothing to wait for outside lockstep."""
        return True


class _CountedPublisher:
    """A publisher whose messages its Lockstep counts."""

    def __init__(self, kit: Lockstep, topic: str, cls: Any, latch: bool = False):
        self._kit = kit
        self._pub = _synchronous_publisher(topic, cls, latch)
        self.resolved_name = self._pub.resolved_name
        self.name = self._pub.name
        with kit.lock:
            kit.sent.setdefault(self.resolved_name, 0)
            kit.publishers[self.resolved_name] = self._pub

    def publish(self, msg: Any) -> None:
        kit = self._kit
        with kit.lock:
            self._pub.publish(msg)
            kit.sent[self.resolved_name] += 1
            kit.changed()

    def get_num_connections(self) -> int:
        return self._pub.get_num_connections()

    def unregister(self) -> None:
        self._pub.unregister()


class _Timer:
    """A callback on a grid of simulated time, run by Lockstep's clock."""

    def __init__(self, period_ns: int, first_ns: int, callback: Callable[[int], None]):
        self.period_ns, self.next_ns, self.callback = period_ns, first_ns, callback
        self.shutdown_requested = False

    def due(self, t_ns: int) -> bool:
        if self.shutdown_requested or t_ns < self.next_ns:
            return False
        # as rospy.Timer: one call however many periods passed, then the next on the grid
        missed = (t_ns - self.next_ns) // self.period_ns
        self.next_ns += (missed + 1) * self.period_ns
        return True

    def shutdown(self) -> None:
        self.shutdown_requested = True


class Lockstep:
    """A node's part in a lockstep run: counted topics, timers on the
    clock, and its reports.

    Args:
        report: where the reports go (None: published on /lockstep/reports;
            the clock master passes its barrier's update).
        start_ns: the node's time until the first /clock (0: ROS time now).
    """

    lockstep = True

    def __init__(self, report: Callable[[Report], None] | None = None, start_ns: int = 0):
        # a message's thread waits for the interpreter lock at most this long
        # while another thread of the node runs (Python's default, 5 ms, is
        # half a tick): the chain's latency is on the tick's path
        sys.setswitchinterval(SWITCH_INTERVAL)
        self.name = rospy.get_name()
        self.lock = threading.RLock()
        self.sent: dict[str, int] = {}
        self.received: dict[str, int] = {}
        self.publishers: dict[str, Any] = {}
        self.subscribers: dict[str, Any] = {}
        self.timers: list[_Timer] = []
        self.tick_ns = start_ns or rospy.Time.now().to_nsec()
        # the last tick whose timers have all run: during a tick's callbacks
        # the reports (a publication's) still say the one before, so that the
        # master cannot take the tick for over before its last callback (one
        # that leaves, say) has been told
        self.done_ns = self.tick_ns
        self._depth = 0  # callbacks running (in the thread that holds the lock)
        self.leaving = False
        self.is_ready = False
        self.closed = False
        self._last: Report | None = None
        self._local = report
        self._end = threading.Event()
        self._clock_sub: Any = None
        if report is None:
            self._report_pub = _synchronous_publisher(REPORTS_TOPIC, _report_msg_class(),
                                                      latch=True)
            self._end_sub = rospy.Subscriber(END_TOPIC, Clock, lambda _: self._end.set())
            threading.Thread(target=self._resend, name="lockstep-report", daemon=True).start()

    # ----------------------------------------------------------------- time
    def now_ns(self, stamp: Any = None) -> int:
        """The node's time, ns: its tick, or a message's header `stamp` when
        that is later (a message may come before the /clock its publisher saw)."""
        if stamp is not None:
            stamp_ns = _time_ns(stamp)
            if stamp_ns > self.tick_ns:
                return stamp_ns
        return self.tick_ns

    def every(self, period: float, callback: Callable[[int], None]) -> _Timer:
        """Call `callback(t_ns)` at each tick on the grid of `period` s (first
        at the next grid point), in the /clock callback, under the node's lock."""
        period_ns = max(1, round(period * 1e9))
        with self.lock:
            first = -(-self.tick_ns // period_ns) * period_ns
            timer = _Timer(period_ns, first, callback)
            self.timers.append(timer)
            if self._clock_sub is None and self._local is None:
                self._clock_sub = rospy.Subscriber("/clock", Clock, self._on_clock,
                                                   tcp_nodelay=True, queue_size=None)
        self.changed()
        return timer

    def _on_clock(self, msg: Any) -> None:
        t = _time_ns(msg.clock)
        with self.lock:
            if t < self.tick_ns - CLOCK_RESET_NS:  # a clock set back: the grid from there
                for timer in self.timers:
                    timer.next_ns = -(-t // timer.period_ns) * timer.period_ns
            if t > self.tick_ns or t < self.tick_ns - CLOCK_RESET_NS:
                self.tick_ns = t
            try:
                with self.batch():
                    for timer in list(self.timers):
                        if timer.due(t):
                            timer.callback(t)
                    self.done_ns = self.tick_ns
            except rospy.ROSException:
                # a publication racing the shutdown, which closes the topics
                # first: the end asked for (rospy would print a traceback)
                if not rospy.core.is_shutdown_requested():
                    raise

    # --------------------------------------------------------------- topics
    def publisher(self, topic: str, cls: Any, queue_size: int = 10, latch: bool = False,
                  **kw: Any) -> _CountedPublisher:
        """A publisher whose messages count as the node's part of a tick."""
        return _CountedPublisher(self, topic, cls, latch)

    def subscriber(self, topic: str, cls: Any, callback: Callable[..., None],
                   callback_args: Any = None, queue_size: int = 10, **kw: Any) -> Any:
        """A subscriber whose messages are handled under the node's lock and
        counted once handled (with what their handling published)."""
        resolved = rospy.resolve_name(topic)

        def handle(msg: Any) -> None:
            with self.batch(report=bool(self.sent)):
                try:
                    if callback_args is None:
                        callback(msg)
                    else:
                        callback(msg, callback_args)
                finally:
                    self.received[resolved] += 1

        with self.lock:
            self.received.setdefault(resolved, 0)
            # no queue limit: a dropped message would never be counted (in
            # lockstep only a tick's few messages are ever in flight)
            sub = rospy.Subscriber(topic, cls, handle, queue_size=None, tcp_nodelay=True)
            self.subscribers[resolved] = sub
        self.changed()
        return sub

    # -------------------------------------------------------------- reports
    def report(self) -> Report:
        """What the node has done so far."""
        with self.lock:
            sent, received = dict(self.sent), dict(self.received)
            # nothing to do before the next timer is due: done up to just before it
            pending = [t.next_ns for t in self.timers if not t.shutdown_requested]
            done = max(self.done_ns, min(pending) - 1) if pending else self.done_ns
            return Report(
                self.name, ready=self.is_ready, ticks=bool(self.timers), done_ns=done, sent=sent,
                subscribers={t: self.publishers[t].get_num_connections() for t in sent},
                received=received,
                publishers={t: self.subscribers[t].get_num_connections() for t in received},
                leaving=self.leaving)

    @contextlib.contextmanager
    def batch(self, report: bool = True) -> Iterator[None]:
        """The block's publications and counts go out in one report, at its
        end (the node's lock held throughout); with `report` false not even
        then (a sink's: it reports on each /clock instead, see :meth:`ready`)."""
        with self.lock:
            self._depth += 1
            try:
                yield
            finally:
                self._depth -= 1
        if report:
            self.changed()

    def changed(self) -> None:
        """Send the report if it differs from the last one (in order: taken
        and sent under one lock)."""
        if self.closed:
            return
        # taken and sent under the node's lock: in the order taken, and never
        # between a callback's publications and its count
        with self.lock:
            if self._depth:
                return  # inside a callback: its end reports, with its counts complete
            report = self.report()
            if report == self._last:
                return
            self._last = report
            if self._local is not None:
                self._local(report)
                return
            try:
                self._report_pub.publish(_to_msg(report))
            except rospy.ROSException:
                # a callback racing the shutdown, which closes the topics
                # first: the end asked for (rospy would print a traceback)
                if not rospy.core.is_shutdown_requested():
                    raise

    def _resend(self) -> None:
        # connections come and go without a callback (a recorder subscribing,
        # another node publishing on a topic of the chain): look now and then
        while not self.closed and not rospy.is_shutdown():
            time.sleep(RESEND_PERIOD)
            try:
                self.changed()
            except (rospy.ROSException, ValueError, OSError):
                return  # shut down meanwhile

    def ready(self) -> None:
        """Say that the node's topics and timers are all made: the start waits
        for it. A sink (a recorder: it publishes nothing) reports what it has
        handled at each /clock (and now and then), not after each message:
        the master lets it lag a tick (node_kit.lockstep.Barrier.waiting_for),
        so its reports stay off the tick's path."""
        with self.lock:
            self.is_ready = True
            if not self.sent and self._clock_sub is None and self._local is None:
                self._clock_sub = rospy.Subscriber("/clock", Clock, self._on_clock,
                                                   tcp_nodelay=True, queue_size=None)
        self.changed()

    def leave(self) -> None:
        """Say that this node's part of the run is over: the master ends time
        at the tick it says so in (call it in that tick's callback)."""
        with self.lock:
            self.leaving = True
        self.changed()

    def wait_for_end(self, wait: float = PATIENCE) -> bool:
        """Wait (at most `wait` wall s) until the master has ended time, so
        that what this node published is handled everywhere before it goes.
        True if it did."""
        return True if self._local is not None else self._end.wait(wait)

    def close(self) -> None:
        """No more reports."""
        self.closed = True


def _report_msg_class() -> Any:
    from node_kit.msg import LockstepReport
    return LockstepReport


def _to_msg(r: Report) -> Any:
    msg = _report_msg_class()()
    msg.node, msg.ready, msg.ticks, msg.leaving = r.node, r.ready, r.ticks, r.leaving
    msg.done.secs, msg.done.nsecs = divmod(r.done_ns, 1_000_000_000)
    msg.published = list(r.sent)
    msg.sent = list(r.sent.values())
    msg.subscribers = [r.subscribers[t] for t in r.sent]
    msg.subscribed = list(r.received)
    msg.received = list(r.received.values())
    msg.publishers = [r.publishers[t] for t in r.received]
    return msg


def _from_msg(msg: Any) -> Report:
    return Report(msg.node, ready=msg.ready, ticks=msg.ticks, done_ns=_time_ns(msg.done),
                  sent=dict(zip(msg.published, msg.sent, strict=False)),
                  subscribers=dict(zip(msg.published, msg.subscribers, strict=False)),
                  received=dict(zip(msg.subscribed, msg.received, strict=False)),
                  publishers=dict(zip(msg.subscribed, msg.publishers, strict=False)),
                  leaving=msg.leaving)


def join() -> Lockstep | FreeRunning:
    """This node's part in the run: a Lockstep when /lockstep/participants
    names it, else FreeRunning.

    Raises:
        LockstepError: /lockstep/participants is no list of names.
    """
    names = participants_param()
    if names is not None and rospy.get_name() in names:
        return Lockstep()
    return FreeRunning()


class LockstepClock:
    """The clock master's loop: time moves from tick to tick once the tick is over.

    Per tick t: /clock t; wait until every participant has done t and every
    message of the chain is handled; `advance` the model to t + period (it
    publishes what is due, through the master's own `kit`); if a participant
    that publishes into the chain subscribes what it published, wait until
    that is handled too; pace to the real-time factor. Without
    /lockstep/participants the barrier holds the master alone: a clock that
    just runs at its factor.

    Args:
        advance: called with each next simulated time (s); runs the model to
            it. Returns False to end.
        period: simulated s between ticks.
        real_time_factor: see node_kit.pacing.Pacer (0: as fast as the chain goes).
        start: the first simulated time, s (> 0: zero means "no clock yet").
        name: the master, for messages.

    Raises:
        ValueError: a period or start out of range.
        LockstepError: a bad /lockstep parameter.
    """

    def __init__(self, advance: Callable[[float], bool], period: float,
                 real_time_factor: float, start: float = 1.0, name: str = "clock master"):
        if not period > 0.0:
            raise ValueError(f"clock period {period} must be > 0 s")
        if not start > 0.0:
            raise ValueError(f"start time {start} must be > 0 s")
        self.advance, self.period, self.start = advance, period, start
        self.real_time_factor = real_time_factor
        self.name = name
        others = participants_param() or []
        self.lockstep = bool(others)
        self.patience = _positive_param(PATIENCE_PARAM, PATIENCE)
        self.start_patience = _positive_param(START_PATIENCE_PARAM, START_PATIENCE)
        self.barrier = Barrier([rospy.get_name()] + [n for n in others if n != rospy.get_name()])
        self._cond = threading.Condition()
        self.start_ns = int(round(start * 1e9))
        self.kit = Lockstep(report=self._update, start_ns=self.start_ns)
        # latched: a node whose /clock subscriber connects after the start's
        # last /clock (the start waits for the chain's topics, not for that
        # connection) still hears the time, and does its part of the tick
        self.pub = _synchronous_publisher("/clock", Clock, latch=True)
        self._end_pub = _synchronous_publisher(END_TOPIC, Clock, latch=True) \
            if self.lockstep else None
        self.time = start
        self.ticks = 0
        self._reports_sub = rospy.Subscriber(REPORTS_TOPIC, _report_msg_class(),
                                             lambda m: self._update(_from_msg(m)),
                                             queue_size=None, tcp_nodelay=True) \
            if self.lockstep else None

    def _update(self, report: Report) -> None:
        with self._cond:
            self.barrier.update(report)
            self._cond.notify_all()

    def publish(self) -> None:
        """Publish the current simulated time on /clock."""
        # rounded to the nanosecond: Time.from_sec truncates, and 1 + 3 * 0.05
        # would go out as 1.149999999 s, off the period's grid
        self.kit.tick_ns = int(round(self.time * 1e9))
        self.pub.publish(Clock(rospy.Time(0, self.kit.tick_ns)))

    def _wait(self, what: Callable[[], str | None], patience: float, stage: str) -> None:
        """Until `what()` is None. Now and then (every RESEND_PERIOD without
        news, and at the start) the master looks at its own connections, which
        change without a callback, and at the start publishes /clock again, so
        that a node that connects late hears the time.

        Raises:
            LockstepError: `patience` wall s passed (naming what it waited
                for), or a node outside the run feeds the chain.
            rospy.ROSInterruptException: shut down meanwhile.
        """
        deadline = time.monotonic() + patience
        look = stage == "start"
        while True:
            if look:
                self.kit.changed()  # outside the condition: it takes the node's lock
                # the time again (the same tick: a node's timers fire once a
                # tick), for a node that may have missed it
                self.pub.publish(Clock(rospy.Time(0, self.kit.tick_ns)))
            with self._cond:
                try:
                    waits = what()
                except ForeignPublisherError as error:
                    raise LockstepError(f"{error}: {self._foreign(error.topic)}") from None
                if waits is None:
                    return
                now = time.monotonic()
                if rospy.core.is_shutdown_requested():
                    raise rospy.ROSInterruptException("shut down")
                if now >= deadline:
                    raise LockstepError(f"{stage}: waited {patience:g} s of wall time for "
                                        f"{waits}; ending the run")
                look = not self._cond.wait(min(RESEND_PERIOD, deadline - now)) \
                    or stage == "start"

    def _foreign(self, topic: str) -> str:
        """Who publishes on `topic` besides the run's nodes, as the ROS master says."""
        import rosgraph
        try:
            state = rosgraph.Master(self.name).getSystemState()
        except Exception as error:  # the master itself is the trouble: say what is known
            return f"the ROS master could not be asked who ({error})"
        publishers: list[str] = next((nodes for name, nodes in state[0] if name == topic), [])
        foreign = [n for n in publishers if n not in self.barrier.participants]
        if not foreign:
            return "the ROS master names no other publisher (it may have gone meanwhile)"
        return (f"{', '.join(foreign)} (stop {'it' if len(foreign) == 1 else 'them'}: "
                f"rosnode kill {' '.join(foreign)})")

    def run(self, hold: Callable[[], str | None] | None = None, hold_for: float = 0.0,
            started: Callable[[], None] | None = None) -> None:
        """Tick until `advance` says stop, a participant leaves, or shutdown.

        Args:
            hold: without lockstep: what time still waits for before it runs
                (None when nothing: a command publisher connected, say), held
                at most `hold_for` wall s and then let run with a warning. In
                lockstep the start waits for the participants instead.
            started: called once the start is over, before the first tick
                (what the master publishes at its start time: then every
                participant is connected to receive it).

        Raises:
            LockstepError: a node was waited for longer than the patience, or
                a node outside the run publishes on a topic of its chain.
        """
        pacer = Pacer(self.real_time_factor,
                      report=lambda m: rospy.logwarn("%s: %s", self.name, m))
        self.publish()
        self.kit.ready()
        if not self.lockstep and hold is not None:
            try:
                self._wait(hold, hold_for, "start")
            except LockstepError:
                rospy.logwarn("%s: still no %s after %g s; letting time run anyway", self.name,
                              hold(), hold_for)
        if self.lockstep:
            self._wait(self.barrier.connected, self.start_patience, "start")
            rospy.loginfo("%s: lockstep with %s", self.name,
                          ", ".join(self.barrier.participants[1:]))
        if started is not None:
            started()
        floor: dict[str, int] = {}  # the totals when the tick before was over (the sinks')
        try:
            while not rospy.core.is_shutdown_requested():
                t_ns = int(round(self.time * 1e9))
                if self.lockstep:
                    self._wait(functools.partial(self.barrier.waiting_for, t_ns, floor),
                               self.patience, f"t = {self.time:.3f} s")
                    with self._cond:
                        over = self.barrier.totals()  # the sinks' floor from the next tick on
                if self.barrier.leaving():
                    # the recorder has everything before time is said to end
                    self._wait(self.barrier.waiting_for, self.patience,
                               f"t = {self.time:.3f} s, the end")
                    rospy.loginfo("%s: %s done: time ends at %.3f s", self.name,
                                  ", ".join(self.barrier.leaving()), self.time)
                    break
                before = dict(self.kit.sent)
                self.ticks += 1
                t = self.start + self.ticks * self.period  # by multiplication: no drift
                with self.kit.batch():  # the tick's publications in one report
                    going_on = self.advance(t)
                if not going_on:
                    break
                self.time = t
                published = [topic for topic, n in self.kit.sent.items() if n != before.get(topic)]
                if self.lockstep and published and self.barrier.must_settle(published):
                    # (a recorder among the subscribers may still lag its tick)
                    self._wait(functools.partial(self.barrier.waiting_for, None, floor),
                               self.patience, f"t = {t:.3f} s, the master's messages")
                if self.lockstep:
                    floor = over
                self.publish()
                pacer.pace(t)
        finally:
            self.end()

    def end(self) -> None:
        """Say that time has ended (latched /lockstep/end)."""
        if self._end_pub is not None and not rospy.core.is_shutdown_requested():
            self._end_pub.publish(Clock(rospy.Time(0, int(round(self.time * 1e9)))))
