"""Lockstep simulated time, without ROS: when a tick is over.

In a lockstep run one node owns ``/clock`` (the clock master, the vehicle
simulator) and every other node of the chain (the commander, the filter, the
recorder) is a *participant*. Simulated time moves past tick t only once

* every participant with work of its own on the clock (a timer: the
  commander's profile, the filter's watchdog) has done its part of t, and
* no message of the chain is in flight: on every topic, each participant
  that subscribes it has handled as many messages as all participants
  together have published on it.

A participant says both in a :class:`Report` after each tick and after each
message it handled; the reports are cumulative and come over one connection
each, in order, so the latest report of each participant is all the master
needs, and a set of latest reports whose counts agree means that nothing of
the tick is left anywhere (a message handled is counted together with
whatever its handling published). The master itself takes part with a
report of its own, made on the spot.

Then the latencies of a simulated run are the model's, never the machine's:
a loaded machine makes a run take longer, never record something else.

:class:`Barrier` holds the latest reports and says, in words, what a tick (or
the start) still waits for. It also sees what does not belong to the run: a
subscriber connected to more publishers of a topic than the participants
have (another node publishes on a topic of the chain), or more messages
handled than published.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field


class LockstepError(Exception):
    """A lockstep run cannot go on: a node outside the run publishes on a
    topic of its chain, or a participant stopped answering (the message says
    which, and what it was waiting for)."""


class ForeignPublisherError(LockstepError):
    """A node outside the run publishes on `topic`, a topic of its chain."""

    def __init__(self, message: str, topic: str):
        super().__init__(message)
        self.topic = topic


@dataclass(frozen=True)
class Report:
    """What one node of the run has done so far.

    Args:
        node: its resolved name.
        ready: its topics and timers are all made.
        ticks: whether it has work of its own on the clock (then `done_ns` counts).
        done_ns: the last tick (ns of simulated time) whose own work it has finished.
        sent: messages published so far, by topic (resolved names).
        subscribers: subscribers connected now to each published topic.
        received: messages handled so far, by subscribed topic.
        publishers: publishers connected now to each subscribed topic.
        leaving: its part of the run is over.
    """

    node: str
    ready: bool = True
    ticks: bool = False
    done_ns: int = 0
    sent: Mapping[str, int] = field(default_factory=dict)
    subscribers: Mapping[str, int] = field(default_factory=dict)
    received: Mapping[str, int] = field(default_factory=dict)
    publishers: Mapping[str, int] = field(default_factory=dict)
    leaving: bool = False

    @property
    def is_sink(self) -> bool:
        """Whether it publishes nothing into the chain (a recorder): the order
        in which it handles a tick's messages changes nothing anybody sees."""
        return not self.sent


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


class Barrier:
    """The latest report of each participant, and what a tick waits for.

    Args:
        participants: the resolved names of the nodes that take part (the
            master's own name among them, if it reports to itself).

    Raises:
        ValueError: no participant, or one named twice.
    """

    def __init__(self, participants: Iterable[str]):
        names = list(participants)
        if not names:
            raise ValueError("a lockstep run needs at least one participant")
        if len(set(names)) != len(names):
            raise ValueError(f"a participant is named twice in {names}")
        self.participants = tuple(names)
        self.reports: dict[str, Report] = {}

    def update(self, report: Report) -> None:
        """Take a participant's newest report (a node outside the run is ignored)."""
        if report.node in self.participants:
            self.reports[report.node] = report

    def leaving(self) -> list[str]:
        """The participants whose part of the run is over."""
        return [name for name, r in self.reports.items() if r.leaving]

    # ----------------------------------------------------------------- graph
    def _publishing(self, topic: str) -> list[str]:
        return [r.node for r in self.reports.values() if topic in r.sent]

    def _subscribing(self, topic: str) -> list[str]:
        return [r.node for r in self.reports.values() if topic in r.received]

    def connected(self) -> str | None:
        """What the start still waits for, in words; None once every
        participant has reported and every topic of the chain connects each
        of its participant publishers to each of its participant subscribers.

        Raises:
            LockstepError: a participant's subscriber is connected to more
                publishers than the participants have on that topic.
        """
        missing = [name for name in self.participants
                   if name not in self.reports or not self.reports[name].ready]
        if missing:
            return f"{', '.join(missing)} to start"
        self.check_foreign()
        waits = []
        for r in self.reports.values():
            for topic, n in r.subscribers.items():
                want = len(self._subscribing(topic))
                if n < want:
                    waits.append(f"{r.node}'s publisher of {topic} to connect to "
                                 f"{want - n} more subscriber(s)")
            for topic, n in r.publishers.items():
                want = len(self._publishing(topic))
                if n < want:
                    waits.append(f"{r.node}'s subscriber of {topic} to connect to "
                                 f"{want - n} more publisher(s)")
        return "; ".join(waits) or None

    def check_foreign(self) -> None:
        """Raises LockstepError when something outside the run feeds the chain:
        more publishers connected to a participant's subscriber than the
        participants have on that topic. (More messages handled than
        published is a wait, not a verdict: the publisher's report may be on
        its way; it stays a wait only while somebody else publishes.)"""
        for r in self.reports.values():
            for topic, n in r.publishers.items():
                ours = len(self._publishing(topic))
                if n > ours:
                    raise ForeignPublisherError(
                        f"{topic}: {r.node} is connected to {_plural(n, 'publisher')} of it, "
                        f"and the run has {ours} ({', '.join(self._publishing(topic)) or 'none'}): "
                        "another node publishes on a topic of the run's chain", topic)

    def sent(self, topic: str) -> int:
        """Messages the participants published on `topic`, in all."""
        return sum(r.sent.get(topic, 0) for r in self.reports.values())

    # ------------------------------------------------------------------ ticks
    def totals(self) -> dict[str, int]:
        """Messages published so far on each topic, by all participants."""
        out: dict[str, int] = {}
        for r in self.reports.values():
            for topic, n in r.sent.items():
                out[topic] = out.get(topic, 0) + n
        return out

    def waiting_for(self, t_ns: int | None = None,
                    sink_floor: Mapping[str, int] | None = None) -> str | None:
        """What keeps tick `t_ns` from being over, in words (None: it is).

        Args:
            t_ns: the tick every participant with work on the clock must have
                done (None: only that nothing is in flight).
            sink_floor: if given, a sink (a recorder: it publishes nothing
                into the chain) need only have handled this many messages of
                each topic (the totals when the tick before was over): what
                it records changes nothing anybody sees, so it may lag a
                tick, and its reports need not be on the tick's path. None:
                it must have everything.

        Raises:
            LockstepError: as :meth:`check_foreign`.
        """
        waits = []
        for name in self.participants:
            r = self.reports.get(name)
            if r is None:
                waits.append(f"{name} (no report yet)")
                continue
            if t_ns is not None and r.ticks and not r.leaving and r.done_ns < t_ns:
                waits.append(f"{name} to do its part of t = {t_ns / 1e9:.3f} s "
                             f"(done up to {r.done_ns / 1e9:.3f} s)")
            lagging = sink_floor is not None and r.is_sink
            for topic, handled in r.received.items():
                sent = self.sent(topic)
                due = sink_floor.get(topic, 0) if lagging and sink_floor is not None else sent
                if handled < due:
                    waits.append(f"{name} to handle {topic} ({handled} of "
                                 f"{_plural(due, 'message')} so far)")
                elif handled > sent:
                    # a publisher sends before it reports: named, it is the one stalled
                    publishers = [n for n, p in self.reports.items() if topic in p.sent]
                    who = (", ".join(publishers) if publishers
                           else f"the publishers of {topic}")
                    waits.append(f"{who} to report what it sent on {topic} ({handled} "
                                 f"handled by {name}, {sent} reported sent: does a node "
                                 "outside the run publish on it?)")
        self.check_foreign()
        return "; ".join(waits) or None

    def must_settle(self, topics: Iterable[str]) -> bool:
        """Whether messages just published on `topics` must be handled before
        the clock moves: some participant that publishes into the chain
        subscribes one of them (the order in which it handles them and the
        next tick's messages would change what it publishes). A recorder's
        order changes nothing; its counts are checked with the next tick."""
        wanted = set(topics)
        return any(not r.is_sink and wanted & set(r.received) for r in self.reports.values())
