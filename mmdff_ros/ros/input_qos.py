# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The input subscriptions and their reliability: ``input_qos`` auto | reliable | best_effort.

``auto`` follows the publishers, as ``ros2 bag record`` does: an input is subscribed once its
topic has publishers, RELIABLE when every one of them offers RELIABLE, else BEST_EFFORT (a
reliable reader matches no best-effort writer). A best-effort reader of a reliable writer gets
no retransmissions, so under load it loses most large frames a reliable reader receives. A
timer looks at the publishers again every CHECK_PERIOD s and re-creates the subscription when
their verdict changes (a topic that loses every publisher keeps its subscription). History is
KEEP_LAST with a small depth in every mode: the synchronizer keeps its own queue.

rclpy's ``qos_overrides.<topic>.subscription.<history|depth|reliability>`` parameters apply in
every mode; an explicit reliability override wins over ``input_qos`` (that input is subscribed
at once with it, and auto leaves it alone). Under auto the reliability parameter is not
declared (it would show a stale value after a change); history and depth are declared by the
first subscription, and a re-created one reads them back.
"""
from __future__ import annotations

from typing import Any, Callable, Optional, Sequence

from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSPolicyKind, QoSProfile, ReliabilityPolicy
from rclpy.qos_overriding_options import QoSOverridingOptions

MODES = {'auto': None, 'reliable': ReliabilityPolicy.RELIABLE,
         'best_effort': ReliabilityPolicy.BEST_EFFORT}
CHECK_PERIOD = 0.5  # s between looks at an auto input's publishers (a dictionary look-up each)
DEPTH = 5  # KEEP_LAST depth, as sensor-data QoS
POLICIES = ('history', 'depth', 'reliability')  # the qos_overrides an input accepts


def input_profile(reliability: ReliabilityPolicy) -> QoSProfile:
    """KEEP_LAST DEPTH, volatile, with ``reliability`` (sensor-data QoS when best effort)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=DEPTH, reliability=reliability)


def auto_reliability(offered: Sequence[ReliabilityPolicy]
                     ) -> Optional[tuple[ReliabilityPolicy, str]]:
    """
    Choose the reliability auto subscribes with for publishers offering ``offered``.

    Returns (reliability, why), None while there is no publisher. Anything but RELIABLE counts
    as best effort (a best-effort reader matches every writer).
    """
    if not offered:
        return None
    unreliable = sum(r != ReliabilityPolicy.RELIABLE for r in offered)
    if not unreliable:
        return ReliabilityPolicy.RELIABLE, f'every publisher ({len(offered)}) offers RELIABLE'
    return ReliabilityPolicy.BEST_EFFORT, (f'{unreliable} of {len(offered)} publishers offer '
                                           'BEST_EFFORT, which a reliable subscription would '
                                           'not receive')


class InputSubscription:
    """
    One input topic's subscription, with the reliability ``input_qos`` gives it.

    ``events(hint)`` builds a subscription's event callbacks; ``hint()`` says what to do about
    an incompatible publisher under the current reliability. ``log`` gets one line each time
    the reliability is chosen, with the reason.
    """

    def __init__(self, node: Node, msg_type: Any, topic: str, callback: Callable[[Any], None],
                 mode: str, events: Callable[[Callable[[], str]], Any],
                 log: Callable[[str], None]):
        self.topic = node.resolve_topic_name(topic)  # remapped: as rclpy names the qos_overrides
        self.override_names = [f'qos_overrides.{self.topic}.subscription.{policy}'
                               for policy in POLICIES]
        self._node, self._args = node, (msg_type, topic, callback)
        self._events, self._log = events, log
        self.subscription = None
        self.reliability: Optional[ReliabilityPolicy] = None
        reliability_override = self.override_names[POLICIES.index('reliability')]
        self._override = (reliability_override
                          if reliability_override in getattr(node, '_parameter_overrides', {})
                          else None)
        self.auto = MODES[mode] is None and self._override is None
        if self.auto:
            self.check()
            return
        self._subscribe(MODES[mode] or ReliabilityPolicy.BEST_EFFORT,
                        QoSOverridingOptions.with_default_policies())
        why = (f'{self._override} wins over input_qos {mode}' if self._override
               else f'input_qos {mode}')
        self._log(f'{self.topic}: {self.reliability.name} ({why})')

    def check(self) -> None:
        """Under auto: subscribe, or re-subscribe, when the publishers' verdict has changed."""
        if not self.auto:
            return
        verdict = auto_reliability([info.qos_profile.reliability for info in
                                    self._node.get_publishers_info_by_topic(self.topic)])
        if verdict is None or verdict[0] == self.reliability:
            return
        again = self.subscription is not None
        if again:
            self._node.destroy_subscription(self.subscription)
        self._subscribe(verdict[0], QoSOverridingOptions(
            (QoSPolicyKind.HISTORY, QoSPolicyKind.DEPTH)))
        self._log(f'{self.topic}: {self.reliability.name} (input_qos auto: {verdict[1]})'
                  + ('; re-subscribed' if again else ''))

    def hint(self) -> str:
        """Say what to do about a publisher whose QoS does not match the subscription."""
        if self.reliability != ReliabilityPolicy.RELIABLE:
            return "check the publisher's QoS"
        if self._override:
            return f'{self._override} asks for RELIABLE: remove it for a best-effort publisher'
        if self.auto:
            return ('input_qos auto chose RELIABLE for the publishers seen before; it '
                    f're-subscribes BEST_EFFORT within {CHECK_PERIOD:g} s')
        return ('the node subscribes RELIABLE (input_qos reliable) and the publisher is '
                'best-effort: set input_qos to auto or best_effort')

    def _subscribe(self, reliability: ReliabilityPolicy, options: QoSOverridingOptions) -> None:
        profile = input_profile(reliability)  # rclpy writes the qos_overrides into it
        self.subscription = self._node.create_subscription(
            *self._args, profile,
            event_callbacks=self._events(self.hint), qos_overriding_options=options)
        self.reliability = profile.reliability
